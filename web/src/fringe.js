// Soft layer borders ("fringes") for the exported LDI mesh, as the CPU renderer draws them
// (src/eyelevel/render/ldi_render.h): a cut end of a layer gets half a pixel more of its own
// colour at its own depth, blended at FRINGE_ALPHA over what lies behind it, or shown alone where
// nothing lies behind it. Pure geometry: no DOM, no three.js (test/fringe.test.mjs runs it under
// node too); main.js makes the meshes and the blending.
//
// Why the viewer needs them. The glTF mesh (src/eyelevel/export/ldi_mesh.h) has a triangle only
// where the LDI's links connect all its corners, with vertices at pixel centres. The CPU renderer
// draws each LDI column's vertical links as a full pixel column and adds the fringe at each cut
// end. So where the mesh stops (a cut link, a missing horizontal link beside a depth edge, a half
// quad at a diagonal step), the CPU render still has colour for half a pixel past the last sample
// centre, and the mesh alone has nothing: a crack up to one LDI pixel wide that shows the clear
// colour (black in a headset) along depth edges, the stair-step fringes and specks.
//
// The fringe of the mesh: around every border of the union of all layer meshes (an edge only one
// triangle uses, once the layers' shared samples are matched by position), a strip half an LDI
// pixel wide outward, and at every border vertex a fan over the directions no triangle covers, so
// the strips leave no gaps at corners. Offsets are in LDI pixels (texture space), and a fringe
// vertex keeps its base sample's radial depth from the capture eye and its texture coordinate
// (the sample's colour), as the CPU renderer's fringe does (LoopRasterizer::AtSourceT).

export const FRINGE_PX = 0.5; // width of the fringe in LDI pixels (LdiRenderOptions: half a pixel)
export const FRINGE_ALPHA = 0.5; // its opacity over a surface behind it (fringe_alpha)
// A wider fringe drawn only where nothing lies behind it (after the FRINGE_PX one), in LDI
// pixels. The CPU renderer fills pixels nothing covers by interpolation from their borders; here
// both borders of such a gap grow into it, half a pixel at a time, so gaps up to 2 HOLE_FRINGE_PX
// wide close and each border gets its own half. A gap wider than the two half-pixel fringes can
// be a column of samples that no triangle uses (a one-pixel strip whose horizontal links are cut
// on both sides, as along the edge of a table leg): the CPU renderer draws it, the glb lacks it.
export const HOLE_FRINGE_PX = 1;

const MAX_FAN_STEP = Math.PI / 4; // largest angle of one triangle of a corner fan

// Matches vertices by their exact position across layers: the same LDI sample has the same
// float32 position in every layer mesh that uses it (and on both sides of the seam). Returns
// per layer an Int32Array of union vertex ids, and the number of union vertices.
function unionVertexIds(layers) {
  let total = 0;
  for (const layer of layers) total += layer.positions.length / 3;
  let size = 1;
  while (size < 2 * total) size *= 2;
  const slots = new Int32Array(size).fill(-1); // open addressing: slot -> union id
  const repBits = new Uint32Array(3 * total); // union id -> the bits of its position
  let count = 0;
  const ids = layers.map((layer) => {
    const p = layer.positions;
    const bits = new Uint32Array(p.buffer, p.byteOffset, p.length);
    const out = new Int32Array(p.length / 3);
    for (let i = 0; i < out.length; i++) {
      const bx = bits[3 * i], by = bits[3 * i + 1], bz = bits[3 * i + 2];
      let h = (Math.imul(bx, 73856093) ^ Math.imul(by, 19349663) ^ Math.imul(bz, 83492791)) & (size - 1);
      for (;;) {
        const id = slots[h];
        if (id < 0) {
          slots[h] = count;
          repBits[3 * count] = bx;
          repBits[3 * count + 1] = by;
          repBits[3 * count + 2] = bz;
          out[i] = count++;
          break;
        }
        if (repBits[3 * id] === bx && repBits[3 * id + 1] === by && repBits[3 * id + 2] === bz) {
          out[i] = id;
          break;
        }
        h = (h + 1) & (size - 1);
      }
    }
    return out;
  });
  return { ids, count };
}

// Which edges of the triangles are borders of the union mesh: edge e = 3 t + c of the
// concatenated layers (corner c to c + 1 of triangle t) gets 1 when no other triangle has it.
// Edges are bucketed by their lower union vertex id (counting sort), then matched per bucket.
function borderEdgeFlags(allIndices, ids, count) {
  let total = 0;
  for (const indices of allIndices) total += indices.length;
  const lo = new Int32Array(total);
  const hi = new Int32Array(total);
  let e = 0;
  allIndices.forEach((indices, l) => {
    const id = ids[l];
    for (let t = 0; t < indices.length; t += 3) {
      for (let c = 0; c < 3; c++, e++) {
        const a = id[indices[t + c]];
        const b = id[indices[t + ((c + 1) % 3)]];
        lo[e] = Math.min(a, b);
        hi[e] = Math.max(a, b);
      }
    }
  });
  const start = new Int32Array(count + 1);
  for (let i = 0; i < total; i++) start[lo[i] + 1] += 1;
  for (let v = 0; v < count; v++) start[v + 1] += start[v];
  const fill = start.slice(0, count);
  const bucket = new Int32Array(total); // edge ids grouped by lo
  for (let i = 0; i < total; i++) bucket[fill[lo[i]]++] = i;
  const flags = new Uint8Array(total);
  for (let v = 0; v < count; v++) {
    for (let a = start[v]; a < start[v + 1]; a++) {
      const ea = bucket[a];
      let shared = false;
      for (let b = start[v]; b < start[v + 1] && !shared; b++) {
        shared = b !== a && hi[bucket[b]] === hi[ea];
      }
      if (!shared) flags[ea] = 1;
    }
  }
  return flags;
}

