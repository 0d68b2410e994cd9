// Unit tests of the viewer's pure logic (src/params.js), checked against three.js itself.
import assert from 'node:assert/strict';
import { describe, it } from 'node:test';
import * as THREE from 'three';
import {
  DEFAULTS,
  fovFromProjection,
  manifestProblem,
  parseParams,
  quaternionFromYawPitch,
  sceneRootPosition,
  VR_NEEDS_SECURE_CONTEXT,
  VR_NEEDS_WEBXR,
  VR_NO_HEADSET,
  vrUnavailableReason,
  yawPitchFromForward,
} from '../src/params.js';
import { fmtG, psnr } from './helpers.mjs';

const close = (a, b, eps = 1e-9) => assert.ok(Math.abs(a - b) <= eps, `${a} vs ${b}`);

describe('parseParams', () => {
  it('gives the defaults for an empty query', () => {
    const { params, warnings } = parseParams('');
    assert.deepEqual(params, { ...DEFAULTS });
    assert.deepEqual(warnings, []);
  });

  it('reads every parameter', () => {
    const { params, warnings } = parseParams(
      '?scene=/scenes/a.json&condition=offset&offset_cm=-12.5&eye_cm=172&yaw=30&pitch=-10&fov=60&motion=full&emulate=1&stereo=1&ipd_mm=58&ui=0&stats=1&hint=0',
    );
    assert.deepEqual(warnings, []);
    assert.deepEqual(params, {
      scene: '/scenes/a.json',
      condition: 'offset',
      offsetCm: -12.5,
      eyeCm: 172,
      yawDeg: 30,
      pitchDeg: -10,
      fovDeg: 60,
      motion: 'full',
      emulate: true,
      stereo: true,
      ipdMm: 58,
      ui: false,
      stats: true,
      hint: false,
    });
  });

  it('emulated headset: mono with IPD 0 unless stereo=1, which takes ipd_mm (default 64)', () => {
    assert.equal(DEFAULTS.stereo, false);
    assert.equal(parseParams('?emulate=1').params.stereo, false);
    const stereo = parseParams('?emulate=1&stereo=1').params;
    assert.equal(stereo.stereo, true);
    assert.equal(stereo.ipdMm, 64);
    assert.equal(parseParams('?stereo=1&ipd_mm=0').params.ipdMm, 0);
    const clamped = parseParams('?stereo=1&ipd_mm=250');
    assert.equal(clamped.params.ipdMm, 100);
    assert.match(clamped.warnings[0], /ipd_mm=250 clamped to \[0, 100\]/);
    const bad = parseParams('?stereo=2&ipd_mm=wide');
    assert.equal(bad.params.stereo, false);
    assert.equal(bad.params.ipdMm, 64);
    assert.equal(bad.warnings.length, 2);
  });

  it('keeps the default and warns on a bad value', () => {
    const { params, warnings } = parseParams('?condition=tall&eye_cm=abc&pitch=120&emulate=yes');
    assert.equal(params.condition, 'adapted');
    assert.equal(params.eyeCm, DEFAULTS.eyeCm);
    assert.equal(params.pitchDeg, 90);
    assert.equal(params.emulate, false);
    assert.equal(warnings.length, 4);
    assert.match(warnings[0], /condition=tall is not one of adapted\|capture\|offset/);
  });
});

describe('sceneRootPosition', () => {
  const head = { x: 0.3, y: 1.8, z: -0.2 };
  const opts = { captureHeightM: 1.4, offsetCm: 10 };

  it('adapted: the eye sees from its own height', () => {
    const root = sceneRootPosition('adapted', head, opts);
    assert.deepEqual(root, { x: 0.3, y: 0, z: -0.2 });
    close(head.y - root.y, 1.8);
  });

  it('capture: the eye always sees from the capture height', () => {
    for (const y of [1.2, 1.4, 1.8]) {
      const root = sceneRootPosition('capture', { ...head, y }, opts);
      close(y - root.y, 1.4);
    }
  });

  it('offset: own height plus the offset', () => {
    const root = sceneRootPosition('offset', head, opts);
    close(head.y - root.y, 1.9);
  });

  it("motion 'full' leaves the root in place horizontally", () => {
    assert.deepEqual(sceneRootPosition('adapted', head, { ...opts, motion: 'full' }), { x: 0, y: 0, z: 0 });
  });

  it('rejects an unknown condition', () => {
    assert.throws(() => sceneRootPosition('tall', head, opts), /unknown condition 'tall'/);
  });
});

