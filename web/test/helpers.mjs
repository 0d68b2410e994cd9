// Shared pieces of the browser tests: the eyelevel binary, `eyelevel serve`, Debian's headless
// Chromium through playwright-core, PNG decoding and PSNR.
import { execFile, spawn } from 'node:child_process';
import { existsSync } from 'node:fs';
import { mkdir, mkdtemp, readdir, readFile, rm, writeFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { PNG } from 'pngjs';

export const WEB_DIR = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
export const REPO_DIR = path.resolve(WEB_DIR, '..');
export const DIST_DIR = path.join(WEB_DIR, 'dist');
export const RESULTS_DIR = path.join(WEB_DIR, 'test-results');
export const EYELEVEL_BIN = path.resolve(WEB_DIR, process.env.EYELEVEL_BIN || '../build/src/eyelevel/tools/eyelevel');
export const CHROMIUM_BIN = process.env.CHROMIUM_BIN || '/usr/bin/chromium';

// NOTES.md "Web viewer and browser tests": SwiftShader WebGL2, no network chatter.
export const CHROMIUM_ARGS = [
  '--headless',
  '--no-sandbox',
  '--use-angle=swiftshader',
  '--enable-unsafe-swiftshader',
  '--disable-gpu',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--no-first-run',
];

export function requireTools() {
  const missing = [];
  if (!existsSync(EYELEVEL_BIN)) missing.push(`eyelevel binary ${EYELEVEL_BIN} (build the C++ side, or set EYELEVEL_BIN)`);
  if (!existsSync(CHROMIUM_BIN)) missing.push(`Chromium ${CHROMIUM_BIN} (apt-get install chromium, or set CHROMIUM_BIN)`);
  if (!existsSync(path.join(DIST_DIR, 'index.html'))) missing.push(`the built viewer ${DIST_DIR} (npm run build)`);
  if (missing.length) throw new Error(`browser tests need: ${missing.join('; ')}`);
}

// Runs `eyelevel ARGS...`; rejects with its stderr on failure.
export function eyelevel(args, { timeoutMs = 120000 } = {}) {
  return new Promise((resolve, reject) => {
    execFile(EYELEVEL_BIN, args, { timeout: timeoutMs, maxBuffer: 16 << 20 }, (error, stdout, stderr) => {
      if (error) {
        reject(new Error(`eyelevel ${args.join(' ')} failed (${error.code ?? error.signal}): ${stderr.trim() || error.message}`));
      } else {
        resolve({ stdout, stderr });
      }
    });
  });
}

// Builds the LDI of the shipped example room (examples/room: capture, depth and labels) at
// `out`; `extraArgs` go to `eyelevel ldi build` (e.g. ['--inpaint', 'diffusion']).
export function buildExampleLdi(out, { captureHeightM = 1.4, extraArgs = [] } = {}) {
  const example = path.join(REPO_DIR, 'examples', 'room');
  return eyelevel([
    '--quiet',
    'ldi',
    'build',
    path.join(example, 'capture_1.40m.png'),
    '--depth',
    path.join(example, 'capture_1.40m_depth.exr'),
    '--labels',
    path.join(example, 'capture_1.40m_labels.png'),
    '--capture-height-m',
    String(captureHeightM),
    ...extraArgs,
    '-o',
    out,
  ]);
}

// Starts `eyelevel serve DIR --port 0` and reads the URL from its log line
// ("serving http://HOST:PORT/ ..."). Returns {url, stop()}.
export function startServer(scenesDir, { viewerDir = DIST_DIR, timeoutMs = 15000 } = {}) {
  return new Promise((resolve, reject) => {
    const child = spawn(EYELEVEL_BIN, ['serve', scenesDir, '--port', '0', '--host', '127.0.0.1', '--viewer', viewerDir], {
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let log = '';
    let settled = false;
    const timer = setTimeout(() => finish(new Error(`eyelevel serve printed no URL in ${timeoutMs} ms; its log:\n${log}`)), timeoutMs);
    const stop = () =>
      new Promise((done) => {
        if (child.exitCode !== null || child.signalCode !== null) return done();
        child.once('exit', () => done());
        child.kill('SIGTERM');
        setTimeout(() => child.kill('SIGKILL'), 5000).unref();
      });
    function finish(error, url) {
      if (settled) return;
      settled = true;
      clearTimeout(timer);
      if (error) {
        stop().then(() => reject(error));
      } else {
        resolve({ url, stop, log: () => log });
      }
    }
    const onData = (chunk) => {
      log += chunk.toString();
      const match = log.match(/serving (http:\/\/[^\s/]+)\//);
      if (match) finish(null, match[1]);
    };
    child.stdout.on('data', onData);
    child.stderr.on('data', onData);
    child.on('error', (error) => finish(error));
    child.on('exit', (code, signal) => finish(new Error(`eyelevel serve exited (${code ?? signal}) before serving; its log:\n${log}`)));
  });
}

// Launches Debian's Chromium headless with a fresh profile (`args`: more command-line flags).
// Returns {context, close()}.
export async function launchBrowser({ args = [] } = {}) {
  const profile = await mkdtemp(path.join(os.tmpdir(), 'eyelevel-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM_BIN,
    args: [...CHROMIUM_ARGS, ...args],
    headless: true,
    viewport: { width: 512, height: 512 },
    deviceScaleFactor: 1,
  });
  return {
    context,
    async close() {
      await context.close();
      await rm(profile, { recursive: true, force: true });
    },
  };
}

// Opens the viewer at `url` in a new page of `context`, collects its console errors, and waits
// for window.eyelevel.ready. `init`: a function run in the page before its own scripts
// (page.addInitScript). Returns the page.
export async function openViewer(context, url, { width = 512, height = 512, init = null } = {}) {
  const page = await context.newPage();
  await page.setViewportSize({ width, height });
  if (init) await page.addInitScript(init);
  const problems = [];
  page.on('pageerror', (error) => problems.push(`page error: ${error.message}`));
  page.on('console', (message) => {
    if (message.type() === 'error') problems.push(`console error: ${message.text()}`);
  });
  page.problems = problems;
  await page.goto(url);
  await page.waitForFunction(() => window.eyelevel && window.eyelevel.ready);
  await page.evaluate(() => window.eyelevel.ready);
  return page;
}

// Reads view `view` of the next frame the viewer renders: {width, height, data (RGBA), frame}.
export async function capture(page, view = 0) {
  const result = await page.evaluate((v) => window.eyelevel.capture({ view: v }), view);
  return { width: result.width, height: result.height, data: Buffer.from(result.rgbaBase64, 'base64'), frame: result.frame };
}

export async function readPng(file) {
  const png = PNG.sync.read(await readFile(file));
  return { width: png.width, height: png.height, data: png.data };
}

export async function writePng(file, image) {
  const png = new PNG({ width: image.width, height: image.height });
  Buffer.from(image.data.buffer, image.data.byteOffset, image.data.byteLength).copy(png.data);
  await mkdir(path.dirname(file), { recursive: true });
  await writeFile(file, PNG.sync.write(png));
}

// PSNR in dB over 8-bit RGB of the pixels where `mask(i)` is true (i = pixel index); Infinity
// when they are identical there. Also returns how many pixels were compared.
export function psnr(a, b, mask = () => true) {
  if (a.width !== b.width || a.height !== b.height) {
    throw new Error(`psnr: sizes differ (${a.width}x${a.height} vs ${b.width}x${b.height})`);
  }
  let sum = 0;
  let count = 0;
  const n = a.width * a.height;
  for (let i = 0; i < n; i++) {
    if (!mask(i)) continue;
    for (let c = 0; c < 3; c++) {
      const d = a.data[4 * i + c] - b.data[4 * i + c];
      sum += d * d;
    }
    count += 1;
  }
  if (count === 0) throw new Error('psnr: no pixel to compare');
  const mse = sum / (3 * count);
  return { db: mse === 0 ? Infinity : 10 * Math.log10((255 * 255) / mse), pixels: count };
}

// Pixels where the viewer drew scene geometry over the whole pixel (alpha 255: the clear colour
// has alpha 0, edge pixels that antialiasing blended with it are partial).
export function coveredMask(image) {
  return (i) => image.data[4 * i + 3] === 255;
}

export function coverage(image) {
  let covered = 0;
  const n = image.width * image.height;
  for (let i = 0; i < n; i++) if (image.data[4 * i + 3] > 0) covered += 1;
  return covered / n;
}

// Renders the LDI at eye height `eyeM` with the perspective views `views` ({yawDeg, pitchDeg,
// hfovDeg, width, height}) into `dir`; returns the perspective images in the order given.
export async function renderReference(ldi, eyeM, views, dir) {
  await mkdir(dir, { recursive: true });
  const args = ['--quiet', 'ldi', 'render', ldi, '--eye-height-m', String(eyeM), '-o', path.join(dir, 'pano.png')];
  for (const v of views) args.push('--perspective', `${v.yawDeg},${v.pitchDeg},${v.hfovDeg},${v.width}x${v.height}`);
  await eyelevel(args);
  // One call writes pano_yaw{Y}_pitch{P}_hfov{F}.png per view (PerspectiveCamera::Tag, %g).
  const files = await readdir(dir);
  const images = [];
  for (const v of views) {
    const want = `pano_yaw${fmtG(v.yawDeg)}_pitch${fmtG(v.pitchDeg)}_hfov${fmtG(v.hfovDeg)}.png`;
    if (!files.includes(want)) throw new Error(`ldi render wrote no ${want} in ${dir} (found ${files.join(', ')})`);
    images.push(await readPng(path.join(dir, want)));
  }
  return images;
}

// C's printf %g for the values the tests use (integers and short decimals).
export function fmtG(value) {
  return String(Number(value.toPrecision(6)));
}

export function round(value, digits = 2) {
  return Number.isFinite(value) ? Number(value.toFixed(digits)) : value;
}

// The unit world direction through pixel (x, y) (integers at pixel centres, row 0 at the top) of
// the pinhole `camera` ({yawDeg, pitchDeg, hfovDeg, width, height}; DESIGN.md: yaw positive turns
// right, pitch positive looks up, square pixels), as PerspectiveCamera::PixelToDirection does:
// the camera direction ((x + 0.5 - W/2) / f, -(y + 0.5 - H/2) / f, -1) turned by the pitch about
// +X, then by -yaw about +Y.
export function perspectiveDirection(camera, x, y) {
  const f = (0.5 * camera.width) / Math.tan((camera.hfovDeg * Math.PI) / 360);
  const cx = (x + 0.5 - 0.5 * camera.width) / f;
  const cy = -(y + 0.5 - 0.5 * camera.height) / f;
  const p = (camera.pitchDeg * Math.PI) / 180;
  const t = (-camera.yawDeg * Math.PI) / 180;
  const py = cy * Math.cos(p) + Math.sin(p); // pitch about +X of (cx, cy, -1)
  const pz = cy * Math.sin(p) - Math.cos(p);
  const wx = cx * Math.cos(t) + pz * Math.sin(t); // then the yaw about +Y
  const wz = -cx * Math.sin(t) + pz * Math.cos(t);
  const n = Math.hypot(wx, py, wz);
  return [wx / n, py / n, wz / n];
}

// Longitude and latitude (radians) of a world direction (DESIGN.md: lon 0 along -Z, growing to
// the right, toward +X; lat positive up).
export function lonLat([dx, dy, dz]) {
  return { lon: Math.atan2(dx, -dz), lat: Math.asin(Math.max(-1, Math.min(1, dy))) };
}

// Bilinear sample of an 8-bit RGBA equirect image at pixel-index coordinates (px, py) into
// out[0..2]; a tap above the top row (below the bottom one) continues over the pole on the column
// half a turn away, columns wrap (as SampleEquirectBilinear in image/resample.cc).
function sampleEquirect(pano, px, py, out) {
  const { width: w, height: h, data } = pano;
  const x0 = Math.floor(px);
  const y0 = Math.floor(py);
  const ax = px - x0;
  const ay = py - y0;
  out[0] = out[1] = out[2] = 0;
  for (const [tx0, ty0, weight] of [
    [x0, y0, (1 - ax) * (1 - ay)],
    [x0 + 1, y0, ax * (1 - ay)],
    [x0, y0 + 1, (1 - ax) * ay],
    [x0 + 1, y0 + 1, ax * ay],
  ]) {
    if (weight === 0) continue;
    let tx = tx0;
    let ty = ty0;
    if (ty < 0) {
      ty = -ty - 1;
      tx += w >> 1;
    } else if (ty >= h) {
      ty = 2 * h - 1 - ty;
      tx += w >> 1;
    }
    tx = ((tx % w) + w) % w;
    const i = 4 * (ty * w + tx);
    for (let c = 0; c < 3; c++) out[c] += weight * data[i + c];
  }
}

// The pinhole view `camera` ({yawDeg, pitchDeg, hfovDeg, width, height}) of an equirect panorama
// (8-bit RGBA, DESIGN.md: lon = ((x + 0.5)/W - 0.5) 2 pi, lat = (0.5 - (y + 0.5)/H) pi), sampled
// bilinearly as `eyelevel ldi render --perspective` does (EquirectToPerspective). Only the
// pixels where `include(x, y)` is true are sampled (alpha 255); the others stay 0 (alpha 0).
export function equirectToPerspective(pano, camera, include = () => true) {
  const out = new Uint8Array(camera.width * camera.height * 4);
  const rgb = [0, 0, 0];
  for (let y = 0; y < camera.height; y++) {
    for (let x = 0; x < camera.width; x++) {
      if (!include(x, y)) continue;
      const { lon, lat } = lonLat(perspectiveDirection(camera, x, y));
      const px = (lon / (2 * Math.PI) + 0.5) * pano.width - 0.5;
      const py = (0.5 - lat / Math.PI) * pano.height - 0.5;
      sampleEquirect(pano, px, py, rgb);
      const i = 4 * (y * camera.width + x);
      for (let c = 0; c < 3; c++) out[i + c] = Math.max(0, Math.min(255, Math.round(rgb[c])));
      out[i + 3] = 255;
    }
  }
  return { width: camera.width, height: camera.height, data: out };
}

// Rows [y0, y0 + h) of an RGBA image as an image of its own (one eye of a top-bottom stereo file).
export function cropRows(image, y0, h) {
  const row = 4 * image.width;
  return { width: image.width, height: h, data: image.data.slice(y0 * row, (y0 + h) * row) };
}
