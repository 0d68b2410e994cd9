#include "eyelevel/image/depth_edges.h"

#include <cmath>
#include <string>

#include "eyelevel/util/error.h"

namespace eyelevel {

ImageU8 ContextDepthEdges(const DepthMap& depth, const ImageU8& context, double max_ratio) {
  if (depth.channels() != 1 || context.channels() != 1 || depth.width() != context.width() ||
      depth.height() != context.height()) {
    throw Error("context depth edges: depth (" + std::to_string(depth.width()) + "x" +
                std::to_string(depth.height()) + "x" + std::to_string(depth.channels()) +
                ") and context (" + std::to_string(context.width()) + "x" +
                std::to_string(context.height()) + "x" + std::to_string(context.channels()) +
                ") must be single-channel images of the same size");
  }
  if (!(max_ratio >= 1.0)) {
    throw Error("context depth edges: max_ratio must be >= 1 (got " + std::to_string(max_ratio) +
                ")");
  }
  const int w = depth.width();
  const int h = depth.height();
  ImageU8 edges(w, h, 1, 0);
  // Compares context pixels a and b; NaN (invalid) depths never form an edge, +inf (sky) against
  // a finite depth always does and marks the finite one.
  auto compare = [&](int xa, int ya, int xb, int yb) {
    if (context.at(xa, ya) == 0 || context.at(xb, yb) == 0) return;
    const float da = depth.at(xa, ya);
    const float db = depth.at(xb, yb);
    if (std::isnan(da) || std::isnan(db)) return;
    const bool a_nearer = da < db;
    const double near_m = a_nearer ? da : db;
    const double far_m = a_nearer ? db : da;
    if (std::isinf(near_m)) return;  // Both at infinity.
    if (far_m > near_m * max_ratio) {
      if (a_nearer) {
        edges.at(xa, ya) = 1;
      } else {
        edges.at(xb, yb) = 1;
      }
    }
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (x + 1 < w) compare(x, y, x + 1, y);
      if (y + 1 < h) compare(x, y, x, y + 1);
    }
  }
  return edges;
}

}  // namespace eyelevel