function triangleIndices(layer) {
  if (layer.indices) return layer.indices;
  const n = layer.positions.length / 3;
  const indices = new Uint32Array(n);
  for (let i = 0; i < n; i++) indices[i] = i;
  return indices;
}

// Angle of the pixel-space vector (dx, dy) in [0, 2 pi).
function angleOf(dx, dy) {
  const a = Math.atan2(dy, dx);
  return a < 0 ? a + 2 * Math.PI : a;
}

// The parts of [0, 2 pi) that none of the wedges [start, start + width) covers (width < 2 pi),
// as [[from, to], ...] with from < to, a gap over the 0 / 2 pi wrap as one interval past 2 pi.
function uncoveredArcs(wedges) {
  const TAU = 2 * Math.PI;
  const EPS = 1e-6;
  const spans = [];
  for (const [start, width] of wedges) {
    if (start + width <= TAU) spans.push([start, start + width]);
    else spans.push([start, TAU], [0, start + width - TAU]);
  }
  spans.sort((a, b) => a[0] - b[0]);
  const gaps = [];
  let reach = 0;
  for (const [from, to] of spans) {
    if (from > reach + EPS) gaps.push([reach, from]);
    reach = Math.max(reach, to);
  }
  if (reach < TAU - EPS) gaps.push([reach, TAU]);
  if (spans.length === 0) return [[0, TAU]];
  // Join a gap that ends at 2 pi with one that starts at 0.
  if (gaps.length >= 2 && gaps[0][0] <= EPS && gaps[gaps.length - 1][1] >= TAU - EPS) {
    const first = gaps.shift();
    gaps[gaps.length - 1][1] = TAU + first[1];
  }
  return gaps.filter(([from, to]) => to - from > EPS);
}

