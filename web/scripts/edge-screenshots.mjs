// Writes ../docs/viewer-edge-before.png and ../docs/viewer-edge-after.png: the desktop viewer (no
// UI) on the back edge of the example room's table top from 40 cm above the capture height,
// without and with the soft layer borders (src/fringe.js, window.eyelevel.setFringes), and
// ../docs/viewer-edge-reference.png, `eyelevel ldi render --perspective` of the same view.
// Pixels the viewer leaves uncovered show the page background (#202124; black in a headset).
// Usage: node scripts/edge-screenshots.mjs [--out-dir DIR --eye-cm 180 --yaw -15 --pitch -22
// --fov 30 --width 640 --height 360]; --scenes DIR serves an already exported scene folder (and
// --ldi DIR is its LDI, for the reference) instead of building the example.
import { copyFile, mkdir, mkdtemp, readdir, rm } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { parseArgs } from 'node:util';
import { REPO_DIR, buildExampleLdi, eyelevel, launchBrowser, openViewer, requireTools, startServer } from '../test/helpers.mjs';

const { values } = parseArgs({
  options: {
    'out-dir': { type: 'string', default: path.join(REPO_DIR, 'docs') },
    scenes: { type: 'string' },
    ldi: { type: 'string' },
    'eye-cm': { type: 'string', default: '180' },
    yaw: { type: 'string', default: '-15' },
    pitch: { type: 'string', default: '-22' },
    fov: { type: 'string', default: '30' }, // vertical, degrees
    width: { type: 'string', default: '640' },
    height: { type: 'string', default: '360' },
  },
});

async function main() {
  requireTools();
  const tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-edge-screenshots-'));
  let server;
  let browser;
  try {
    let { scenes, ldi } = values;
    if (!scenes) {
      ldi = path.join(tmp, 'room.ldi');
      await buildExampleLdi(ldi, { captureHeightM: 1.4 });
      scenes = path.join(tmp, 'scenes');
      await mkdir(scenes);
      await eyelevel(['--quiet', 'export', ldi, '-o', path.join(scenes, 'room.glb')]);
    }
    server = await startServer(path.resolve(scenes));
    browser = await launchBrowser();
    const width = Number(values.width);
    const height = Number(values.height);
    const query = new URLSearchParams({ eye_cm: values['eye-cm'], yaw: values.yaw, pitch: values.pitch, fov: values.fov, ui: '0' });
    const page = await openViewer(browser.context, `${server.url}/?${query}`, { width, height });
    await mkdir(values['out-dir'], { recursive: true });
    for (const [name, fringes] of [['before', false], ['after', true]]) {
      await page.evaluate((on) => window.eyelevel.setFringes(on), fringes);
      await page.evaluate(() => window.eyelevel.waitFrames(2));
      const file = path.join(values['out-dir'], `viewer-edge-${name}.png`);
      await page.screenshot({ path: file });
      console.log(`wrote ${file}`);
    }
    if (page.problems.length) console.warn(`page reported:\n${page.problems.join('\n')}`);
    if (ldi) {
      // The same pinhole: the horizontal field of view from the vertical one and the aspect.
      const vfov = (Number(values.fov) * Math.PI) / 180;
      const hfov = (2 * Math.atan(Math.tan(vfov / 2) * (width / height)) * 180) / Math.PI;
      const refDir = path.join(tmp, 'ref');
      await mkdir(refDir);
      await eyelevel(['--quiet', 'ldi', 'render', ldi, '--eye-height-m', String(Number(values['eye-cm']) / 100),
        '-o', path.join(refDir, 'pano.png'), '--perspective', `${values.yaw},${values.pitch},${hfov.toFixed(4)},${width}x${height}`]);
      const [view] = (await readdir(refDir)).filter((f) => f !== 'pano.png');
      const file = path.join(values['out-dir'], 'viewer-edge-reference.png');
      await copyFile(path.join(refDir, view), file);
      console.log(`wrote ${file} (eyelevel ldi render, hfov ${hfov.toFixed(4)})`);
    }
  } finally {
    await browser?.close();
    await server?.stop();
    await rm(tmp, { recursive: true, force: true });
  }
}

main().catch((error) => {
  console.error(`edge screenshots failed: ${error.message}`);
  process.exit(1);
});
