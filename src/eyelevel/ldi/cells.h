// The triangles of an LDI's linked pixel quads: the surface that the glTF mesh
// (export/ldi_mesh.h) and the stereo renderer (render/stereo_render.h) draw. For the quad
//   a b
//   c d
// with a at pixel (x, y), b its right and c its down neighbour, the triangles are
//   kind 0: a-c-d where a-c and c-d are linked;
//   kind 1: a-d-b where a-b and b-d are linked;
//   kind 2: a-c-b where a-b and a-c are linked but neither c-d nor b-d is;
//   kind 3: c-d-b where d-b and d-c are linked but a is cut from both b and c (keyed by d).
// So no triangle spans a cut link, no quad gets two overlapping triangles, and none crosses a
// pole (links over the pole are not used). Corners are counter-clockwise seen from the eye.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "eyelevel/ldi/ldi.h"

namespace eyelevel {

inline constexpr int kCellTriangleKinds = 4;

// The triangle of `kind` keyed by sample `key` (a for kinds 0-2, d for kind 3), or nullopt when
// the links do not make it.
inline std::optional<std::array<int32_t, 3>> CellTriangle(const Ldi& ldi, int32_t key, int kind) {
  const int h = ldi.height();
  auto link = [&](int32_t i, LinkDir dir) { return ldi.sample(i).link[static_cast<int>(dir)]; };
  auto down = [&](int32_t i) { return ldi.sample(i).y + 1 < h ? link(i, kLinkDown) : kNoSample; };
  auto up = [&](int32_t i) { return ldi.sample(i).y > 0 ? link(i, kLinkUp) : kNoSample; };
  auto right = [&](int32_t i) { return link(i, kLinkRight); };
  auto left = [&](int32_t i) { return link(i, kLinkLeft); };
  if (kind == 3) {
    const int32_t d = key, b = up(d), c = left(d);
    if (b < 0 || c < 0 || left(b) >= 0 || up(c) >= 0) return std::nullopt;
    return std::array<int32_t, 3>{c, d, b};
  }
  const int32_t a = key, b = right(a), c = down(a);
  const int32_t bd = b >= 0 ? down(b) : kNoSample, cr = c >= 0 ? right(c) : kNoSample;
  switch (kind) {
    case 0:
      if (c >= 0 && cr >= 0) return std::array<int32_t, 3>{a, c, cr};
      break;
    case 1:
      if (b >= 0 && bd >= 0) return std::array<int32_t, 3>{a, bd, b};
      break;
    case 2:
      if (b >= 0 && c >= 0 && bd < 0 && cr < 0) return std::array<int32_t, 3>{a, c, b};
      break;
    default:
      break;
  }
  return std::nullopt;
}

}  // namespace eyelevel
