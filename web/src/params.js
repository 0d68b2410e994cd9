// Pure logic of the viewer: URL parameters and the study conditions. No DOM, no three.js, so it
// runs under node's test runner as well (test/params.test.mjs).
//
// Frames (DESIGN.md): right-handed, +Y up, the panorama centre along -Z. The exported scene has its
// origin on the floor below the capture point, so the capture eye sits at (0, H, 0) in scene
// coordinates (H = manifest.capture_height_m). The tracked head is in the XR 'local-floor' space
// (y = height above the floor). The viewer moves the scene root, never the head:
//   viewpoint (head in scene coordinates) = head - root.

export const CONDITIONS = Object.freeze(['adapted', 'capture', 'offset']);
export const MOTIONS = Object.freeze(['height', 'full']);

export const DEFAULTS = Object.freeze({
  scene: null, // manifest URL; null = the first scene of /scenes/index.json
  condition: 'adapted',
  offsetCm: 0,
  eyeCm: 160, // desktop eye height
  yawDeg: 0,
  pitchDeg: 0,
  fovDeg: 75, // desktop vertical field of view
  motion: 'height',
  emulate: false,
  stereo: false, // the emulated headset (emulate=1) shows two eyes instead of one mono view
  ipdMm: 64, // the emulated stereo headset's interpupillary distance, mm (stereo=1 only)
  ui: true,
  stats: false, // the developer stats panel (the HUD)
  hint: true, // the first-run hint on how to look around (once per browser)
});

export const EYE_CM_MIN = 100;
export const EYE_CM_MAX = 210;
export const IPD_MM_MAX = 100;

function finiteNumber(text) {
  if (text === null || text.trim() === '') return null;
  const value = Number(text);
  return Number.isFinite(value) ? value : null;
}

function clamp(value, lo, hi) {
  return Math.min(hi, Math.max(lo, value));
}

// Parses a location.search string. Returns {params, warnings}: a bad value falls back to its
// default and adds a warning the page shows (a typo should be visible, not silently ignored).
export function parseParams(search) {
  const query = new URLSearchParams(search);
  const params = { ...DEFAULTS };
  const warnings = [];
  const numberParam = (name, key, lo, hi) => {
    if (!query.has(name)) return;
    const value = finiteNumber(query.get(name));
    if (value === null) {
      warnings.push(`${name}=${query.get(name)} is not a number; using ${params[key]}`);
      return;
    }
    if (value < lo || value > hi) warnings.push(`${name}=${value} clamped to [${lo}, ${hi}]`);
    params[key] = clamp(value, lo, hi);
  };
  const choiceParam = (name, key, choices) => {
    if (!query.has(name)) return;
    const value = query.get(name);
    if (choices.includes(value)) params[key] = value;
    else warnings.push(`${name}=${value} is not one of ${choices.join('|')}; using ${params[key]}`);
  };
  const flagParam = (name, key) => {
    if (!query.has(name)) return;
    const value = query.get(name);
    if (value === '1' || value === 'true' || value === '') params[key] = true;
    else if (value === '0' || value === 'false') params[key] = false;
    else warnings.push(`${name}=${value} must be 0 or 1`);
  };

  if (query.has('scene') && query.get('scene') !== '') params.scene = query.get('scene');
  choiceParam('condition', 'condition', CONDITIONS);
  numberParam('offset_cm', 'offsetCm', -100, 100);
  numberParam('eye_cm', 'eyeCm', EYE_CM_MIN, EYE_CM_MAX);
  numberParam('yaw', 'yawDeg', -360, 360);
  numberParam('pitch', 'pitchDeg', -90, 90);
  numberParam('fov', 'fovDeg', 10, 150);
  choiceParam('motion', 'motion', MOTIONS);
  flagParam('emulate', 'emulate');
  flagParam('stereo', 'stereo');
  numberParam('ipd_mm', 'ipdMm', 0, IPD_MM_MAX);
  flagParam('ui', 'ui');
  flagParam('stats', 'stats');
  flagParam('hint', 'hint');
  return { params, warnings };
}

// Where the scene root goes for a head at `head` ({x, y, z}, metres, local-floor) so that the
// condition holds:
//   adapted: the eye sees the scene from its own height:        root.y = 0
//   capture: always from the capture height H, whatever the head: root.y = head.y - H
//   offset:  from its own height plus a fixed offset:            root.y = -offset
// motion 'height' keeps the capture point under the head (root.x,z = head.x,z): walking or leaning
// does not move the viewpoint off the capture position, where the LDI is valid; only the height
// changes. motion 'full' leaves the root in place horizontally (six-degree-of-freedom parallax).
export function sceneRootPosition(condition, head, options) {
  const { captureHeightM, offsetCm = 0, motion = 'height' } = options;
  let y;
  switch (condition) {
    case 'adapted':
      y = 0;
      break;
    case 'capture':
      y = head.y - captureHeightM;
      break;
    case 'offset':
      y = -offsetCm / 100;
      break;
    default:
      throw new Error(`unknown condition '${condition}' (expected ${CONDITIONS.join('|')})`);
  }
  if (motion === 'full') return { x: 0, y, z: 0 };
  return { x: head.x, y, z: head.z };
}

