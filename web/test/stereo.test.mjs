// The headset's two eyes against the stereo file (issue 18, item 2): `eyelevel ldi render
// --stereo top-bottom --ipd-mm 64` writes an omnidirectional-stereo (ODS) panorama per eye (left
// on top); the viewer, with the IWER headset in stereo (?emulate=1&stereo=1&ipd_mm=64), draws two
// pinhole eyes 64 mm apart. For the centre column of a view the two models cast the same rays (an
// ODS eye for longitude theta sits at -IPD/2 (left) or +IPD/2 (right) along the right vector of
// theta and looks along theta, as a pinhole eye of a head turned to theta does), so a narrow strip
// around each eye view's centre must match the same eye of the file, and match it clearly better
// than the other eye: the margin is what fails if the viewer swapped the eyes or ignored the IPD.
import assert from 'node:assert/strict';
import { mkdir, mkdtemp, rm, writeFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import {
  RESULTS_DIR,
  buildExampleLdi,
  capture,
  cropRows,
  equirectToPerspective,
  eyelevel,
  launchBrowser,
  lonLat,
  openViewer,
  perspectiveDirection,
  psnr,
  readPng,
  renderReference,
  requireTools,
  round,
  startServer,
  writePng,
} from './helpers.mjs';

const CAPTURE_M = 1.4;
const HEAD_M = 1.6; // IWER's default head height; the eye centre of both the headset and the file
const IPD_MM = 64;
const EYE_PX = 512; // each eye's viewport: half of a 1024 x 512 canvas, 90 degrees square
// Head directions with near geometry in the centre strip: the table top (about 2 m away) and the
// floor before it, the table's right end and leg, the cabinet on the right-hand wall, each with
// the floor below and the wall above. The first one is also shot with the IPD set to 0 (the
// control at the end).
const VIEWS = [
  { yawDeg: -20, pitchDeg: -25 },
  { yawDeg: 0, pitchDeg: -15 },
  { yawDeg: 80, pitchDeg: -10 },
];
// The compared strip: +-STRIP_DEG of horizontal angle around each eye view's centre column, and
// only where |latitude| <= MAX_LAT_DEG (the file's eye separation fades out from 60 degrees).
const STRIP_DEG = 4;
const MAX_LAT_DEG = 58;
// Thresholds (measured values in README.md and test-results/stereo-metrics.json).
const MIN_SAMPLER_DB = 50; // the JS sampler vs `ldi render --perspective` of the same mono file
const MIN_EYE_DB = 35; // headset eye vs the same eye of the file, in the strip
const MIN_EYE_MARGIN_DB = 8; // ... better than vs the other eye of the file by this much
const MIN_STRIP_COVERED = 0.95; // share of the strip's pixels the viewer covered fully

const metrics = { views: {} };
let tmp;
let ldi;
let fileEyes; // {left, right}: the two equirect halves of the top-bottom file
let server;
let browser;

// Pixel (x, y) of an eye view is compared when it lies in the central strip and below
// MAX_LAT_DEG of latitude.
function inStrip(camera) {
  const f = (0.5 * camera.width) / Math.tan((camera.hfovDeg * Math.PI) / 360);
  const half = f * Math.tan((STRIP_DEG * Math.PI) / 180);
  const maxLat = (MAX_LAT_DEG * Math.PI) / 180;
  return (x, y) =>
    Math.abs(x + 0.5 - 0.5 * camera.width) <= half && Math.abs(lonLat(perspectiveDirection(camera, x, y)).lat) <= maxLat;
}

// Eye views of the file for `camera`, within the strip only.
function fileViews(camera) {
  const include = inStrip(camera);
  return { left: equirectToPerspective(fileEyes.left, camera, include), right: equirectToPerspective(fileEyes.right, camera, include) };
}

// PSNR of a headset eye view against a file view over the strip pixels the viewer covered fully.
function stripDb(shot, fileView) {
  return psnr(shot, fileView, (i) => fileView.data[4 * i + 3] === 255 && shot.data[4 * i + 3] === 255);
}

function stripCovered(shot, fileView) {
  let strip = 0;
  let covered = 0;
  for (let i = 0; i < shot.width * shot.height; i++) {
    if (fileView.data[4 * i + 3] !== 255) continue;
    strip += 1;
    if (shot.data[4 * i + 3] === 255) covered += 1;
  }
  return covered / strip;
}

// Both eyes of the next frames with the head at `head`: {left, right} captures.
async function eyeShots(page, head) {
  await page.evaluate((h) => window.eyelevel.setHead(h), head);
  await page.evaluate(() => window.eyelevel.waitFrames(2));
  const left = await capture(page, 0);
  const right = await capture(page, 1);
  return { left, right };
}

// Checks that the frame has the two eyes the file assumes: 512 x 512 halves of the canvas (left
// eye on the left), 90 degree symmetric pinholes along the head's direction, IPD_MM apart along
// the head's right vector (cos yaw, 0, sin yaw), centred on the head. Returns the eye camera.
function checkEyes(frame, head, ipdMm) {
  assert.equal(frame.mode, 'xr');
  assert.equal(frame.views.length, 2, 'two eye views');
  assert.deepEqual(frame.views.map((v) => v.viewport), [
    [0, 0, EYE_PX, EYE_PX],
    [EYE_PX, 0, EYE_PX, EYE_PX],
  ]);
  assert.ok(Math.abs(frame.viewpointY - HEAD_M) < 1e-5, `viewpoint at ${frame.viewpointY} m`);
  const yaw = (head.yawDeg * Math.PI) / 180;
  const right = [Math.cos(yaw), 0, Math.sin(yaw)];
  frame.views.forEach((v, k) => {
    const side = k === 0 ? -1 : 1;
    assert.ok(v.symmetric, 'symmetric eye projection');
    assert.ok(Math.abs(v.hfovDeg - 90) < 1e-3 && Math.abs(v.vfovDeg - 90) < 1e-3, `fov ${v.hfovDeg} x ${v.vfovDeg}`);
    assert.ok(Math.abs(v.yawDeg - head.yawDeg) < 1e-3 && Math.abs(v.pitchDeg - head.pitchDeg) < 1e-3, `eye ${k} looks along the head`);
    const want = [head.x + (side * ipdMm * right[0]) / 2000, head.y, head.z + (side * ipdMm * right[2]) / 2000];
    v.position.forEach((p, c) => assert.ok(Math.abs(p - want[c]) < 1e-5, `eye ${k} at ${v.position} (want ${want})`));
  });
  return { yawDeg: head.yawDeg, pitchDeg: head.pitchDeg, hfovDeg: 90, width: EYE_PX, height: EYE_PX };
}

// The four strip PSNRs of one head direction.
function compareEyes(shots, camera) {
  const file = fileViews(camera);
  const own = stripDb(shots.left, file.left);
  return {
    file,
    db: {
      left_vs_file_left: own.db,
      left_vs_file_right: stripDb(shots.left, file.right).db,
      right_vs_file_right: stripDb(shots.right, file.right).db,
      right_vs_file_left: stripDb(shots.right, file.left).db,
      file_left_vs_file_right: psnr(file.left, file.right, (i) => file.left.data[4 * i + 3] === 255).db,
    },
    pixels: own.pixels,
    covered: Math.min(stripCovered(shots.left, file.left), stripCovered(shots.right, file.right)),
  };
}

function dbTable(m) {
  return Object.fromEntries(Object.entries(m).map(([k, x]) => [k, Number.isFinite(x) ? round(x) : 'identical']));
}

describe('headset stereo vs the ODS stereo file', () => {
  before(async () => {
    requireTools();
    await mkdir(RESULTS_DIR, { recursive: true });
    tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-stereo-test-'));
    ldi = path.join(tmp, 'room.ldi');
    const scenes = path.join(tmp, 'scenes');
    await mkdir(scenes);
    const t0 = Date.now();
    await buildExampleLdi(ldi, { captureHeightM: CAPTURE_M });
    await eyelevel(['--quiet', 'export', ldi, '-o', path.join(scenes, 'room.glb')]);
    const tb = path.join(tmp, 'stereo_tb.png');
    await eyelevel(['--quiet', 'ldi', 'render', ldi, '--eye-height-m', String(HEAD_M), '--stereo', 'top-bottom', '--ipd-mm', String(IPD_MM), '-o', tb]);
    const packed = await readPng(tb);
    assert.equal(packed.width, packed.height, 'top-bottom: two 2:1 panoramas stacked (W x 2H, W = 2H)');
    const h = packed.height / 2;
    fileEyes = { left: cropRows(packed, 0, h), right: cropRows(packed, h, h) };
    metrics.file = { path: 'ldi render --stereo top-bottom', ipd_mm: IPD_MM, eye_height_m: HEAD_M, size: [packed.width, packed.height] };
    metrics.setup_s = round((Date.now() - t0) / 1000, 2);
    server = await startServer(scenes);
    browser = await launchBrowser();
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    if (tmp) await rm(tmp, { recursive: true, force: true });
    await mkdir(RESULTS_DIR, { recursive: true });
    await writeFile(path.join(RESULTS_DIR, 'stereo-metrics.json'), `${JSON.stringify(metrics, null, 2)}\n`);
  });

  it('the test sampler (equirect -> perspective) matches `ldi render --perspective` on a mono file', async () => {
    const camera = { yawDeg: -20, pitchDeg: -20, hfovDeg: 90, width: EYE_PX, height: EYE_PX };
    const dir = path.join(tmp, 'mono');
    const [ref] = await renderReference(ldi, HEAD_M, [camera], dir);
    const mine = equirectToPerspective(await readPng(path.join(dir, 'pano.png')), camera);
    const db = psnr(mine, ref).db;
    metrics.sampler_vs_cpp_db = round(db);
    console.log(`stereo: JS sampler vs ldi render --perspective (mono, yaw -20 pitch -20): ${db.toFixed(2)} dB`);
    assert.ok(db >= MIN_SAMPLER_DB, `sampler vs C++ perspective: ${db} dB`);
  });

  it('each headset eye matches its own eye of the file at the view centre, clearly better than the other eye', async () => {
    const page = await openViewer(browser.context, `${server.url}/?emulate=1&stereo=1&ipd_mm=${IPD_MM}&ui=0`, { width: 2 * EYE_PX, height: EYE_PX });
    await page.evaluate((y) => window.eyelevel.setHead({ y }), HEAD_M);
    await page.evaluate(() => window.eyelevel.enterVR());
    for (const v of VIEWS) {
      const head = { x: 0, y: HEAD_M, z: 0, ...v };
      const shots = await eyeShots(page, head);
      const camera = checkEyes(shots.left.frame, head, IPD_MM);
      checkEyes(shots.right.frame, head, IPD_MM);
      const { file, db, pixels, covered } = compareEyes(shots, camera);
      const name = `yaw${v.yawDeg}_pitch${v.pitchDeg}`;
      const margins = { left: db.left_vs_file_left - db.left_vs_file_right, right: db.right_vs_file_right - db.right_vs_file_left };
      metrics.views[name] = { db: dbTable(db), margin_db: dbTable(margins), strip_pixels: pixels, strip_covered: round(covered, 4) };
      console.log(
        `stereo ${name}: left eye vs file left ${db.left_vs_file_left.toFixed(2)} dB, vs file right ${db.left_vs_file_right.toFixed(2)} dB (margin ${margins.left.toFixed(2)}); ` +
          `right eye vs file right ${db.right_vs_file_right.toFixed(2)} dB, vs file left ${db.right_vs_file_left.toFixed(2)} dB (margin ${margins.right.toFixed(2)}); ` +
          `file eyes apart ${db.file_left_vs_file_right.toFixed(2)} dB; ${pixels} px`,
      );
      await writePng(path.join(RESULTS_DIR, `stereo_${name}_left.png`), shots.left);
      await writePng(path.join(RESULTS_DIR, `stereo_${name}_right.png`), shots.right);
      await writePng(path.join(RESULTS_DIR, `stereo_${name}_file_left_strip.png`), file.left);
      await writePng(path.join(RESULTS_DIR, `stereo_${name}_file_right_strip.png`), file.right);
      assert.ok(covered >= MIN_STRIP_COVERED, `${name}: the viewer covers ${covered} of the strip`);
      assert.ok(db.left_vs_file_left >= MIN_EYE_DB, `${name}: left eye vs file left ${db.left_vs_file_left} dB`);
      assert.ok(db.right_vs_file_right >= MIN_EYE_DB, `${name}: right eye vs file right ${db.right_vs_file_right} dB`);
      assert.ok(margins.left >= MIN_EYE_MARGIN_DB, `${name}: left eye prefers the file's left eye by ${margins.left} dB`);
      assert.ok(margins.right >= MIN_EYE_MARGIN_DB, `${name}: right eye prefers the file's right eye by ${margins.right} dB`);
    }

    // Control: the same head with the emulator's IPD set to 0 (a viewer that ignored the IPD).
    // Both eyes then sit at the head centre, half an IPD from either eye of the file, and the
    // margin the assertions above require vanishes.
    await page.evaluate(() => {
      window.eyelevel.emulator.ipd = 0;
    });
    const v = VIEWS[0];
    const head = { x: 0, y: HEAD_M, z: 0, ...v };
    const shots = await eyeShots(page, head);
    const camera = checkEyes(shots.left.frame, head, 0);
    const { db } = compareEyes(shots, camera);
    const margins = { left: db.left_vs_file_left - db.left_vs_file_right, right: db.right_vs_file_right - db.right_vs_file_left };
    metrics.ipd0_control = { view: `yaw${v.yawDeg}_pitch${v.pitchDeg}`, db: dbTable(db), margin_db: dbTable(margins) };
    console.log(
      `stereo control, IPD 0, yaw ${v.yawDeg} pitch ${v.pitchDeg}: left eye vs file left ${db.left_vs_file_left.toFixed(2)} dB, vs file right ${db.left_vs_file_right.toFixed(2)} dB (margin ${margins.left.toFixed(2)}); ` +
        `right eye vs file right ${db.right_vs_file_right.toFixed(2)} dB, vs file left ${db.right_vs_file_left.toFixed(2)} dB (margin ${margins.right.toFixed(2)})`,
    );
    assert.ok(Math.abs(margins.left) < MIN_EYE_MARGIN_DB && Math.abs(margins.right) < MIN_EYE_MARGIN_DB, `IPD 0: margins ${margins.left}, ${margins.right} dB`);
    await page.evaluate(() => window.eyelevel.exitVR());
    assert.deepEqual(page.problems, []);
    await page.close();
  });
});
