// EyeLevel viewer: shows an exported LDI scene (eyelevel export → NAME.glb + NAME.json) at the
// viewer's own eye height, in WebXR ('immersive-vr', 'local-floor') or on a desktop / phone.
// See web/README.md for the URL parameters, the study conditions and the test hooks.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
// The exported geometry is EXT_meshopt_compression by default (eyelevel export
// --geometry-compression): lossless, decoded in WebAssembly as the glb loads.
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';
import {
  CONDITIONS,
  EYE_CM_MAX,
  EYE_CM_MIN,
  fovFromProjection,
  manifestProblem,
  parseParams,
  sceneRootPosition,
  vrUnavailableReason,
  yawPitchFromForward,
} from './params.js';
import { FRINGE_ALPHA, buildFringes } from './fringe.js';
import { createUi } from './ui.js';

const NEAR_M = 0.05;
const FAR_M = 5000; // the sky mesh is at 1000 m around the capture eye
const TIMING_WINDOW = 60; // frames in the rolling frame-time medians
const LEFT_EYE_LAYER = 1; // three.js renders layer 1 for the left eye only, 2 for the right
// Draw order (fringe.js): the layer meshes (opaque), then the fringes blended over the surfaces
// behind them, then the fringes where nothing lies behind them.
const FRINGE_OVER_SURFACE_ORDER = 1;
const FRINGE_OVER_HOLE_ORDER = 2;
const WIDE_FRINGE_OVER_HOLE_ORDER = 3;

const { params, warnings } = parseParams(window.location.search);

// ---------------------------------------------------------------------------------------------
// State shared by the render loop, the UI and the test hooks.
const state = {
  condition: params.condition,
  offsetCm: params.offsetCm,
  eyeCm: params.eyeCm,
  yawDeg: params.yawDeg,
  pitchDeg: params.pitchDeg,
  fovDeg: params.fovDeg,
  motion: params.motion,
  manifest: null,
  manifestUrl: null, // absolute URL of the shown scene's manifest
  scenes: [], // [{name, url}]: the scenes of /scenes/index.json (the picker), url absolute
  triangles: 0,
  dirty: true, // desktop renders only when something changed (or the gyro is on)
  gyro: null, // {alpha, beta, gamma, screen} from deviceorientation, when enabled
  monoLayers: false, // scene meshes are on the left-eye layer only (a runtime with one real view)
  fringes: true, // draw the soft layer borders (fringe.js); off only for comparisons (setFringes)
};

const stats = {
  frames: 0, // rendered frames
  frameTimeMs: null, // median of the last frames: CPU time of renderer.render (no GPU sync)
  syncFrameTimeMs: null, // median: renderer.render + a 1-pixel readPixels (waits for the GPU)
  rafIntervalMs: null, // median interval between rendered frames
  triangles: 0, // triangles in the loaded scene (index count / 3)
  trianglesDrawn: 0, // triangles of the scene's layer meshes submitted in the last frame (all views)
  fringeTriangles: 0, // triangles of the soft layer borders (fringe.js), drawn 3 times a view
  fringeTrianglesDrawn: 0, // fringe triangles submitted in the last frame (all views and passes)
  manifestTriangles: null, // what the manifest says
};

const lastFrame = {
  mode: 'none', // 'desktop' | 'xr'
  condition: null,
  headY: null, // head (or desktop eye) height above the floor, m
  viewpointY: null, // the eye's height in scene coordinates = headY - root.y, m
  dy: null, // viewpointY - capture height, m (DESIGN.md: positive = the eye is higher)
  root: null,
  canvas: null, // [width, height] of the drawing buffer
  views: [],
};

const timing = { cpu: [], sync: [], interval: [], lastTime: null, syncFrames: 0 };
const frameWaiters = []; // {frames, resolve}
let pendingCapture = null; // {view, resolve, reject}

