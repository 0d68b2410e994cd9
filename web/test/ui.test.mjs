// The viewer's page around the view, end to end in headless Chromium: the developer stats panel
// (?stats=1), the first-run hint, the scene picker and the reason shown when VR is not available.
// Scenes: the example room built with the fast inpainter (the pixels do not matter here) and
// exported twice, as `room` (capture height 1.40 m) and `tall` (1.60 m); one server lists only
// `room`, another both.
import assert from 'node:assert/strict';
import { copyFile, mkdir, mkdtemp, readFile, rm } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { buildExampleLdi, eyelevel, launchBrowser, openViewer, requireTools, startServer } from './helpers.mjs';

const HINT_SEEN_KEY = 'eyelevel.hintSeen'; // src/ui.js
// A host name that is not localhost, for a page that is not a secure context (plain http).
const INSECURE_HOST = 'insecure.test';

let tmp;
let oneScene; // server of a folder with room only
let twoScenes; // server of a folder with room and tall
let browser;
const manifests = {};

// Waits for window.eyelevel.ready of a page that is already navigating or loaded.
async function ready(page) {
  await page.waitForFunction(() => window.eyelevel && window.eyelevel.ready);
  await page.evaluate(() => window.eyelevel.ready);
}

describe('viewer page UI in headless Chromium', () => {
  before(async () => {
    requireTools();
    tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-web-ui-test-'));
    const ldi = path.join(tmp, 'room.ldi');
    await buildExampleLdi(ldi, { captureHeightM: 1.4, extraArgs: ['--inpaint', 'diffusion'] });
    const one = path.join(tmp, 'one');
    const two = path.join(tmp, 'two');
    await mkdir(one);
    await mkdir(two);
    await eyelevel(['--quiet', 'export', ldi, '-o', path.join(two, 'room.glb')]);
    await eyelevel(['--quiet', 'export', ldi, '--capture-height-m', '1.60', '-o', path.join(two, 'tall.glb')]);
    for (const file of ['room.glb', 'room.json']) await copyFile(path.join(two, file), path.join(one, file));
    for (const name of ['room', 'tall']) manifests[name] = JSON.parse(await readFile(path.join(two, `${name}.json`), 'utf8'));
    oneScene = await startServer(one);
    twoScenes = await startServer(two);
    browser = await launchBrowser({ args: [`--host-resolver-rules=MAP ${INSECURE_HOST} 127.0.0.1`] });
  });

  after(async () => {
    await browser?.close();
    await oneScene?.stop();
    await twoScenes?.stop();
    if (tmp) await rm(tmp, { recursive: true, force: true });
  });

  it('stats panel: hidden by default, shown with ?stats=1, window.eyelevel.stats either way', async () => {
    const plain = await openViewer(browser.context, `${oneScene.url}/?hint=0`);
    assert.equal(await plain.locator('#hud').isVisible(), false, 'no HUD without stats=1');
    assert.ok(await plain.locator('#panel').isVisible(), 'the control panel stays');
    const stats = await plain.evaluate(() => window.eyelevel.waitFrames(1).then(() => ({ ...window.eyelevel.stats })));
    assert.ok(stats.frames >= 1);
    assert.equal(stats.triangles, manifests.room.triangles, 'stats are kept with the HUD hidden');
    assert.deepEqual(plain.problems, []);
    await plain.close();

    const shown = await openViewer(browser.context, `${oneScene.url}/?hint=0&stats=1`);
    assert.ok(await shown.locator('#hud').isVisible(), 'stats=1 shows the HUD');
    const hud = await shown.locator('#hud').innerText();
    assert.match(hud, /capture height\s+1\.40 m/);
    assert.match(hud, /triangles\s+[\d,]+/);
    await shown.close();

    const noUi = await openViewer(browser.context, `${oneScene.url}/?hint=0&stats=1&ui=0`);
    assert.equal(await noUi.locator('#hud').isVisible(), false, 'ui=0 hides the HUD even with stats=1');
    await noUi.close();
  });

  it('first-run hint: shown once per browser, gone on the first drag or after 6 s, never with ?hint=0', async () => {
    const page = await openViewer(browser.context, `${oneScene.url}/?hint=0`);
    assert.equal(await page.locator('#hint').isVisible(), false, 'hint=0: no hint');
    await page.evaluate((key) => localStorage.removeItem(key), HINT_SEEN_KEY);
    assert.equal(await page.evaluate((key) => localStorage.getItem(key), HINT_SEEN_KEY), null, 'hint=0 does not mark it seen');

    // First visit: the hint explains dragging and the height control; a drag looks around and
    // dismisses it.
    await page.goto(`${oneScene.url}/`);
    await ready(page);
    const hint = page.locator('#hint');
    assert.ok(await hint.isVisible(), 'the hint is shown on the first visit');
    assert.match(await hint.innerText(), /Drag \(mouse or touch\) to look around/);
    assert.match(await hint.innerText(), /Eye height slider/);
    assert.equal(await hint.getAttribute('role'), 'status');
    await page.mouse.move(256, 256);
    await page.mouse.down();
    await page.mouse.move(306, 256, { steps: 5 });
    await page.mouse.up();
    assert.equal(await hint.isVisible(), false, 'the first drag dismisses the hint');
    assert.ok(Math.abs(await page.evaluate(() => window.eyelevel.state.yawDeg)) > 1, 'the drag turned the view');

    // Not again in this browser.
    await page.reload();
    await ready(page);
    assert.equal(await page.locator('#hint').isVisible(), false, 'the hint is not shown a second time');
    await page.evaluate((key) => localStorage.removeItem(key), HINT_SEEN_KEY);
    await page.close();

    // Left alone, it goes after about 6 s (a fake clock jumps ahead).
    const idle = await browser.context.newPage();
    await idle.clock.install();
    await idle.goto(`${oneScene.url}/`);
    await ready(idle);
    assert.ok(await idle.locator('#hint').isVisible(), 'shown again once the mark is cleared');
    await idle.clock.fastForward(4000);
    assert.ok(await idle.locator('#hint').isVisible(), 'still shown after 4 s');
    await idle.clock.fastForward(2500);
    assert.equal(await idle.locator('#hint').isVisible(), false, 'gone after 6.5 s');
    await idle.close();
  });

  it('scene picker: only with several scenes, switches the scene and records it in the URL', async () => {
    const single = await openViewer(browser.context, `${oneScene.url}/?hint=0`);
    assert.equal(await single.locator('#scene-picker').isVisible(), false, 'one scene: no picker');
    await single.close();

    const page = await openViewer(browser.context, `${twoScenes.url}/?hint=0&eye_cm=170`);
    const picker = page.getByRole('combobox', { name: /^Scene\b/ });
    assert.ok(await picker.isVisible(), 'two scenes: a labelled picker');
    assert.deepEqual(await picker.locator('option').allInnerTexts(), ['room', 'tall']);
    assert.equal(await page.evaluate(() => window.eyelevel.state.manifest.name), 'room', 'the first listed scene without ?scene=');
    assert.equal(await picker.inputValue(), `${twoScenes.url}/scenes/room.json`);

    await picker.selectOption({ label: 'tall' });
    await page.waitForFunction(() => window.eyelevel.state.manifest.name === 'tall' && !document.getElementById('scene-picker').disabled);
    const switched = await page.evaluate(() =>
      window.eyelevel.waitFrames(1).then(() => ({
        search: window.location.search,
        historyLength: window.history.length,
        title: document.getElementById('scene-name').textContent,
        captureM: window.eyelevel.state.manifest.capture_height_m,
        dy: window.eyelevel.lastFrame.dy,
        triangles: window.eyelevel.stats.triangles,
        drawn: window.eyelevel.stats.trianglesDrawn,
      })),
    );
    assert.equal(switched.search, '?hint=0&eye_cm=170&scene=/scenes/tall.json', 'the URL names the scene, the other parameters stay');
    assert.equal(switched.title, 'tall');
    assert.equal(switched.captureM, 1.6);
    assert.ok(Math.abs(switched.dy - 0.1) < 1e-9, `eye 1.70 m over a 1.60 m capture: dy ${switched.dy}`);
    assert.equal(switched.triangles, manifests.tall.triangles);
    assert.equal(switched.drawn, manifests.tall.triangles, 'only the new scene is drawn (the old one is gone)');

    // The URL it wrote opens the same scene, with the picker on it.
    await page.reload();
    await ready(page);
    assert.equal(await page.evaluate(() => window.eyelevel.state.manifest.name), 'tall');
    assert.equal(await page.getByRole('combobox', { name: /^Scene\b/ }).inputValue(), `${twoScenes.url}/scenes/tall.json`);
    assert.deepEqual(page.problems, []);
    await page.close();
  });

  it('Enter VR: the reason is shown where it is not available; the emulated headset gets the button', async () => {
    const port = new URL(oneScene.url).port;
    const cases = [
      {
        name: 'no navigator.xr',
        url: `${oneScene.url}/?hint=0`,
        init: () => {
          delete Navigator.prototype.xr;
        },
        reason: 'VR needs a WebXR browser (navigator.xr is missing)',
      },
      {
        name: 'plain http, not localhost',
        url: `http://${INSECURE_HOST}:${port}/?hint=0`,
        reason: 'VR needs a secure context (https or localhost)',
      },
      { name: 'no headset', url: `${oneScene.url}/?hint=0`, reason: 'No VR headset found (immersive-vr not supported)' },
    ];
    for (const c of cases) {
      const page = await openViewer(browser.context, c.url, { init: c.init ?? null });
      assert.equal(await page.locator('#enter-vr').isVisible(), false, `${c.name}: no Enter VR button`);
      assert.ok(await page.locator('#vr-note').isVisible(), `${c.name}: the reason is shown`);
      assert.equal(await page.locator('#vr-note').innerText(), c.reason, c.name);
      assert.equal(await page.evaluate(() => window.eyelevel.vrUnavailable), c.reason);
      assert.deepEqual(page.problems, [], c.name);
      await page.close();
    }

    const page = await openViewer(browser.context, `${oneScene.url}/?hint=0&emulate=1`);
    assert.equal(await page.locator('#vr-note').isVisible(), false, 'emulator: no reason');
    assert.equal(await page.evaluate(() => window.eyelevel.vrUnavailable), null);
    await page.getByRole('button', { name: 'Enter VR' }).click();
    await page.waitForFunction(() => window.eyelevel.lastFrame.mode === 'xr');
    assert.equal(await page.locator('#enter-vr').innerText(), 'In VR');
    await page.evaluate(() => window.eyelevel.exitVR());
    assert.deepEqual(page.problems, []);
    await page.close();
  });
});