describe('orientation helpers agree with three.js and DESIGN.md', () => {
  it('quaternionFromYawPitch is three.js Euler(pitch, -yaw, roll, YXZ)', () => {
    for (const [yaw, pitch, roll] of [
      [0, 0, 0],
      [90, -15, 0],
      [-135, 40, 10],
    ]) {
      const q = quaternionFromYawPitch(yaw, pitch, roll);
      const d = Math.PI / 180;
      const t = new THREE.Quaternion().setFromEuler(new THREE.Euler(pitch * d, -yaw * d, roll * d, 'YXZ'));
      close(q.x, t.x, 1e-12);
      close(q.y, t.y, 1e-12);
      close(q.z, t.z, 1e-12);
      close(q.w, t.w, 1e-12);
    }
  });

  it('yaw 90 looks along +X, pitch +30 looks up, and yawPitchFromForward inverts it', () => {
    const f = (yaw, pitch) => {
      const q = quaternionFromYawPitch(yaw, pitch);
      return new THREE.Vector3(0, 0, -1).applyQuaternion(new THREE.Quaternion(q.x, q.y, q.z, q.w));
    };
    const right = f(90, 0);
    close(right.x, 1, 1e-12);
    close(right.z, 0, 1e-12);
    assert.ok(f(0, 30).y > 0.49);
    for (const [yaw, pitch] of [
      [0, 0],
      [90, -15],
      [-170, 60],
    ]) {
      const v = f(yaw, pitch);
      const back = yawPitchFromForward(v.x, v.y, v.z);
      close(back.yawDeg, yaw, 1e-9);
      close(back.pitchDeg, pitch, 1e-9);
    }
  });

  it('fovFromProjection reads three.js projections', () => {
    const camera = new THREE.PerspectiveCamera(90, 1, 0.05, 5000);
    const square = fovFromProjection(camera.projectionMatrix.elements);
    close(square.hfovDeg, 90, 1e-9);
    close(square.vfovDeg, 90, 1e-9);
    assert.ok(square.symmetric);
    const wide = new THREE.PerspectiveCamera(60, 2, 0.05, 5000);
    const w = fovFromProjection(wide.projectionMatrix.elements);
    close(w.vfovDeg, 60, 1e-9);
    close(w.hfovDeg, (2 * Math.atan(2 * Math.tan(Math.PI / 6)) * 180) / Math.PI, 1e-9);
  });
});

describe('manifestProblem', () => {
  const good = { format: 'eyelevel-scene', version: 1, glb: 'room.glb', capture_height_m: 1.4, units: 'm', up: '+Y' };
  it('accepts a manifest as eyelevel export writes it', () => {
    assert.equal(manifestProblem(good), null);
  });
  it('names the problem of a bad one', () => {
    assert.match(manifestProblem({ ...good, format: 'x' }), /format is 'x'/);
    assert.match(manifestProblem({ ...good, version: 2 }), /version 2/);
    assert.match(manifestProblem({ ...good, glb: '' }), /glb/);
    assert.match(manifestProblem({ ...good, capture_height_m: -1 }), /capture_height_m/);
    assert.match(manifestProblem([]), /glb|format/);
    assert.match(manifestProblem(null), /not a JSON object/);
  });
});

describe('vrUnavailableReason', () => {
  it('names the first missing piece: secure context, WebXR, headset', () => {
    assert.equal(vrUnavailableReason({ hasXr: false, secureContext: false, immersiveVr: false }), VR_NEEDS_SECURE_CONTEXT);
    assert.equal(vrUnavailableReason({ hasXr: false, secureContext: true, immersiveVr: false }), VR_NEEDS_WEBXR);
    assert.equal(vrUnavailableReason({ hasXr: true, secureContext: true, immersiveVr: false }), VR_NO_HEADSET);
    assert.equal(vrUnavailableReason({ hasXr: true, secureContext: true, immersiveVr: true }), null);
    // An installed navigator.xr (the IWER emulator) decides by its own answer.
    assert.equal(vrUnavailableReason({ hasXr: true, secureContext: false, immersiveVr: true }), null);
  });
});

describe('test helpers', () => {
  it('psnr: identical is Infinity, a known error gives the known value', () => {
    const a = { width: 2, height: 1, data: Uint8Array.from([10, 20, 30, 255, 40, 50, 60, 255]) };
    assert.equal(psnr(a, a).db, Infinity);
    const b = { width: 2, height: 1, data: Uint8Array.from([11, 21, 31, 255, 40, 50, 60, 255]) };
    close(psnr(a, b).db, 10 * Math.log10((255 * 255) / 0.5), 1e-9);
    close(psnr(a, b, (i) => i === 0).db, 10 * Math.log10(255 * 255), 1e-9);
  });
  it("fmtG formats like C's %g", () => {
    assert.equal(fmtG(90), '90');
    assert.equal(fmtG(-15), '-15');
    assert.equal(fmtG(67.5), '67.5');
    assert.equal(fmtG(0.1 + 0.2), '0.3');
  });
});
