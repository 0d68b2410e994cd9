// End-to-end: the shipped example room → `eyelevel ldi build` → `eyelevel export` → `eyelevel
// serve` → the viewer in Debian's headless Chromium (SwiftShader WebGL2) with the IWER headset →
// its eye views compared with `eyelevel ldi render --perspective` of the same LDI.
import assert from 'node:assert/strict';
import { mkdir, mkdtemp, readFile, rm, writeFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import validator from 'gltf-validator';
import {
  RESULTS_DIR,
  buildExampleLdi,
  capture,
  coverage,
  coveredMask,
  eyelevel,
  launchBrowser,
  openViewer,
  psnr,
  renderReference,
  requireTools,
  round,
  startServer,
  writePng,
} from './helpers.mjs';

const CAPTURE_M = 1.4;
const TALL_M = 1.8;
const VIEWS = [
  { yawDeg: 0, pitchDeg: 0 },
  { yawDeg: 90, pitchDeg: -15 },
];
// Thresholds. The measured values (SwiftShader, 512x512 eye, example room) are in README.md;
// each bound leaves a wide margin below them.
const MIN_MATCH_DB = 25; // viewer vs the C++ render at the same eye height
const MIN_HEIGHT_MARGIN_DB = 10; // matching the right height beats the wrong one by this much
const MIN_SAME_DB = 40; // 'capture' condition: frames at two head heights are the same
const MIN_COVERAGE = 0.98; // share of pixels the scene covers in an eye view

const metrics = { psnr_db: {} };
let tmp;
let ldi;
let server;
let browser;
const references = new Map(); // "eye|yaw|pitch|hfov|WxH" -> image

function refKey(eyeM, v) {
  return `${eyeM}|${v.yawDeg}|${v.pitchDeg}|${v.hfovDeg}|${v.width}x${v.height}`;
}

// References for the views (with hfov and size) at eye height eyeM, one `ldi render` per height.
async function referencesFor(eyeM, views) {
  const missing = views.filter((v) => !references.has(refKey(eyeM, v)));
  if (missing.length) {
    const dir = path.join(tmp, 'ref', `eye_${Math.round(eyeM * 1000)}mm_${references.size}`);
    const images = await renderReference(ldi, eyeM, missing, dir);
    missing.forEach((v, i) => references.set(refKey(eyeM, v), images[i]));
    await Promise.all(
      missing.map((v, i) => writePng(path.join(RESULTS_DIR, `ref_${Math.round(eyeM * 100)}cm_yaw${v.yawDeg}_pitch${v.pitchDeg}.png`), images[i])),
    );
  }
  return views.map((v) => references.get(refKey(eyeM, v)));
}

// The perspective camera of a captured eye view, as `ldi render --perspective` wants it.
function viewOf(shot) {
  const v = shot.frame.views[0];
  const hfov = Math.round(v.hfovDeg * 1000) / 1000;
  assert.ok(v.symmetric, 'the eye projection is symmetric (a pinhole centred on the view)');
  assert.ok(Math.abs(v.hfovDeg - hfov) < 1e-3, `hfov ${v.hfovDeg} is a round number`);
  assert.equal(v.viewport[2], shot.width);
  assert.equal(v.viewport[3], shot.height);
  // Square pixels: the vertical fov follows from the horizontal one and the aspect.
  const vfov = (2 * Math.atan((Math.tan((v.hfovDeg * Math.PI) / 360) * shot.height) / shot.width) * 180) / Math.PI;
  assert.ok(Math.abs(vfov - v.vfovDeg) < 1e-3, `square pixels (vfov ${v.vfovDeg} vs ${vfov})`);
  return { yawDeg: round(v.yawDeg, 3), pitchDeg: round(v.pitchDeg, 3), hfovDeg: hfov, width: shot.width, height: shot.height };
}

// PSNRs for metrics.json, 2 decimals; identical images are "identical" (JSON has no Infinity).
function dbTable(m) {
  return Object.fromEntries(Object.entries(m).map(([k, x]) => [k, Number.isFinite(x) ? round(x) : 'identical']));
}

function matchDb(shot, ref) {
  return psnr(shot, ref, coveredMask(shot)).db;
}

async function headShot(page, head, name) {
  await page.evaluate((h) => window.eyelevel.setHead(h), head);
  await page.evaluate(() => window.eyelevel.waitFrames(2));
  const shot = await capture(page);
  assert.equal(shot.frame.mode, 'xr');
  const v = shot.frame.views[0];
  assert.ok(Math.abs(shot.frame.headY - head.y) < 1e-5, `head at ${head.y} m (got ${shot.frame.headY})`);
  assert.ok(Math.abs(v.yawDeg - head.yawDeg) < 1e-3, `view yaw ${v.yawDeg} = head yaw ${head.yawDeg}`);
  assert.ok(Math.abs(v.pitchDeg - head.pitchDeg) < 1e-3, `view pitch ${v.pitchDeg} = head pitch ${head.pitchDeg}`);
  assert.ok(coverage(shot) >= MIN_COVERAGE, `${name}: the scene covers ${coverage(shot)} of the view`);
  await writePng(path.join(RESULTS_DIR, `${name}.png`), shot);
  return shot;
}

describe('EyeLevel viewer in headless Chromium', () => {
  before(async () => {
    requireTools();
    await mkdir(RESULTS_DIR, { recursive: true });
    tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-web-test-'));
    ldi = path.join(tmp, 'room.ldi');
    const scenes = path.join(tmp, 'scenes');
    await mkdir(scenes);
    const t0 = Date.now();
    await buildExampleLdi(ldi, { captureHeightM: CAPTURE_M });
    await eyelevel(['--quiet', 'export', ldi, '-o', path.join(scenes, 'room.glb')]);
    metrics.manifest = JSON.parse(await readFile(path.join(scenes, 'room.json'), 'utf8'));
    metrics.setup_s = round((Date.now() - t0) / 1000, 2);
    server = await startServer(scenes);
    browser = await launchBrowser();
    metrics.browser = browser.context.browser()?.version() ?? null;
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    if (tmp) await rm(tmp, { recursive: true, force: true });
    await mkdir(RESULTS_DIR, { recursive: true });
    await writeFile(path.join(RESULTS_DIR, 'metrics.json'), `${JSON.stringify(metrics, null, 2)}\n`);
    console.log(`metrics: ${path.join(RESULTS_DIR, 'metrics.json')}\n${JSON.stringify(metrics, null, 2)}`);
  });

  it('exports a glb the Khronos glTF validator accepts without errors or warnings', async () => {
    const bytes = new Uint8Array(await readFile(path.join(tmp, 'scenes', 'room.glb')));
    const report = await validator.validateBytes(bytes, { maxIssues: 20 });
    const messages = report.issues.messages.map((m) => `${m.code} ${m.message} ${m.pointer ?? ''}`);
    assert.equal(report.issues.numErrors, 0, messages.join('\n'));
    assert.equal(report.issues.numWarnings, 0, messages.join('\n'));
    assert.deepEqual(report.info.extensionsUsed, ['KHR_materials_unlit', 'EXT_meshopt_compression']);
    // The validator does not implement EXT_meshopt_compression (one info: UNSUPPORTED_EXTENSION)
    // and so cannot see the compressed accessor data: the same LDI exported uncompressed is
    // validated in full below.
    const infos = report.issues.messages.filter((m) => m.severity === 2).map((m) => m.code);
    assert.deepEqual(infos, ['UNSUPPORTED_EXTENSION'], messages.join('\n'));
    assert.equal(report.info.totalTriangleCount, metrics.manifest.triangles);
    const plainGlb = path.join(tmp, 'plain.glb');
    await eyelevel(['--quiet', 'export', ldi, '-o', plainGlb, '--geometry-compression', 'none']);
    const plain = await validator.validateBytes(new Uint8Array(await readFile(plainGlb)), { maxIssues: 20 });
    const plainMessages = plain.issues.messages.map((m) => `${m.code} ${m.message} ${m.pointer ?? ''}`);
    assert.equal(plain.issues.numErrors, 0, plainMessages.join('\n'));
    assert.equal(plain.issues.numWarnings, 0, plainMessages.join('\n'));
    assert.equal(plain.issues.numInfos, 0, plainMessages.join('\n'));
    assert.deepEqual(plain.info.extensionsUsed, ['KHR_materials_unlit']);
    assert.equal(plain.info.totalTriangleCount, metrics.manifest.triangles);
    metrics.gltf_validator = {
      version: report.validatorVersion,
      errors: report.issues.numErrors,
      warnings: report.issues.numWarnings,
      infos: report.issues.numInfos,
      triangles: report.info.totalTriangleCount,
      uncompressed: { errors: plain.issues.numErrors, warnings: plain.issues.numWarnings, infos: plain.issues.numInfos },
    };
  });

  it('lists and loads the exported scene', async () => {
    const index = await (await fetch(`${server.url}/scenes/index.json`)).json();
    assert.deepEqual(index.scenes.map((s) => s.name), ['room']);
    const page = await openViewer(browser.context, `${server.url}/?ui=1&stats=1`);
    const info = await page.evaluate(() => ({
      stats: { ...window.eyelevel.stats },
      manifest: window.eyelevel.state.manifest,
      gpu: window.eyelevel.gpu,
      error: window.eyelevel.error,
      hud: document.getElementById('hud').innerText,
    }));
    assert.equal(info.error, null);
    assert.equal(info.manifest.capture_height_m, CAPTURE_M);
    assert.ok(info.stats.triangles > 1000, `triangles ${info.stats.triangles}`);
    assert.equal(info.stats.triangles, info.manifest.triangles, 'the viewer draws the triangles the manifest counts');
    assert.match(info.hud, /capture height\s+1\.40 m/);
    metrics.triangles = info.stats.triangles;
    metrics.triangles_per_layer = info.manifest.triangles_per_layer;
    metrics.gpu = info.gpu;
    assert.deepEqual(page.problems, []);
    await page.close();
  });

  it('emulated headset (adapted): eye views match the C++ render at 1.40 m and 1.80 m', async () => {
    const page = await openViewer(browser.context, `${server.url}/?emulate=1&ui=0`);
    await page.evaluate(() => window.eyelevel.setHead({ y: 1.4 }));
    await page.evaluate(() => window.eyelevel.enterVR());
    const shots = {};
    for (const eyeM of [CAPTURE_M, TALL_M]) {
      for (const v of VIEWS) {
        const name = `xr_adapted_${Math.round(eyeM * 100)}cm_yaw${v.yawDeg}_pitch${v.pitchDeg}`;
        shots[name] = { eyeM, view: v, shot: await headShot(page, { x: 0, y: eyeM, z: 0, ...v }, name) };
        assert.ok(Math.abs(shots[name].shot.frame.viewpointY - eyeM) < 1e-5, 'adapted: viewpoint at the head height');
      }
    }
    // Frame time of the eye view (SwiftShader: WebGL rasterized on the CPU).
    await page.evaluate(() => window.eyelevel.setHead({ y: 1.4 }));
    const timing = await page.evaluate(() => window.eyelevel.measure(20));
    metrics.frame_time = {
      renderer: 'SwiftShader (CPU rasterizer), headless Chromium',
      eye_view: `${timing.canvas[0]}x${timing.canvas[1]} mono`,
      render_and_sync_ms: round(timing.syncMs, 1),
      render_cpu_submit_ms: round(timing.cpuMs, 2),
      triangles_drawn_per_frame: timing.trianglesDrawn,
      frame_interval_ms: round(timing.rafIntervalMs, 1),
      frames: timing.frames,
    };
    console.log(`frame time (SwiftShader CPU rendering, ${metrics.frame_time.eye_view}): ${timing.syncMs.toFixed(1)} ms render+sync, ${timing.rafIntervalMs.toFixed(1)} ms between frames; ${metrics.triangles ?? '?'} triangles`);
    assert.ok(timing.syncMs > 0 && timing.rafIntervalMs > 0);
    // One real view (mono): every triangle is drawn once, none for the empty right viewport.
    assert.equal(timing.trianglesDrawn, await page.evaluate(() => window.eyelevel.stats.triangles));
    await page.evaluate(() => window.eyelevel.exitVR());

    for (const v of VIEWS) {
      const key = (eyeM) => `xr_adapted_${Math.round(eyeM * 100)}cm_yaw${v.yawDeg}_pitch${v.pitchDeg}`;
      const low = shots[key(CAPTURE_M)].shot;
      const high = shots[key(TALL_M)].shot;
      const camera = viewOf(low);
      assert.deepEqual(viewOf(high), camera);
      const [ref140] = await referencesFor(CAPTURE_M, [camera]);
      const [ref180] = await referencesFor(TALL_M, [camera]);
      const m = {
        at_140_vs_ref_140: matchDb(low, ref140),
        at_180_vs_ref_180: matchDb(high, ref180),
        at_180_vs_ref_140: matchDb(high, ref140),
        at_140_vs_ref_180: matchDb(low, ref180),
        at_140_vs_at_180: psnr(low, high, (i) => coveredMask(low)(i) && coveredMask(high)(i)).db,
      };
      metrics.psnr_db[`adapted_yaw${v.yawDeg}_pitch${v.pitchDeg}`] = dbTable(m);
      const label = `yaw ${v.yawDeg} pitch ${v.pitchDeg}`;
      assert.ok(m.at_140_vs_ref_140 >= MIN_MATCH_DB, `${label}: 1.40 m view vs reference ${m.at_140_vs_ref_140} dB`);
      assert.ok(m.at_180_vs_ref_180 >= MIN_MATCH_DB, `${label}: 1.80 m view vs reference ${m.at_180_vs_ref_180} dB`);
      // The frames differ as they should: each matches its own height clearly better.
      assert.ok(m.at_180_vs_ref_180 - m.at_180_vs_ref_140 >= MIN_HEIGHT_MARGIN_DB, `${label}: 1.80 m view prefers the 1.80 m reference by ${m.at_180_vs_ref_180 - m.at_180_vs_ref_140} dB`);
      assert.ok(m.at_140_vs_ref_140 - m.at_140_vs_ref_180 >= MIN_HEIGHT_MARGIN_DB, `${label}: 1.40 m view prefers the 1.40 m reference by ${m.at_140_vs_ref_140 - m.at_140_vs_ref_180} dB`);
      assert.ok(m.at_140_vs_at_180 <= m.at_180_vs_ref_180 - MIN_HEIGHT_MARGIN_DB, `${label}: the 1.40 and 1.80 m views differ (${m.at_140_vs_at_180} dB between them)`);
    }
    assert.deepEqual(page.problems, []);
    await page.close();
  });

  it("emulated headset ('capture'): the view stays at the capture height whatever the head does", async () => {
    const page = await openViewer(browser.context, `${server.url}/?emulate=1&ui=0&condition=capture`);
    await page.evaluate(() => window.eyelevel.enterVR());
    const v = VIEWS[0];
    const low = await headShot(page, { x: 0, y: CAPTURE_M, z: 0, ...v }, 'xr_capture_head140cm');
    const high = await headShot(page, { x: 0, y: TALL_M, z: 0, ...v }, 'xr_capture_head180cm');
    for (const shot of [low, high]) {
      assert.ok(Math.abs(shot.frame.viewpointY - CAPTURE_M) < 1e-5, `viewpoint ${shot.frame.viewpointY} m = capture height`);
      assert.ok(Math.abs(shot.frame.dy) < 1e-5);
    }
    const same = psnr(low, high).db;
    const [ref140] = await referencesFor(CAPTURE_M, [viewOf(low)]);
    const m = { head_140_vs_head_180: same, head_180_vs_ref_140: matchDb(high, ref140), head_140_vs_ref_140: matchDb(low, ref140) };
    metrics.psnr_db.capture_yaw0_pitch0 = dbTable(m);
    assert.ok(same >= MIN_SAME_DB, `frames at head 1.40 and 1.80 m: ${same} dB apart`);
    assert.ok(m.head_180_vs_ref_140 >= MIN_MATCH_DB, `head at 1.80 m vs the 1.40 m reference: ${m.head_180_vs_ref_140} dB`);
    await page.evaluate(() => window.eyelevel.exitVR());
    assert.deepEqual(page.problems, []);
    await page.close();
  });

  it('desktop: the eye-height slider and the original/adapted toggle set the viewpoint', async () => {
    const page = await openViewer(browser.context, `${server.url}/?eye_cm=140&fov=90&yaw=0&pitch=0`);
    const camera = { yawDeg: 0, pitchDeg: 0, hfovDeg: 90, width: 512, height: 512 };
    const [ref140] = await referencesFor(CAPTURE_M, [camera]);
    const [ref180] = await referencesFor(TALL_M, [camera]);
    // Move the slider as a user would: set its value and fire 'input'.
    await page.locator('#eye-cm').evaluate((slider) => {
      slider.value = '180';
      slider.dispatchEvent(new Event('input', { bubbles: true }));
    });
    await page.screenshot({ path: path.join(RESULTS_DIR, 'desktop_adapted_180cm_page.png') });
    const adapted = await capture(page);
    assert.equal(adapted.frame.mode, 'desktop');
    assert.ok(Math.abs(adapted.frame.viewpointY - 1.8) < 1e-9, `slider 180 cm → eye at ${adapted.frame.viewpointY} m`);
    assert.equal(await page.locator('#eye-cm-value').innerText(), '180 cm');
    assert.deepEqual(viewOf(adapted), camera);
    await writePng(path.join(RESULTS_DIR, 'desktop_adapted_180cm.png'), adapted);

    await page.locator('#toggle-original').click();
    const original = await capture(page);
    assert.equal(original.frame.condition, 'capture');
    assert.ok(Math.abs(original.frame.viewpointY - CAPTURE_M) < 1e-9, `original → eye at ${original.frame.viewpointY} m`);
    await writePng(path.join(RESULTS_DIR, 'desktop_original.png'), original);

    const m = {
      adapted_180_vs_ref_180: matchDb(adapted, ref180),
      adapted_180_vs_ref_140: matchDb(adapted, ref140),
      original_vs_ref_140: matchDb(original, ref140),
      original_vs_ref_180: matchDb(original, ref180),
      original_vs_adapted_180: psnr(original, adapted).db,
    };
    metrics.psnr_db.desktop_yaw0_pitch0 = dbTable(m);
    assert.ok(m.adapted_180_vs_ref_180 >= MIN_MATCH_DB, `desktop at 1.80 m vs reference: ${m.adapted_180_vs_ref_180} dB`);
    assert.ok(m.original_vs_ref_140 >= MIN_MATCH_DB, `desktop original vs 1.40 m reference: ${m.original_vs_ref_140} dB`);
    assert.ok(m.adapted_180_vs_ref_180 - m.adapted_180_vs_ref_140 >= MIN_HEIGHT_MARGIN_DB, 'slider view prefers its own height');
    assert.ok(m.original_vs_ref_140 - m.original_vs_ref_180 >= MIN_HEIGHT_MARGIN_DB, 'original view prefers the capture height');
    assert.ok(m.original_vs_adapted_180 <= m.adapted_180_vs_ref_180 - MIN_HEIGHT_MARGIN_DB, `original and adapted differ (${m.original_vs_adapted_180} dB)`);

    // Back to adapted; the slider still rules the height.
    await page.locator('#toggle-original').click();
    await page.locator('#eye-cm').evaluate((slider) => {
      slider.value = '140';
      slider.dispatchEvent(new Event('input', { bubbles: true }));
    });
    const back = await capture(page);
    assert.equal(back.frame.condition, 'adapted');
    assert.ok(Math.abs(back.frame.viewpointY - 1.4) < 1e-9);
    assert.deepEqual(page.problems, []);
    await page.close();
  });

  it('says clearly when the scene cannot be loaded', async () => {
    const page = await browser.context.newPage();
    await page.goto(`${server.url}/?scene=/scenes/missing.json`);
    await page.waitForFunction(() => window.eyelevel && window.eyelevel.error !== null);
    const text = await page.locator('#error').innerText();
    assert.match(text, /Cannot show the scene: scene manifest .*missing\.json: HTTP 404/);
    assert.ok(await page.locator('#error').isVisible());
    await page.close();
  });
});
