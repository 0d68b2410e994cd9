// The viewer's page controls: look-around by pointer drag, the scene picker, the eye-height
// slider, the original/adapted toggle, the condition selector, the HUD (developer stats), the
// Enter VR button or the reason it is missing, the first-run hint and the error line. It reads and
// writes the shared `state`; main.js renders.
import { CONDITIONS, EYE_CM_MAX, EYE_CM_MIN } from './params.js';

const HUD_PERIOD_MS = 250;
const DRAG_DEG_PER_PX = 0.2;
const HINT_MS = 6000; // the first-run hint goes away by itself after this long
export const HINT_SEEN_KEY = 'eyelevel.hintSeen'; // localStorage: the hint was shown once

function el(id) {
  const node = document.getElementById(id);
  if (!node) throw new Error(`index.html lacks #${id}`);
  return node;
}

function fmt(value, digits, unit = '') {
  return value === null || value === undefined || !Number.isFinite(value) ? '–' : `${value.toFixed(digits)}${unit}`;
}

export function createUi({ params, state, stats, lastFrame, onChange, onEnterVr, onGyro, onScene }) {
  const panel = el('panel');
  const hud = el('hud');
  const errorLine = el('error');
  const canvas = el('view');
  const condition = el('condition');
  const offset = el('offset-cm');
  const slider = el('eye-cm');
  const sliderValue = el('eye-cm-value');
  const toggle = el('toggle-original');
  const enterVr = el('enter-vr');
  const gyro = el('gyro');
  const sceneName = el('scene-name');
  const scenePicker = el('scene-picker');
  const scenePickerLabel = el('scene-picker-label');
  const vrNote = el('vr-note');
  const hint = el('hint');
  const messages = el('messages');

  // ui=0 hides everything; the HUD is for developers and needs stats=1 as well.
  panel.hidden = !params.ui;
  hud.hidden = !(params.ui && params.stats);

  for (const name of CONDITIONS) {
    const option = document.createElement('option');
    option.value = name;
    option.textContent = { adapted: 'adapted (own height)', capture: 'capture (original height)', offset: 'offset (own height + offset)' }[name];
    condition.appendChild(option);
  }
  slider.min = String(EYE_CM_MIN);
  slider.max = String(EYE_CM_MAX);
  slider.step = '1';

  function sync() {
    condition.value = state.condition;
    offset.value = String(state.offsetCm);
    offset.disabled = state.condition !== 'offset';
    slider.value = String(Math.round(state.eyeCm));
    sliderValue.textContent = `${Math.round(state.eyeCm)} cm`;
    toggle.textContent = state.condition === 'capture' ? 'Showing: original height' : 'Showing: adapted height';
    toggle.setAttribute('aria-pressed', state.condition === 'capture' ? 'true' : 'false');
  }

  condition.addEventListener('change', () => {
    state.condition = condition.value;
    sync();
    onChange();
  });
  offset.addEventListener('input', () => {
    const value = Number(offset.value);
    if (Number.isFinite(value)) {
      state.offsetCm = value;
      onChange();
    }
  });
  slider.addEventListener('input', () => {
    state.eyeCm = Number(slider.value);
    sync();
    onChange();
  });
  // original (capture height) <-> adapted (the slider's height)
  toggle.addEventListener('click', () => {
    state.condition = state.condition === 'capture' ? 'adapted' : 'capture';
    sync();
    onChange();
  });
  enterVr.addEventListener('click', () => {
    onEnterVr().catch((error) => warn(`Enter VR failed: ${error.message || error}`));
  });
  // Only phones and tablets have a useful orientation sensor (desktop Chrome has the event too).
  const touch = navigator.maxTouchPoints > 0 || 'ontouchstart' in window;
  if (typeof window.DeviceOrientationEvent === 'undefined' || !touch) gyro.hidden = true;
  gyro.addEventListener('click', () => {
    const enable = !state.gyro;
    onGyro(enable)
      .then((on) => {
        gyro.textContent = on ? 'Device orientation: on' : 'Device orientation: off';
      })
      .catch((error) => warn(error.message || String(error)));
  });

  scenePicker.addEventListener('change', () => {
    const url = scenePicker.value;
    scenePicker.disabled = true;
    onScene(url)
      .catch((error) => {
        warn(`Cannot switch the scene: ${error.message || error}`);
        if (state.manifestUrl) scenePicker.value = state.manifestUrl;
      })
      .finally(() => {
        scenePicker.disabled = false;
      });
  });

  // Look around: drag with mouse, pen or finger (grab the scene: drag right turns left).
  let drag = null;
  canvas.addEventListener('pointerdown', (event) => {
    drag = { id: event.pointerId, x: event.clientX, y: event.clientY };
    canvas.setPointerCapture(event.pointerId);
  });
  canvas.addEventListener('pointermove', (event) => {
    if (!drag || drag.id !== event.pointerId) return;
    const scale = (DRAG_DEG_PER_PX * state.fovDeg) / 75;
    state.yawDeg -= (event.clientX - drag.x) * scale;
    state.pitchDeg = Math.max(-90, Math.min(90, state.pitchDeg + (event.clientY - drag.y) * scale));
    drag.x = event.clientX;
    drag.y = event.clientY;
    onChange();
  });
  const endDrag = (event) => {
    if (drag && drag.id === event.pointerId) drag = null;
  };
  canvas.addEventListener('pointerup', endDrag);
  canvas.addEventListener('pointercancel', endDrag);
  canvas.addEventListener(
    'wheel',
    (event) => {
      event.preventDefault();
      state.fovDeg = Math.max(20, Math.min(120, state.fovDeg * Math.exp(event.deltaY * 0.001)));
      onChange();
    },
    { passive: false },
  );
  window.addEventListener('keydown', (event) => {
    if (event.target instanceof HTMLInputElement || event.target instanceof HTMLSelectElement) return;
    if (event.key === 'o' || event.key === 'O') toggle.click();
  });

  let lastHud = 0;
  function update(force = false) {
    if (hud.hidden) return; // stats keeps the numbers either way (window.eyelevel.stats)
    const now = performance.now();
    if (!force && now - lastHud < HUD_PERIOD_MS) return;
    lastHud = now;
    const h = state.manifest ? state.manifest.capture_height_m : null;
    const lines = [
      ['mode', lastFrame.mode === 'xr' ? 'WebXR' : 'desktop'],
      ['condition', state.condition + (state.condition === 'offset' ? ` ${fmt(state.offsetCm, 0, ' cm')}` : '')],
      ['capture height', fmt(h, 2, ' m')],
      ['eye height', fmt(lastFrame.viewpointY, 2, ' m')],
      ['dy', lastFrame.dy === null ? '–' : `${lastFrame.dy >= 0 ? '+' : ''}${fmt(lastFrame.dy, 2, ' m')}`],
      ['triangles', stats.triangles ? stats.triangles.toLocaleString('en-US') : '–'],
      ['CPU submit', fmt(stats.frameTimeMs, 1, ' ms')],
      ['frame interval', fmt(stats.rafIntervalMs, 1, ' ms')],
    ];
    if (lastFrame.mode === 'xr') lines.splice(3, 0, ['head height', fmt(lastFrame.headY, 2, ' m')]);
    hud.replaceChildren(
      ...lines.map(([k, v]) => {
        const row = document.createElement('div');
        const key = document.createElement('span');
        key.className = 'k';
        key.textContent = k;
        const value = document.createElement('span');
        value.className = 'v';
        value.textContent = v;
        row.append(key, value);
        return row;
      }),
    );
  }

  function warn(text) {
    const line = document.createElement('div');
    line.textContent = text;
    messages.appendChild(line);
  }

  function fail(text) {
    errorLine.textContent = `Cannot show the scene: ${text}`;
    errorLine.hidden = false;
    hideHint();
  }

  function sceneLoaded(manifest) {
    sceneName.textContent = manifest.name || 'scene';
    if (state.manifestUrl) scenePicker.value = state.manifestUrl;
    update(true);
  }

  // The picker lists `scenes` ([{name, url}], url absolute); shown only when there is a choice.
  function setScenes(scenes) {
    scenePicker.replaceChildren(
      ...scenes.map(({ name, url }) => {
        const option = document.createElement('option');
        option.value = url;
        option.textContent = name;
        return option;
      }),
    );
    if (state.manifestUrl) scenePicker.value = state.manifestUrl;
    scenePickerLabel.hidden = scenes.length < 2;
  }

  // `reason` null: offer "Enter VR"; else say why not where the button would be.
  function setVrAvailability(reason) {
    enterVr.hidden = reason !== null;
    vrNote.hidden = reason === null;
    vrNote.textContent = reason ?? '';
  }

  function xrChanged(presenting) {
    enterVr.disabled = presenting;
    enterVr.textContent = presenting ? 'In VR' : 'Enter VR';
    if (presenting) hideHint();
  }

  // First-run hint: how to look around and change the height. Shown once per browser (marked in
  // localStorage when shown), gone on the first pointer press, wheel or key, or after HINT_MS.
  let hintTimer = null;
  function hideHint() {
    if (hint.hidden) return;
    hint.hidden = true;
    clearTimeout(hintTimer);
    document.removeEventListener('pointerdown', hideHint, true);
    document.removeEventListener('wheel', hideHint, true);
    document.removeEventListener('keydown', hideHint, true);
  }

  function showHint() {
    if (!params.ui || !params.hint || !errorLine.hidden) return;
    try {
      if (window.localStorage.getItem(HINT_SEEN_KEY)) return;
      window.localStorage.setItem(HINT_SEEN_KEY, new Date().toISOString());
    } catch {
      // No storage (privacy mode, file://): show it, every time.
    }
    // A wheel only where there is a mouse or touchpad; phones get the slider alone.
    const wheel = window.matchMedia && window.matchMedia('(any-pointer: fine)').matches;
    const look = document.createElement('div');
    look.textContent = 'Drag (mouse or touch) to look around.';
    const height = document.createElement('div');
    height.textContent = wheel
      ? 'The wheel zooms; the Eye height slider sets the height you see from.'
      : 'The Eye height slider sets the height you see from.';
    hint.replaceChildren(look, height);
    hint.hidden = false;
    document.addEventListener('pointerdown', hideHint, true);
    document.addEventListener('wheel', hideHint, { capture: true, passive: true });
    document.addEventListener('keydown', hideHint, true);
    hintTimer = setTimeout(hideHint, HINT_MS);
  }

  sync();
  return { warn, fail, sync, update, sceneLoaded, setScenes, setVrAvailability, xrChanged, showHint, hideHint };
}