// ---------------------------------------------------------------------------------------------
// three.js setup.
const canvas = document.getElementById('view');
// A stencil buffer: each pixel gets at most one fringe blended over it (fringeMaterials).
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, alpha: true, stencil: true });
// Uncovered pixels keep alpha 0: the tests rely on it, and so does the fringe pass over holes.
renderer.setClearColor(0x000000, 0);
renderer.outputColorSpace = THREE.SRGBColorSpace;
renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
renderer.setSize(window.innerWidth, window.innerHeight, false);
renderer.xr.enabled = true;
renderer.xr.setReferenceSpaceType('local-floor');
const gl = renderer.getContext();
const debugInfo = gl.getExtension('WEBGL_debug_renderer_info');
const gpu = {
  vendor: gl.getParameter(debugInfo ? debugInfo.UNMASKED_VENDOR_WEBGL : gl.VENDOR),
  renderer: gl.getParameter(debugInfo ? debugInfo.UNMASKED_RENDERER_WEBGL : gl.RENDERER),
  webgl: gl.getParameter(gl.VERSION),
};

const scene = new THREE.Scene();
const root = new THREE.Group(); // the exported scene's floor-origin frame
root.name = 'eyelevel-scene-root';
scene.add(root);

const camera = new THREE.PerspectiveCamera(params.fovDeg, 1, NEAR_M, FAR_M);
camera.layers.enable(LEFT_EYE_LAYER); // the desktop camera sees both layers of the mono trick
camera.rotation.order = 'YXZ';

const ui = createUi({
  params,
  state,
  stats,
  lastFrame,
  onChange: () => {
    state.dirty = true;
  },
  onEnterVr: () => enterVR(),
  onGyro: (enable) => setGyro(enable),
  onScene: (url) => setScene(url),
});
for (const warning of warnings) ui.warn(warning);

function resize() {
  if (renderer.xr.isPresenting) return;
  renderer.setSize(window.innerWidth, window.innerHeight, false);
  state.dirty = true;
}
window.addEventListener('resize', resize);

// ---------------------------------------------------------------------------------------------
// Scene loading: ?scene=MANIFEST_URL, else the first entry of /scenes/index.json. The listing
// also fills the scene picker; switching scenes loads the new one before the old one goes.
async function fetchJson(url, what) {
  let response;
  try {
    response = await fetch(url);
  } catch (error) {
    throw new Error(`${what} ${url}: ${error.message}`);
  }
  if (!response.ok) throw new Error(`${what} ${url}: HTTP ${response.status} ${response.statusText}`);
  try {
    return await response.json();
  } catch (error) {
    throw new Error(`${what} ${url}: not valid JSON (${error.message})`);
  }
}

// The scenes of /scenes/index.json as [{name, url}]. With ?scene= the listing is optional (a
// plain static server has none): a failure there gives an empty list.
async function listScenes() {
  const indexUrl = new URL('/scenes/index.json', window.location.href).href;
  let index;
  try {
    index = await fetchJson(indexUrl, 'scene index');
  } catch (error) {
    if (params.scene) return [];
    throw error;
  }
  const entries = Array.isArray(index?.scenes) ? index.scenes : [];
  const scenes = entries
    .filter((s) => s && typeof s.manifest === 'string')
    .map((s) => {
      const url = new URL(s.manifest, indexUrl).href;
      return { name: typeof s.name === 'string' && s.name ? s.name : url, url };
    });
  if (!params.scene && scenes.length === 0) {
    throw new Error(`no scene to show: ${indexUrl} lists none (export one with "eyelevel export")`);
  }
  return scenes;
}

async function resolveManifestUrl() {
  state.scenes = await listScenes();
  if (params.scene) return new URL(params.scene, window.location.href).href;
  return state.scenes[0].url;
}

// What ?scene= says for a manifest URL: its path on this server, else the whole URL.
function sceneParam(manifestUrl) {
  const url = new URL(manifestUrl);
  return url.origin === window.location.origin ? url.pathname + url.search : url.href;
}

