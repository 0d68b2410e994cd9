// Writes ../docs/viewer-desktop.png: the desktop viewer with its UI, showing the shipped example
// room (built into an LDI, exported and served by the real `eyelevel` binary) at an adapted eye
// height. Usage: npm run screenshot [-- --out FILE --eye-cm 175 --yaw -35 --pitch -12]
// --scenes DIR serves an already exported scene folder instead of exporting the example.
import { mkdir, mkdtemp, rm } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { parseArgs } from 'node:util';
import { REPO_DIR, eyelevel, launchBrowser, openViewer, requireTools, startServer } from '../test/helpers.mjs';

const { values } = parseArgs({
  options: {
    out: { type: 'string', default: path.join(REPO_DIR, 'docs', 'viewer-desktop.png') },
    scenes: { type: 'string' },
    'eye-cm': { type: 'string', default: '175' },
    yaw: { type: 'string', default: '-35' },
    pitch: { type: 'string', default: '-12' },
    fov: { type: 'string', default: '80' },
    width: { type: 'string', default: '1280' },
    height: { type: 'string', default: '720' },
  },
});

async function main() {
  requireTools();
  const tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-screenshot-'));
  let server;
  let browser;
  try {
    let scenes = values.scenes;
    if (!scenes) {
      const example = path.join(REPO_DIR, 'examples', 'room');
      const ldi = path.join(tmp, 'room.ldi');
      await eyelevel(['--quiet', 'ldi', 'build', path.join(example, 'capture_1.40m.png'),
        '--depth', path.join(example, 'capture_1.40m_depth.exr'),
        '--labels', path.join(example, 'capture_1.40m_labels.png'),
        '--capture-height-m', '1.40', '-o', ldi]);
      scenes = path.join(tmp, 'scenes');
      await mkdir(scenes);
      await eyelevel(['--quiet', 'export', ldi, '-o', path.join(scenes, 'room.glb')]);
    }
    server = await startServer(path.resolve(scenes));
    browser = await launchBrowser();
    // The developer stats (HUD) on, the first-run hint off: the picture shows the whole UI.
    const query = new URLSearchParams({ eye_cm: values['eye-cm'], yaw: values.yaw, pitch: values.pitch, fov: values.fov, stats: '1', hint: '0' });
    const page = await openViewer(browser.context, `${server.url}/?${query}`, {
      width: Number(values.width),
      height: Number(values.height),
    });
    // A few frames, then let the HUD refresh (it updates every 250 ms).
    await page.evaluate(() => window.eyelevel.measure(5));
    await page.waitForTimeout(400);
    await page.evaluate(() => window.eyelevel.waitFrames(1));
    await mkdir(path.dirname(values.out), { recursive: true });
    await page.screenshot({ path: values.out });
    if (page.problems.length) console.warn(`page reported:\n${page.problems.join('\n')}`);
    console.log(`wrote ${values.out}`);
  } finally {
    await browser?.close();
    await server?.stop();
    await rm(tmp, { recursive: true, force: true });
  }
}

main().catch((error) => {
  console.error(`screenshot failed: ${error.message}`);
  process.exit(1);
});