// Yaw and pitch (degrees, DESIGN.md: yaw positive turns right, pitch positive looks up) of a
// camera looking along the world direction (fx, fy, fz).
export function yawPitchFromForward(fx, fy, fz) {
  const len = Math.hypot(fx, fy, fz);
  const yaw = (Math.atan2(fx, -fz) * 180) / Math.PI;
  const pitch = (Math.asin(clamp(fy / len, -1, 1)) * 180) / Math.PI;
  return { yawDeg: yaw, pitchDeg: pitch };
}

// The quaternion (x, y, z, w) of a head with the given yaw, pitch and roll (degrees), applied in
// the order yaw (about +Y, positive = right, i.e. a rotation by -yaw), then pitch (about the turned
// +X), then roll (about the view axis): Euler 'YXZ' with angles (pitch, -yaw, roll).
export function quaternionFromYawPitch(yawDeg, pitchDeg, rollDeg = 0) {
  const d = Math.PI / 360; // half angle per degree
  const [cy, sy] = [Math.cos(-yawDeg * d), Math.sin(-yawDeg * d)];
  const [cp, sp] = [Math.cos(pitchDeg * d), Math.sin(pitchDeg * d)];
  const [cr, sr] = [Math.cos(rollDeg * d), Math.sin(rollDeg * d)];
  // q = qY * qX * qZ
  const x = cy * sp * cr + sy * cp * sr;
  const y = sy * cp * cr - cy * sp * sr;
  const z = cy * cp * sr - sy * sp * cr;
  const w = cy * cp * cr + sy * sp * sr;
  return { x, y, z, w };
}

// Horizontal and vertical field of view (degrees) and the off-axis shift of a WebGL projection
// matrix given as 16 column-major numbers (three.js Matrix4.elements, XRView.projectionMatrix).
export function fovFromProjection(m) {
  const deg = 180 / Math.PI;
  // x_ndc = m0 x/(-z) + m8, so the frustum spans (-1 - m8)/m0 .. (1 - m8)/m0 in tan units.
  const left = (-1 - m[8]) / m[0];
  const right = (1 - m[8]) / m[0];
  const bottom = (-1 - m[9]) / m[5];
  const top = (1 - m[9]) / m[5];
  return {
    hfovDeg: (Math.atan(right) - Math.atan(left)) * deg,
    vfovDeg: (Math.atan(top) - Math.atan(bottom)) * deg,
    symmetric: Math.abs(m[8]) < 1e-6 && Math.abs(m[9]) < 1e-6,
  };
}

// Why "Enter VR" cannot be offered, as the line the panel shows instead of the button; null when
// it can. `hasXr`: navigator.xr exists; `secureContext`: window.isSecureContext; `immersiveVr`:
// what navigator.xr.isSessionSupported('immersive-vr') answered. Browsers expose navigator.xr
// only in a secure context, so a missing navigator.xr on plain http (other than localhost) is
// reported as the context, not as the browser. Where navigator.xr exists (the browser's, or the
// IWER emulator's with ?emulate=1), its answer decides.
export const VR_NEEDS_WEBXR = 'VR needs a WebXR browser (navigator.xr is missing)';
export const VR_NEEDS_SECURE_CONTEXT = 'VR needs a secure context (https or localhost)';
export const VR_NO_HEADSET = 'No VR headset found (immersive-vr not supported)';

export function vrUnavailableReason({ hasXr, secureContext, immersiveVr }) {
  if (!hasXr) return secureContext === false ? VR_NEEDS_SECURE_CONTEXT : VR_NEEDS_WEBXR;
  if (!immersiveVr) return VR_NO_HEADSET;
  return null;
}

// Checks a parsed manifest (the JSON `eyelevel export` writes) and returns a one-line problem, or
// null when it is usable.
export function manifestProblem(manifest) {
  if (manifest === null || typeof manifest !== 'object') return 'not a JSON object';
  if (manifest.format !== 'eyelevel-scene') return `format is '${manifest.format}', expected 'eyelevel-scene'`;
  if (manifest.version !== 1) return `version ${manifest.version} is not supported (expected 1)`;
  if (typeof manifest.glb !== 'string' || manifest.glb === '') return 'no "glb" file named';
  const h = manifest.capture_height_m;
  if (typeof h !== 'number' || !(h > 0 && h < 10)) return `capture_height_m ${h} is not a height in metres`;
  if (manifest.units !== undefined && manifest.units !== 'm') return `units '${manifest.units}', expected 'm'`;
  if (manifest.up !== undefined && manifest.up !== '+Y') return `up '${manifest.up}', expected '+Y'`;
  return null;
}
