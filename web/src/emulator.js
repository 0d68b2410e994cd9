// The emulated headset for ?emulate=1 (tests, development without a headset): Meta's IWER WebXR
// runtime with a Quest 3 profile, installed over the browser's own navigator.xr (Chromium exposes
// one even with no headset, so IWER needs forceInstall). Built as its own bundle (dist/emulator.js)
// and imported by main.js only when asked for.
//
// The emulated eye is a mono pinhole at the head position: IPD 0 and stereo off, so the left view
// is the whole canvas and is directly comparable with `eyelevel ldi render --perspective`.
import { XRDevice, metaQuest3 } from 'iwer';
import { quaternionFromYawPitch } from './params.js';

export const EMULATED_VFOV_DEG = 90;
export const EMULATED_HEAD_Y_M = 1.6; // IWER's default standing eye height

export function installEmulator({ vfovDeg = EMULATED_VFOV_DEG } = {}) {
  const device = new XRDevice(metaQuest3, {
    ipd: 0,
    stereoEnabled: false,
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
