// Depth edges in the viewer (issue 18, item 6): no black fringes or specks where a layer is cut,
// and the colours there agree with `eyelevel ldi render`, whose renderer blends a half-pixel
// fringe over what lies behind a cut end and fills uncovered pixels by interpolation. The scene is
// the example room; the views look at the back edge of its table top from above the capture
// height (what lies behind the edge comes into view) and at its front edge and legs from below,
// on the desktop and through the emulated headset. Also unit tests of src/fringe.js.
import assert from 'node:assert/strict';
import { mkdir, mkdtemp, readFile, rm, writeFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { FRINGE_PX, HOLE_FRINGE_PX, buildFringes } from '../src/fringe.js';
import {
  RESULTS_DIR,
  buildExampleLdi,
  capture,
  eyelevel,
  launchBrowser,
  openViewer,
  renderReference,
  requireTools,
  round,
  startServer,
  writePng,
} from './helpers.mjs';

const CAPTURE_M = 1.4;
// Near black: luminance (0-255, Rec. 601) below this, composited over black as a headset shows
// uncovered pixels. The example room has no such pixel in the CPU renders of these views.
const NEAR_BLACK = 40;
// Thresholds. Measured (SwiftShader, example room, test-results/fringe-metrics.json): with the
// fringes no near-black pixel the reference lacks and 36-40 dB (JPEG layer textures; 42-44 dB
// with PNG ones); without them (setFringes(false), recorded there, not asserted) 205-1436 such
// pixels and 26-28 dB.
const MAX_EXTRA_BLACK = 4; // near-black pixels in an edge region that the reference does not have
const MIN_EDGE_DB = 33; // PSNR of an edge region, viewer vs reference

// Edge views: eye height, direction, square size and vertical = horizontal field of view, and
// the region [x, y, w, h] (image pixels, row 0 at the top) around the table's edge.
const DESKTOP_VIEWS = [
  // The back edge of the table top from 40 cm above the capture height, zoomed in.
  { name: 'desktop_back_edge_180cm', eyeM: 1.8, yawDeg: -15, pitchDeg: -22, fovDeg: 30, size: 384, region: [0, 140, 384, 120] },
  // The front edge and a leg from 25 cm below it.
  { name: 'desktop_front_edge_115cm', eyeM: 1.15, yawDeg: -20, pitchDeg: -25, fovDeg: 40, size: 384, region: [0, 0, 384, 384] },
];
// The headset's eye: IWER's 90-degree pinhole over the 512 x 512 canvas (src/emulator.js).
const XR_VIEWS = [
  { name: 'xr_back_edge_180cm', eyeM: 1.8, yawDeg: -15, pitchDeg: -22, fovDeg: 90, size: 512, region: [128, 192, 256, 128] },
  { name: 'xr_front_edge_115cm', eyeM: 1.15, yawDeg: -20, pitchDeg: -25, fovDeg: 90, size: 512, region: [128, 128, 256, 256] },
];

const metrics = {};
let tmp;
let ldi;
let server;
let browser;

function luminance(data, i, alpha = true) {
  const a = alpha ? data[4 * i + 3] / 255 : 1;
  return a * (0.299 * data[4 * i] + 0.587 * data[4 * i + 1] + 0.114 * data[4 * i + 2]);
}

// Compares the region of `shot` (the viewer; alpha 0 = nothing drawn, shown as black) with the
// same region of `ref`: near-black pixels the reference lacks, uncovered pixels, PSNR and the
// mean absolute difference (8-bit RGB).
function edgeMetrics(shot, ref, [x0, y0, w, h]) {
  assert.equal(shot.width, ref.width);
  assert.equal(shot.height, ref.height);
  let extraBlack = 0;
  let uncovered = 0;
  let sq = 0;
  let abs = 0;
  for (let y = y0; y < y0 + h; y++) {
    for (let x = x0; x < x0 + w; x++) {
      const i = y * shot.width + x;
      const a = shot.data[4 * i + 3] / 255;
      if (a < 1) uncovered += 1;
      if (luminance(shot.data, i) < NEAR_BLACK && luminance(ref.data, i, false) >= NEAR_BLACK) extraBlack += 1;
      for (let c = 0; c < 3; c++) {
        const d = a * shot.data[4 * i + c] - ref.data[4 * i + c];
        sq += d * d;
        abs += Math.abs(d);
      }
    }
  }
  const n = 3 * w * h;
  const mse = sq / n;
  return {
    extra_near_black: extraBlack,
    uncovered,
    psnr_db: mse === 0 ? Infinity : 10 * Math.log10((255 * 255) / mse),
    mean_abs_diff: abs / n,
  };
}

function crop(image, [x0, y0, w, h]) {
  const data = new Uint8Array(w * h * 4);
  for (let y = 0; y < h; y++) {
    data.set(image.data.subarray(4 * ((y0 + y) * image.width + x0), 4 * ((y0 + y) * image.width + x0 + w)), 4 * y * w);
  }
  return { width: w, height: h, data };
}

// Captures the view with and without the fringes (window.eyelevel.setFringes), renders the
// reference, saves the regions and returns the metrics of both.
async function compareView(page, view, shoot) {
  const [ref] = await renderReference(
    ldi,
    view.eyeM,
    [{ yawDeg: view.yawDeg, pitchDeg: view.pitchDeg, hfovDeg: view.fovDeg, width: view.size, height: view.size }],
    path.join(tmp, 'ref', view.name),
  );
  await page.evaluate(() => window.eyelevel.setFringes(false));
  const without = await shoot();
  await page.evaluate(() => window.eyelevel.setFringes(true));
  const shot = await shoot();
  const v = shot.frame.views[0];
  assert.equal(shot.width, view.size);
  assert.equal(shot.height, view.size);
  assert.ok(Math.abs(v.hfovDeg - view.fovDeg) < 1e-6 && Math.abs(v.vfovDeg - view.fovDeg) < 1e-6, `fov ${v.hfovDeg} x ${v.vfovDeg}`);
  assert.ok(Math.abs(v.yawDeg - view.yawDeg) < 1e-6 && Math.abs(v.pitchDeg - view.pitchDeg) < 1e-6);
  assert.ok(Math.abs(shot.frame.viewpointY - view.eyeM) < 1e-6, `viewpoint ${shot.frame.viewpointY} m`);
  for (const [suffix, image] of [['viewer', shot], ['viewer_no_fringes', without], ['ref', ref]]) {
    await writePng(path.join(RESULTS_DIR, `fringe_${view.name}_${suffix}.png`), crop(image, view.region));
  }
  const m = { with_fringes: edgeMetrics(shot, ref, view.region), without_fringes: edgeMetrics(without, ref, view.region) };
  metrics[view.name] = Object.fromEntries(
    Object.entries(m).map(([k, o]) => [k, Object.fromEntries(Object.entries(o).map(([key, x]) => [key, round(x)]))]),
  );
  return m.with_fringes;
}

// The problems of an edge region's metrics, as messages (none when it passes).
function edgeProblems(name, m) {
  const problems = [];
  if (m.extra_near_black > MAX_EXTRA_BLACK) {
    problems.push(`${name}: ${m.extra_near_black} near-black pixels the CPU render does not have (${m.uncovered} uncovered)`);
  }
  if (!(m.psnr_db >= MIN_EDGE_DB)) problems.push(`${name}: edge region ${m.psnr_db.toFixed(2)} dB vs the CPU render`);
  return problems;
}

describe('fringe geometry (src/fringe.js)', () => {
  // Two layer meshes of an 8 x 4 LDI whose samples are all 2 m from the eye: layer 0 is the
  // rectangle of pixel centres (2..4, 1..2) as two triangles, layer 1 the cell (4..5, 1..2)
  // joined to it along x = 4. u = (x + 0.5) / W, v = (y + 0.5) / H.
  const W = 8;
  const H = 4;
  const eye = [0, 1.5, 0];
  const vertex = (x, y, r = 2) => {
    const u = (x + 0.5) / W;
    const v = (y + 0.5) / H;
    const lon = (u - 0.5) * 2 * Math.PI;
    const lat = (0.5 - v) * Math.PI;
    return { p: [eye[0] + r * Math.cos(lat) * Math.sin(lon), eye[1] + r * Math.sin(lat), eye[2] - r * Math.cos(lat) * Math.cos(lon)], uv: [u, v] };
  };
  const mesh = (corners, triangles) => ({
    positions: new Float32Array(corners.flatMap(([x, y, r]) => vertex(x, y, r).p)),
    uvs: new Float32Array(corners.flatMap(([x, y]) => vertex(x, y).uv)),
    indices: new Uint32Array(triangles.flat()),
  });
  const layer0 = mesh([[2, 1], [2, 2], [4, 2], [4, 1]], [[0, 1, 2], [0, 2, 3]]);
  const layer1 = mesh([[4, 1], [4, 2], [5, 2], [5, 1]], [[0, 1, 2], [0, 2, 3]]);

  // Pixel coordinates and radial depth of every fringe vertex.
  function pixels(positions) {
    const out = [];
    for (let i = 0; i < positions.length; i += 3) {
      const d = [positions[i] - eye[0], positions[i + 1] - eye[1], positions[i + 2] - eye[2]];
      const r = Math.hypot(...d);
      const lon = Math.atan2(d[0], -d[2]);
      const lat = Math.asin(d[1] / r);
      out.push({ x: (lon / (2 * Math.PI) + 0.5) * W - 0.5, y: (0.5 - lat / Math.PI) * H - 0.5, r });
    }
    return out;
  }

  it('puts a strip around the border of the union of the layers, not along their shared edge', () => {
    const { layers, borderEdges, borderVertices } = buildFringes([layer0, layer1], { width: W, height: H, eye });
    // The union is the rectangle (2..5, 1..2): its border has 6 edges (3 of each layer) and 6
    // vertices; the edge x = 4 that the layers share is inside it.
    assert.equal(borderEdges, 6);
    assert.equal(borderVertices, 6);
    for (const [w, widthPx] of [FRINGE_PX, HOLE_FRINGE_PX].entries()) {
      const points = layers.flatMap((l) => pixels(l.positions[w]));
      for (const { x, y, r } of points) {
        assert.ok(Math.abs(r - 2) < 1e-5, `fringe at the samples' depth (r ${r})`);
        // On or outside the rectangle, at most widthPx (and the fans' circumscribed reach) out.
        const out = Math.max(2 - x, x - 5, 1 - y, y - 2, 0);
        const inside = x > 2 + 1e-4 && x < 5 - 1e-4 && y > 1 + 1e-4 && y < 2 - 1e-4;
        assert.ok(!inside, `fringe vertex (${x}, ${y}) inside the mesh`);
        assert.ok(out <= widthPx / Math.cos(Math.PI / 8) + 1e-4, `fringe vertex (${x}, ${y}) ${out} px out`);
      }
      // The corners are filled: the point half the width out along the diagonal is reached.
      const reach = Math.max(...points.map(({ x, y }) => Math.min(x - 5, 1 - y)));
      assert.ok(reach >= widthPx * Math.SQRT1_2 - 1e-4, `corner fan reaches ${reach} px`);
    }
    // Each layer's fringe samples its own texture at its own samples' texel centres.
    for (const [k, l] of layers.entries()) {
      const source = [layer0, layer1][k];
      const texels = new Set();
      for (let i = 0; i < source.uvs.length; i += 2) texels.add(`${source.uvs[i]},${source.uvs[i + 1]}`);
      for (let i = 0; i < l.uvs.length; i += 2) assert.ok(texels.has(`${l.uvs[i]},${l.uvs[i + 1]}`));
    }
    // Two strip triangles per border edge, and fans: a half disc (4 triangles of 45 degrees) at
    // each of the two straight border vertices, 3/4 of a disc (6) at each of the four corners.
    assert.equal(layers[0].triangles + layers[1].triangles, 2 * 6 + 2 * 4 + 4 * 6);
  });

  it('orders the fringe triangles nearest first', () => {
    // One mesh: a triangle 5 m out, then the rectangle 2 m out.
    const both = mesh([[0, 1, 5], [0, 2, 5], [1, 2, 5], [2, 1], [2, 2], [4, 2], [4, 1]], [[0, 1, 2], [3, 4, 5], [3, 5, 6]]);
    const [fringe] = buildFringes([both], { width: W, height: H, eye }).layers;
    const depth = pixels(fringe.positions[0]).map((p) => p.r);
    assert.ok(Math.abs(depth[0] - 2) < 1e-5 && Math.abs(depth[depth.length - 1] - 5) < 1e-5);
    for (let i = 1; i < depth.length; i++) assert.ok(depth[i] >= depth[i - 1] - 1e-5, `vertex ${i}: ${depth[i]} m after ${depth[i - 1]} m`);
  });
});

describe('depth edges in the viewer (headless Chromium) vs eyelevel ldi render', () => {
  before(async () => {
    requireTools();
    await mkdir(RESULTS_DIR, { recursive: true });
    tmp = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-web-fringe-test-'));
    ldi = path.join(tmp, 'room.ldi');
    const scenes = path.join(tmp, 'scenes');
    await mkdir(scenes);
    await buildExampleLdi(ldi, { captureHeightM: CAPTURE_M });
    await eyelevel(['--quiet', 'export', ldi, '-o', path.join(scenes, 'room.glb')]);
    metrics.manifest_triangles = JSON.parse(await readFile(path.join(scenes, 'room.json'), 'utf8')).triangles;
    server = await startServer(scenes);
    browser = await launchBrowser();
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
    if (tmp) await rm(tmp, { recursive: true, force: true });
    await mkdir(RESULTS_DIR, { recursive: true });
    await writeFile(path.join(RESULTS_DIR, 'fringe-metrics.json'), `${JSON.stringify(metrics, null, 2)}\n`);
    console.log(`fringe metrics: ${JSON.stringify(metrics, null, 2)}`);
  });

  it('desktop: edge regions have no black the CPU render lacks and match it', async () => {
    const failures = [];
    let stats;
    for (const view of DESKTOP_VIEWS) {
      const query = new URLSearchParams({ ui: '0', eye_cm: String(view.eyeM * 100), yaw: String(view.yawDeg), pitch: String(view.pitchDeg), fov: String(view.fovDeg) });
      const page = await openViewer(browser.context, `${server.url}/?${query}`, { width: view.size, height: view.size });
      stats = await page.evaluate(() => ({ ...window.eyelevel.stats }));
      const m = await compareView(page, view, async () => {
        const shot = await capture(page);
        assert.equal(shot.frame.mode, 'desktop');
        return shot;
      });
      failures.push(...edgeProblems(view.name, m));
      assert.deepEqual(page.problems, []);
      await page.close();
    }
    assert.deepEqual(failures, []);
    assert.equal(stats.triangles, metrics.manifest_triangles, 'the fringes are not counted as scene triangles');
    assert.ok(stats.fringeTriangles > 0, 'the scene has fringes');
    metrics.fringe_triangles = stats.fringeTriangles;
  });

  it('emulated headset: edge regions have no black the CPU render lacks and match it', async () => {
    const page = await openViewer(browser.context, `${server.url}/?emulate=1&ui=0`, { width: 512, height: 512 });
    await page.evaluate(() => window.eyelevel.enterVR());
    const failures = [];
    for (const view of XR_VIEWS) {
      await page.evaluate((h) => window.eyelevel.setHead(h), { x: 0, y: view.eyeM, z: 0, yawDeg: view.yawDeg, pitchDeg: view.pitchDeg });
      await page.evaluate(() => window.eyelevel.waitFrames(2));
      const m = await compareView(page, view, async () => {
        await page.evaluate(() => window.eyelevel.waitFrames(1));
        const shot = await capture(page);
        assert.equal(shot.frame.mode, 'xr');
        return shot;
      });
      failures.push(...edgeProblems(view.name, m));
    }
    // One real view (mono): the layer meshes are drawn once, the fringes three times.
    const stats = await page.evaluate(() => ({ ...window.eyelevel.stats }));
    assert.equal(stats.trianglesDrawn, stats.triangles);
    assert.equal(stats.fringeTrianglesDrawn, 3 * stats.fringeTriangles);
    await page.evaluate(() => window.eyelevel.exitVR());
    assert.deepEqual(page.problems, []);
    await page.close();
    assert.deepEqual(failures, []);
  });
});
