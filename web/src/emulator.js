// The emulated headset for ?emulate=1 (tests, development without a headset): Meta's IWER WebXR
// runtime with a Quest 3 profile, installed over the browser's own navigator.xr (Chromium exposes
// one even with no headset, so IWER needs forceInstall). Built as its own bundle (dist/emulator.js)
// and imported by main.js only when asked for.
//
// By default the emulated eye is a mono pinhole at the head position: IPD 0 and stereo off, so the
// left view is the whole canvas and is directly comparable with `eyelevel ldi render
// --perspective`. With `stereo` (?stereo=1) it has two eyes, each a pinhole over one half of the
// canvas (left eye on the left), both looking along the head's forward axis, at -ipd/2 (left) and
// +ipd/2 (right) along the head's right axis (?ipd_mm=, default 64): comparable, column by
// column at each view's centre, with `eyelevel ldi render --stereo`.
import { XRDevice, metaQuest3 } from 'iwer';
import { quaternionFromYawPitch } from './params.js';

export const EMULATED_VFOV_DEG = 90;
export const EMULATED_HEAD_Y_M = 1.6; // IWER's default standing eye height
export const EMULATED_STEREO_IPD_MM = 64;

export function installEmulator({ vfovDeg = EMULATED_VFOV_DEG, stereo = false, ipdMm = EMULATED_STEREO_IPD_MM } = {}) {
  const device = new XRDevice(metaQuest3, {
    ipd: stereo ? ipdMm / 1000 : 0,
    stereoEnabled: Boolean(stereo),
    fovy: (vfovDeg * Math.PI) / 180,
    visibilityMask: null,
  });
  device.installRuntime({ forceInstall: true });
  return device;
}

// Moves the emulated head: position in metres in 'local-floor' (y = height above the floor),
// orientation as yaw (positive turns right), pitch (positive looks up) and roll, in degrees.
// Takes effect from the next XR frame on.
export function setHead(device, { x = 0, y = EMULATED_HEAD_Y_M, z = 0, yawDeg = 0, pitchDeg = 0, rollDeg = 0 } = {}) {
  device.position.set(x, y, z);
  const q = quaternionFromYawPitch(yawDeg, pitchDeg, rollDeg);
  device.quaternion.set(q.x, q.y, q.z, q.w);
  return { x, y, z, yawDeg, pitchDeg, rollDeg };
}