function disposeScene(object) {
  object.traverse((node) => {
    if (!node.isMesh) return;
    node.geometry.dispose();
    for (const material of Array.isArray(node.material) ? node.material : [node.material]) {
      for (const value of Object.values(material)) if (value && value.isTexture) value.dispose();
      material.dispose();
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Soft layer borders (fringe.js): the mesh stops at the last sample centre of a cut layer end,
// where the CPU renderer (`eyelevel ldi render`) draws half a pixel more, blended over what lies
// behind; without them, cracks up to an LDI pixel wide show the clear colour (black in a
// headset) along depth edges. Each layer's fringe is drawn three times, after all opaque meshes,
// with the layer's own texture, depth-tested against the scene and writing no depth:
//   1. over surfaces: blended at FRINGE_ALPHA over what is drawn behind it (destination alpha
//      is kept); the stencil lets only the first fringe fragment of a pixel sample blend, so
//      overlapping strips and fans do not darken twice, and the triangles are ordered nearest
//      first (the CPU renderer keeps the nearest fringe of a pixel);
//   2. over holes: where nothing was drawn (destination alpha 0: the clear colour) the fringe is
//      shown alone, fully opaque, as the CPU renderer shows a fringe over a hole; where
//      something was (alpha 1) the pixel is left as it is:
//        colour = fringe * (1 - dst alpha) + dst * dst alpha;
//   3. the same with a wider strip (HOLE_FRINGE_PX) for the holes that are left, so both borders
//      of a wider gap grow into it (each by its half) as the CPU renderer's interpolation fills it.
// Pass 1 also writes half the fringe into hole pixels, which pass 2 then replaces.
let fringeTrianglesDrawn = 0; // fringe triangles submitted since renderFrame reset it

function fringeMaterials(source) {
  const common = {
    transparent: true, // after the opaque meshes, in renderOrder
    depthWrite: false,
    side: THREE.DoubleSide,
    forceSinglePass: true, // three draws transparent double-sided materials twice otherwise
    blending: THREE.CustomBlending,
    blendEquation: THREE.AddEquation,
  };
  const overSurface = source.clone();
  Object.assign(overSurface, common, {
    opacity: FRINGE_ALPHA,
    blendSrc: THREE.SrcAlphaFactor,
    blendDst: THREE.OneMinusSrcAlphaFactor,
    blendSrcAlpha: THREE.ZeroFactor,
    blendDstAlpha: THREE.OneFactor,
    stencilWrite: true,
    stencilFunc: THREE.EqualStencilFunc,
    stencilRef: 0,
    stencilZPass: THREE.IncrementStencilOp,
  });
  const overHole = source.clone();
  Object.assign(overHole, common, {
    opacity: 1,
    blendSrc: THREE.OneMinusDstAlphaFactor,
    blendDst: THREE.DstAlphaFactor,
    blendSrcAlpha: THREE.OneMinusDstAlphaFactor,
    blendDstAlpha: THREE.DstAlphaFactor,
  });
  return [overSurface, overHole];
}

// The values of a vertex attribute as a Float32Array: the attribute's own array when it is one,
// else decoded (interleaved, normalized or quantized accessors), positions moved by `matrix`.
const vertex = new THREE.Vector3();
const IDENTITY = new THREE.Matrix4();
function floatArray(attribute, matrix = null) {
  const plain = attribute.array instanceof Float32Array && !attribute.isInterleavedBufferAttribute && !attribute.normalized;
  if (plain && !matrix) return attribute.array;
  const n = attribute.itemSize;
  const out = new Float32Array(attribute.count * n);
  for (let i = 0; i < attribute.count; i++) {
    if (matrix) {
      vertex.fromBufferAttribute(attribute, i).applyMatrix4(matrix).toArray(out, 3 * i);
    } else {
      out[n * i] = attribute.getX(i);
      if (n > 1) out[n * i + 1] = attribute.getY(i);
    }
  }
  return out;
}

// Adds the fringe meshes of the layer meshes of `gltf` (a loaded glTF) to its scene, in the
// scene's frame (the floor-origin frame of the manifest); returns the number of fringe triangles.
// Fringe meshes are marked with userData.eyelevelFringe.
function addFringes(gltf, manifest) {
  const scene = gltf.scene;
  const extras = gltf.asset?.extras ?? {};
  const width = manifest.ldi_width ?? extras.ldi_width;
  const height = manifest.ldi_height ?? extras.ldi_height;
  if (!(width > 0 && height > 0)) return 0; // no LDI size: no pixel to measure the fringe in
  const layers = [];
  scene.updateMatrixWorld(true); // the loaded scene is not in the page's scene yet: its own frame
  scene.traverse((object) => {
    if (object.isMesh && object.geometry.attributes.uv) layers.push(object);
  });
  if (layers.length === 0) return 0;
  const { layers: fringes } = buildFringes(
    layers.map((mesh) => ({
      // The glb's nodes have no transforms; a glTF that has them gets its vertices moved.
      positions: floatArray(mesh.geometry.attributes.position, mesh.matrixWorld.equals(IDENTITY) ? null : mesh.matrixWorld),
      uvs: floatArray(mesh.geometry.attributes.uv),
      indices: mesh.geometry.index ? mesh.geometry.index.array : null,
    })),
    { width, height, eye: [0, manifest.capture_height_m, 0] },
  );
  let total = 0;
  fringes.forEach((fringe, k) => {
    if (fringe.triangles === 0) return;
    const uvs = new THREE.BufferAttribute(fringe.uvs, 2);
    const [narrow, wide] = fringe.positions.map((positions) => {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
      geometry.setAttribute('uv', uvs);
      return geometry;
    });
    const [overSurface, overHole] = fringeMaterials(layers[k].material);
    for (const [geometry, material, order] of [
      [narrow, overSurface, FRINGE_OVER_SURFACE_ORDER],
      [narrow, overHole, FRINGE_OVER_HOLE_ORDER],
      [wide, overHole, WIDE_FRINGE_OVER_HOLE_ORDER],
    ]) {
      const mesh = new THREE.Mesh(geometry, material);
      mesh.name = `${layers[k].name}_fringe_${order}`;
      mesh.userData.eyelevelFringe = true;
      // Layer by layer within a pass: layer 0 holds the nearest surfaces.
      mesh.renderOrder = order * 1000 + k;
      mesh.visible = state.fringes;
      mesh.onAfterRender = () => {
        fringeTrianglesDrawn += fringe.triangles;
      };
      scene.add(mesh);
    }
    total += fringe.triangles;
  });
  return total;
}

let loadCounter = 0; // the latest loadScene call wins when scenes are switched quickly
let shownScene = null; // the glTF scene under root

async function loadScene(manifestUrl) {
  const load = ++loadCounter;
  const manifest = await fetchJson(manifestUrl, 'scene manifest');
  const problem = manifestProblem(manifest);
  if (problem) throw new Error(`scene manifest ${manifestUrl}: ${problem}`);
  const glbUrl = new URL(manifest.glb, manifestUrl).href;
  let gltf;
  try {
    gltf = await new GLTFLoader().setMeshoptDecoder(MeshoptDecoder).loadAsync(glbUrl);
  } catch (error) {
    throw new Error(`scene ${glbUrl}: ${error.message || error}`);
  }
  const fringeTriangles = addFringes(gltf, manifest);
  let triangles = 0;
  gltf.scene.traverse((object) => {
    if (!object.isMesh) return;
    // The sky sits 1000 m out and the layers wrap around the eye: culling by bounding sphere
    // saves nothing here and a wrong sphere would drop a layer.
    object.frustumCulled = false;
    if (state.monoLayers) object.layers.set(LEFT_EYE_LAYER);
    if (object.userData.eyelevelFringe) return;
    const geometry = object.geometry;
    const count = geometry.index ? geometry.index.count : geometry.attributes.position.count;
    triangles += count / 3;
  });
  if (load !== loadCounter) {
    disposeScene(gltf.scene); // a later switch overtook this one
    return false;
  }
  if (shownScene) {
    root.remove(shownScene);
    disposeScene(shownScene);
  }
  shownScene = gltf.scene;
  root.add(gltf.scene);
  state.manifest = manifest;
  state.manifestUrl = manifestUrl;
  state.triangles = triangles;
  stats.triangles = triangles;
  stats.fringeTriangles = fringeTriangles;
  stats.manifestTriangles = typeof manifest.triangles === 'number' ? manifest.triangles : null;
  state.dirty = true;
  ui.sceneLoaded(manifest);
  return true;
}

// Switches to the scene with manifest URL `url` (the picker, window.eyelevel.setScene) and records
// it in the page URL (?scene=) without a new history entry. Resolves once it is drawn.
async function setScene(url) {
  const manifestUrl = new URL(url, window.location.href).href;
  if (!(await loadScene(manifestUrl))) return;
  const page = new URL(window.location.href);
  page.searchParams.set('scene', sceneParam(manifestUrl));
  page.search = page.searchParams.toString().replace(/%2F/gi, '/'); // readable: ?scene=/scenes/a.json
  window.history.replaceState(window.history.state, '', page.href);
  await waitFrames(1);
}

function setMonoLayers(mono) {
  if (mono === state.monoLayers) return;
  state.monoLayers = mono;
  root.traverse((object) => {
    if (object.isMesh) object.layers.set(mono ? LEFT_EYE_LAYER : 0);
  });
}

// ---------------------------------------------------------------------------------------------
// Per-frame condition logic and rendering.
function applyCondition(head) {
  const h = state.manifest ? state.manifest.capture_height_m : 0;
  const p = sceneRootPosition(state.condition, head, {
    captureHeightM: h,
    offsetCm: state.offsetCm,
    motion: state.motion,
  });
  root.position.set(p.x, p.y, p.z);
  root.updateMatrixWorld(true);
  lastFrame.condition = state.condition;
  lastFrame.headY = head.y;
  lastFrame.viewpointY = head.y - p.y;
  lastFrame.dy = lastFrame.viewpointY - h;
  lastFrame.root = [p.x, p.y, p.z];
}

const forward = new THREE.Vector3();
function describeView(cam, viewport) {
  forward.set(0, 0, -1).applyQuaternion(cam.getWorldQuaternion(new THREE.Quaternion()));
  const { yawDeg, pitchDeg } = yawPitchFromForward(forward.x, forward.y, forward.z);
  const fov = fovFromProjection(cam.projectionMatrix.elements);
  const position = cam.getWorldPosition(new THREE.Vector3());
  return {
    yawDeg,
    pitchDeg,
    hfovDeg: fov.hfovDeg,
    vfovDeg: fov.vfovDeg,
    symmetric: fov.symmetric,
    position: [position.x, position.y, position.z],
    // WebGL convention: x, y of the lower-left corner in drawing-buffer pixels.
    viewport: [viewport.x, viewport.y, viewport.z, viewport.w],
  };
}

function updateDesktopCamera() {
  const size = renderer.getDrawingBufferSize(new THREE.Vector2());
  camera.aspect = size.x / Math.max(1, size.y);
  camera.fov = state.fovDeg;
  camera.position.set(0, state.eyeCm / 100, 0);
  if (state.gyro) {
    camera.quaternion.copy(gyroQuaternion(state.gyro));
    // Drag adds a yaw offset on top of the device orientation.
    const turn = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(0, 1, 0), (-state.yawDeg * Math.PI) / 180);
    camera.quaternion.premultiply(turn);
  } else {
    camera.rotation.set((state.pitchDeg * Math.PI) / 180, (-state.yawDeg * Math.PI) / 180, 0, 'YXZ');
  }
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld(true);
}

function median(values) {
  if (values.length === 0) return null;
  const sorted = [...values].sort((a, b) => a - b);
  const mid = sorted.length >> 1;
  return sorted.length % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
}

function pushTiming(list, value) {
  list.push(value);
  if (list.length > TIMING_WINDOW) list.shift();
}

const pixel = new Uint8Array(4);
function renderFrame(time) {
  const t0 = performance.now();
  fringeTrianglesDrawn = 0;
  renderer.render(scene, camera);
  const t1 = performance.now();
  pushTiming(timing.cpu, t1 - t0);
  if (timing.syncFrames > 0) {
    // readPixels returns only once the GPU (SwiftShader: the CPU rasterizer) finished the frame.
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    pushTiming(timing.sync, performance.now() - t0);
    timing.syncFrames -= 1;
  }
  if (timing.lastTime !== null) pushTiming(timing.interval, time - timing.lastTime);
  timing.lastTime = time;
  stats.frames += 1;
  stats.fringeTrianglesDrawn = fringeTrianglesDrawn;
  stats.trianglesDrawn = renderer.info.render.triangles - fringeTrianglesDrawn;
  stats.frameTimeMs = median(timing.cpu);
  stats.syncFrameTimeMs = median(timing.sync);
  stats.rafIntervalMs = median(timing.interval);
}

function drawingBufferSize() {
  return [gl.drawingBufferWidth, gl.drawingBufferHeight];
}

function serviceCapture() {
  if (!pendingCapture) return;
  const { view, resolve, reject } = pendingCapture;
  pendingCapture = null;
  try {
    const v = lastFrame.views[view];
    if (!v) throw new Error(`capture: no view ${view} in the last frame`);
    const [x, y, w, h] = v.viewport.map((n) => Math.round(n));
    if (w <= 0 || h <= 0) throw new Error(`capture: view ${view} has an empty viewport`);
    const data = new Uint8Array(w * h * 4);
    // Both the desktop and the XRWebGLLayer path draw into the default framebuffer.
    const previous = gl.getParameter(gl.READ_FRAMEBUFFER_BINDING);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    gl.readPixels(x, y, w, h, gl.RGBA, gl.UNSIGNED_BYTE, data);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, previous);
    // Flip to image order (row 0 at the top).
    const flipped = new Uint8Array(w * h * 4);
    const row = w * 4;
    for (let r = 0; r < h; r++) flipped.set(data.subarray((h - 1 - r) * row, (h - r) * row), r * row);
    let binary = '';
    const chunk = 0x8000;
    for (let i = 0; i < flipped.length; i += chunk) {
      binary += String.fromCharCode.apply(null, flipped.subarray(i, i + chunk));
    }
    resolve({ width: w, height: h, rgbaBase64: btoa(binary), frame: { ...lastFrame, views: lastFrame.views.map((u) => ({ ...u })) } });
  } catch (error) {
    reject(error);
  }
}

function afterFrame() {
  serviceCapture();
  for (let i = frameWaiters.length - 1; i >= 0; i--) {
    frameWaiters[i].frames -= 1;
    if (frameWaiters[i].frames <= 0) {
      frameWaiters[i].resolve();
      frameWaiters.splice(i, 1);
    }
  }
  ui.update();
}

const eyeViewport = new THREE.Vector4();
function loop(time, frame) {
  if (!state.manifest) return;
  if (frame) {
    // XR: the head pose of this very frame, so the condition has no frame of lag.
    const pose = frame.getViewerPose(renderer.xr.getReferenceSpace());
    if (!pose) return;
    const p = pose.transform.position;
    applyCondition({ x: p.x, y: p.y, z: p.z });
    // A runtime with one real view (the emulator in mono) still reports a right eye with an empty
    // viewport; keep the meshes off it so they are not transformed twice.
    const rightView = pose.views[1];
    const rightViewport = rightView ? renderer.xr.getBaseLayer()?.getViewport?.(rightView) : null;
    setMonoLayers(!rightView || (rightViewport != null && rightViewport.width === 0));
    renderFrame(time);
    const xrCamera = renderer.xr.getCamera();
    lastFrame.mode = 'xr';
    lastFrame.canvas = drawingBufferSize();
    lastFrame.views = xrCamera.cameras
      .map((cam) => describeView(cam, cam.viewport))
      .filter((v) => v.viewport[2] > 0 && v.viewport[3] > 0);
    afterFrame();
    return;
  }
  const pendingWork = state.dirty || state.gyro || pendingCapture || frameWaiters.length > 0 || timing.syncFrames > 0;
  if (!pendingWork) {
    timing.lastTime = null; // idle frames are not frame intervals
    return;
  }
  state.dirty = false;
  setMonoLayers(false);
  updateDesktopCamera();
  applyCondition({ x: 0, y: state.eyeCm / 100, z: 0 });
  renderFrame(time);
  const size = drawingBufferSize();
  eyeViewport.set(0, 0, size[0], size[1]);
  lastFrame.mode = 'desktop';
  lastFrame.canvas = size;
  lastFrame.views = [describeView(camera, eyeViewport)];
  afterFrame();
}

// ---------------------------------------------------------------------------------------------
// WebXR.
async function xrSupported() {
  if (!navigator.xr || !navigator.xr.isSessionSupported) return false;
  try {
    return await navigator.xr.isSessionSupported('immersive-vr');
  } catch {
    return false;
  }
}

// Offers "Enter VR", or shows why not (params.js vrUnavailableReason). Checked again when the
// browser reports a headset connected or disconnected.
async function checkVr() {
  const reason = vrUnavailableReason({
    hasXr: Boolean(navigator.xr),
    secureContext: window.isSecureContext,
    immersiveVr: await xrSupported(),
  });
  api.vrUnavailable = reason;
  ui.setVrAvailability(reason);
  return reason;
}

async function enterVR() {
  if (renderer.xr.isPresenting) return;
  if (!navigator.xr) throw new Error('WebXR is not available in this browser');
  const session = await navigator.xr.requestSession('immersive-vr', { requiredFeatures: ['local-floor'] });
  session.addEventListener('end', () => {
    timing.lastTime = null;
    state.dirty = true;
    ui.xrChanged(false);
    resize();
  });
  await renderer.xr.setSession(session);
  timing.lastTime = null;
  ui.xrChanged(true);
}

async function exitVR() {
  const session = renderer.xr.getSession();
  if (session) await session.end();
}

// ---------------------------------------------------------------------------------------------
// Device orientation (phones): W3C DeviceOrientation alpha/beta/gamma (Z-X'-Y'' intrinsic, deg)
// to the camera quaternion, with the camera looking out of the back of the device.
const zee = new THREE.Vector3(0, 0, 1);
const backOfDevice = new THREE.Quaternion(-Math.sqrt(0.5), 0, 0, Math.sqrt(0.5)); // -90° about X
function gyroQuaternion({ alpha, beta, gamma, screen }) {
  const d = Math.PI / 180;
  const euler = new THREE.Euler(beta * d, alpha * d, -gamma * d, 'YXZ');
  const q = new THREE.Quaternion().setFromEuler(euler);
  q.multiply(backOfDevice);
  q.multiply(new THREE.Quaternion().setFromAxisAngle(zee, -screen * d));
  return q;
}

function onDeviceOrientation(event) {
  if (event.alpha === null || event.beta === null || event.gamma === null) return;
  const screenAngle = (window.screen.orientation && window.screen.orientation.angle) || window.orientation || 0;
  state.gyro = { alpha: event.alpha, beta: event.beta, gamma: event.gamma, screen: screenAngle };
}

async function setGyro(enable) {
  if (!enable) {
    window.removeEventListener('deviceorientation', onDeviceOrientation);
    state.gyro = null;
    state.dirty = true;
    return false;
  }
  if (typeof DeviceOrientationEvent === 'undefined') throw new Error('this browser has no device orientation');
  if (typeof DeviceOrientationEvent.requestPermission === 'function') {
    // iOS: must be called from a user gesture.
    const answer = await DeviceOrientationEvent.requestPermission();
    if (answer !== 'granted') throw new Error('device orientation permission was not granted');
  }
  state.yawDeg = 0;
  window.addEventListener('deviceorientation', onDeviceOrientation);
  return true;
}

// ---------------------------------------------------------------------------------------------
// Test and automation hooks (documented in web/README.md).
function setCondition(condition, offsetCm) {
  if (!CONDITIONS.includes(condition)) {
    throw new Error(`unknown condition '${condition}' (expected ${CONDITIONS.join('|')})`);
  }
  state.condition = condition;
  if (offsetCm !== undefined) state.offsetCm = Number(offsetCm);
  state.dirty = true;
  ui.sync();
}

function setEyeHeightCm(cm) {
  state.eyeCm = Math.min(EYE_CM_MAX, Math.max(EYE_CM_MIN, Number(cm)));
  state.dirty = true;
  ui.sync();
}

function setView({ yawDeg, pitchDeg, fovDeg } = {}) {
  if (yawDeg !== undefined) state.yawDeg = Number(yawDeg);
  if (pitchDeg !== undefined) state.pitchDeg = Math.max(-90, Math.min(90, Number(pitchDeg)));
  if (fovDeg !== undefined) state.fovDeg = Number(fovDeg);
  state.dirty = true;
}

// Shows or hides the soft layer borders (fringe.js); for comparisons (the tests, the before/after
// screenshots), the viewer always draws them.
function setFringes(on) {
  state.fringes = Boolean(on);
  root.traverse((object) => {
    if (object.userData.eyelevelFringe) object.visible = state.fringes;
  });
  state.dirty = true;
}

function waitFrames(n = 1) {
  return new Promise((resolve) => {
    state.dirty = true;
    frameWaiters.push({ frames: Math.max(1, n), resolve });
  });
}

// Reads the pixels of view `view` (0 = left / only eye) of the next rendered frame.
function capture({ view = 0 } = {}) {
  return new Promise((resolve, reject) => {
    if (pendingCapture) pendingCapture.reject(new Error('capture superseded'));
    pendingCapture = { view, resolve, reject };
    state.dirty = true;
  });
}

// Times the next `frames` frames with a GPU sync; resolves with the medians over them.
async function measure(frames = 30) {
  timing.sync.length = 0;
  timing.cpu.length = 0;
  timing.interval.length = 0;
  timing.lastTime = null;
  timing.syncFrames = frames;
  await waitFrames(frames);
  return {
    frames,
    cpuMs: median(timing.cpu),
    syncMs: median(timing.sync),
    rafIntervalMs: median(timing.interval),
    trianglesDrawn: stats.trianglesDrawn,
    canvas: drawingBufferSize(),
    mode: lastFrame.mode,
  };
}

const api = {
  params,
  gpu,
  state,
  stats,
  lastFrame,
  error: null,
  emulator: null, // the IWER XRDevice with ?emulate=1
  setCondition,
  setEyeHeightCm,
  setView,
  setMotion: (motion) => {
    state.motion = motion;
    state.dirty = true;
  },
  setHead: () => {
    throw new Error('setHead needs the emulated headset (?emulate=1)');
  },
  setScene,
  setFringes,
  enterVR,
  exitVR,
  waitFrames,
  capture,
  measure,
  xrSupported,
  vrUnavailable: undefined, // after the check: null, or why "Enter VR" is not offered
};
window.eyelevel = api;

async function start() {
  if (params.emulate) {
    // A separate bundle: the runtime only costs a download when asked for. The URL is computed
    // so that the bundler leaves the import alone.
    const emulatorUrl = new URL('./emulator.js', import.meta.url).href;
    const emulator = await import(emulatorUrl);
    const device = emulator.installEmulator({ stereo: params.stereo, ipdMm: params.ipdMm });
    api.emulator = device;
    api.setHead = (pose) => emulator.setHead(device, pose);
  }
  await loadScene(await resolveManifestUrl());
  // The picker: the listed scenes, plus the one ?scene= named if it is not among them.
  if (!state.scenes.some((s) => s.url === state.manifestUrl)) {
    state.scenes.push({ name: state.manifest.name || sceneParam(state.manifestUrl), url: state.manifestUrl });
  }
  ui.setScenes(state.scenes);
  renderer.setAnimationLoop(loop);
  await checkVr();
  if (navigator.xr && typeof navigator.xr.addEventListener === 'function') {
    navigator.xr.addEventListener('devicechange', () => checkVr());
  }
  ui.showHint();
  await waitFrames(1);
}

api.ready = start().catch((error) => {
  api.error = error.message || String(error);
  ui.fail(api.error);
  throw error;
});
api.ready.catch(() => {}); // reported in the page; awaiting callers still see the rejection