// Builds the fringe triangles of the layer meshes `layers` ([{positions, uvs, indices}], as in
// the glb: positions in metres in the scene frame, uvs at the samples' pixel centres of the
// width x height LDI, v = 0 at the top). eye: the capture eye [x, y, z] in the same frame.
// Returns per layer {positions, uvs, triangles}: non-indexed triangles whose uvs sample that
// layer's texture, ordered nearest first (by depth from the capture eye); positions[w] are their
// vertices for a fringe widthsPx[w] LDI pixels wide (the same triangles, uvs and order for every
// width). Also the counts of border edges and border vertices over all layers.
export function buildFringes(layers, { width, height, eye, widthsPx = [FRINGE_PX, HOLE_FRINGE_PX] }) {
  const { ids, count } = unionVertexIds(layers);
  const allIndices = layers.map(triangleIndices);
  const border = borderEdgeFlags(allIndices, ids, count);
  const [ex, ey, ez] = eye;

  // Output triangles per layer, flat: depth, then (layer vertex, offset x, offset y) per corner,
  // offsets from the corner's base sample in units of the fringe's width (LDI pixels / width).
  const out = layers.map(() => []);
  const STRIDE = 10;

  // Border edges: a strip each, outward (away from the triangle's third corner). Border
  // vertices: union id -> index into fanBase, the layer and vertex their corner fan is made of.
  const borderIndex = new Int32Array(count).fill(-1);
  const fanBase = []; // [layer, vertex, layer, vertex, ...]
  let borderEdges = 0;
  let e = 0;
  for (let l = 0; l < layers.length; l++) {
    const indices = allIndices[l];
    const { positions: p, uvs: uv } = layers[l];
    const id = ids[l];
    const radius = (v) => Math.hypot(p[3 * v] - ex, p[3 * v + 1] - ey, p[3 * v + 2] - ez);
    for (let t = 0; t < indices.length; t += 3) {
      for (let c = 0; c < 3; c++, e++) {
        if (!border[e]) continue;
        borderEdges += 1;
        const i = indices[t + c];
        const j = indices[t + ((c + 1) % 3)];
        const k = indices[t + ((c + 2) % 3)];
        const dx = (uv[2 * j] - uv[2 * i]) * width;
        const dy = (uv[2 * j + 1] - uv[2 * i + 1]) * height;
        const length = Math.hypot(dx, dy);
        if (length === 0) continue;
        let nx = dy / length;
        let ny = -dx / length;
        if (nx * (uv[2 * k] - uv[2 * i]) * width + ny * (uv[2 * k + 1] - uv[2 * i + 1]) * height > 0) {
          nx = -nx;
          ny = -ny;
        }
        const ox = nx;
        const oy = ny;
        const depth = 0.5 * (radius(i) + radius(j));
        out[l].push(depth, i, 0, 0, j, 0, 0, j, ox, oy);
        out[l].push(depth, i, 0, 0, j, ox, oy, i, ox, oy);
        for (const v of [i, j]) {
          if (borderIndex[id[v]] >= 0) continue;
          borderIndex[id[v]] = fanBase.length / 2;
          fanBase.push(l, v);
        }
      }
    }
  }

  // Corner fans: at each border vertex, the directions (in pixel space) that no triangle there
  // covers, filled out to the fringe's width (the fan's polygon circumscribes the arc).
  const wedges = []; // per border vertex: [[start, width], ...] of its triangles' corners
  for (let b = 0; b < fanBase.length / 2; b++) wedges.push([]);
  for (let l = 0; l < layers.length; l++) {
    const indices = allIndices[l];
    const uv = layers[l].uvs;
    const id = ids[l];
    for (let t = 0; t < indices.length; t += 3) {
      for (let c = 0; c < 3; c++) {
        const v = indices[t + c];
        const b = borderIndex[id[v]];
        if (b < 0) continue;
        const a = indices[t + ((c + 1) % 3)];
        const z = indices[t + ((c + 2) % 3)];
        const a0 = angleOf((uv[2 * a] - uv[2 * v]) * width, (uv[2 * a + 1] - uv[2 * v + 1]) * height);
        const a1 = angleOf((uv[2 * z] - uv[2 * v]) * width, (uv[2 * z + 1] - uv[2 * v + 1]) * height);
        let turn = a1 - a0;
        if (turn < 0) turn += 2 * Math.PI;
        // The corner's interior is the smaller turn between its two edges.
        wedges[b].push(turn <= Math.PI ? [a0, turn] : [a1, 2 * Math.PI - turn]);
      }
    }
  }
  for (let b = 0; b < wedges.length; b++) {
    const l = fanBase[2 * b];
    const v = fanBase[2 * b + 1];
    const p = layers[l].positions;
    const depth = Math.hypot(p[3 * v] - ex, p[3 * v + 1] - ey, p[3 * v + 2] - ez);
    for (const [from, to] of uncoveredArcs(wedges[b])) {
      const steps = Math.ceil((to - from) / MAX_FAN_STEP - 1e-9);
      const step = (to - from) / steps;
      const reach = 1 / Math.cos(step / 2);
      for (let s = 0; s < steps; s++) {
        const a0 = from + s * step;
        const a1 = a0 + step;
        out[l].push(depth, v, 0, 0, v, reach * Math.cos(a0), reach * Math.sin(a0), v, reach * Math.cos(a1), reach * Math.sin(a1));
      }
    }
  }

  // Vertices: a corner at (offset x, offset y) x px LDI pixels from its base sample, at the
  // sample's radial depth from the capture eye, with the sample's texture coordinate (its colour).
  const meshes = out.map((flat, l) => {
    const n = flat.length / STRIDE;
    const order = Array.from({ length: n }, (_, t) => t).sort((a, b) => flat[a * STRIDE] - flat[b * STRIDE]);
    const { positions: p, uvs: uv } = layers[l];
    const uvs = new Float32Array(6 * n);
    const vertices = (px) => {
      const positions = new Float32Array(9 * n);
      let w = 0;
      for (const t of order) {
        for (let c = 0; c < 3; c++, w++) {
          const v = flat[t * STRIDE + 1 + 3 * c];
          const ox = flat[t * STRIDE + 2 + 3 * c] * px;
          const oy = flat[t * STRIDE + 3 + 3 * c] * px;
          const u = uv[2 * v];
          const vv = uv[2 * v + 1];
          uvs[2 * w] = u;
          uvs[2 * w + 1] = vv;
          if (ox === 0 && oy === 0) {
            positions[3 * w] = p[3 * v];
            positions[3 * w + 1] = p[3 * v + 1];
            positions[3 * w + 2] = p[3 * v + 2];
            continue;
          }
          // DESIGN.md: lon = (u - 0.5) 2 pi, lat = (0.5 - v) pi,
          // direction = (cos lat sin lon, sin lat, -cos lat cos lon).
          const r = Math.hypot(p[3 * v] - ex, p[3 * v + 1] - ey, p[3 * v + 2] - ez);
          const lon = (u + ox / width - 0.5) * 2 * Math.PI;
          const lat = (0.5 - Math.min(1, Math.max(0, vv + oy / height))) * Math.PI;
          const cosLat = Math.cos(lat);
          positions[3 * w] = ex + r * cosLat * Math.sin(lon);
          positions[3 * w + 1] = ey + r * Math.sin(lat);
          positions[3 * w + 2] = ez - r * cosLat * Math.cos(lon);
        }
      }
      return positions;
    };
    return { positions: widthsPx.map(vertices), uvs, triangles: n };
  });
  return { layers: meshes, borderEdges, borderVertices: fanBase.length / 2 };
}
