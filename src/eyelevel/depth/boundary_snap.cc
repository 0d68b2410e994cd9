#include "eyelevel/depth/boundary_snap.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

struct Sample {
  int x, y;
  int t;  // Signed step along the gradient (0 = the pixel itself).
};

}  // namespace

void BoundarySnapOptions::Check() const {
  if (!(threshold > 0.0 && threshold < 1.0))
    throw Error("boundary snap: threshold must be in (0, 1)");
  if (max_reach_px < 1 || max_reach_px > 64) {
    throw Error("boundary snap: max_reach_px must be in [1, 64]");
  }
  if (!(min_disparity_jump >= 0.0 && min_disparity_jump < 1.0)) {
    throw Error("boundary snap: min_disparity_jump must be in [0, 1)");
  }
  if (!(min_color_step >= 0.0)) throw Error("boundary snap: min_color_step must be >= 0");
}

DepthMap SnapDepthToBoundaries(const DepthMap& depth, const ImageF& boundary, const ImageF& srgb,
                               const BoundarySnapOptions& options, BoundarySnapStats* stats) {
  options.Check();
  if (depth.channels() != 1 || boundary.channels() != 1 || srgb.channels() != 3) {
    throw Error("boundary snap: needs one-channel depth and boundary maps and an RGB image");
  }
  const int w = depth.width(), h = depth.height();
  if (boundary.width() != w || boundary.height() != h || srgb.width() != w || srgb.height() != h) {
    throw Error("boundary snap: depth, boundary and image sizes differ");
  }
  BoundarySnapStats counts;
  DepthMap out = depth;
  auto wrap = [w](int x) { return ((x % w) + w) % w; };
  auto clamp_y = [h](int y) { return std::clamp(y, 0, h - 1); };
  auto finite_depth = [](float d) { return std::isfinite(d) && d > 0.0f; };
  auto in_band = [&](int x, int y) { return boundary.at(x, y) >= options.threshold; };
  auto log_depth = [&](int x, int y) { return std::log(static_cast<double>(depth.at(x, y))); };
  std::vector<Sample> walk;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!in_band(x, y)) continue;
      ++counts.band_pixels;
      const float d = depth.at(x, y);
      if (!finite_depth(d)) continue;
      // Direction of the log-depth gradient (central differences; a non-finite neighbour gives
      // no component).
      const int xl = wrap(x - 1), xr = wrap(x + 1), yu = clamp_y(y - 1), yd = clamp_y(y + 1);
      const bool hx = finite_depth(depth.at(xl, y)) && finite_depth(depth.at(xr, y));
      const bool hy = yu != yd && finite_depth(depth.at(x, yu)) && finite_depth(depth.at(x, yd));
      const double gx = hx ? log_depth(xr, y) - log_depth(xl, y) : 0.0;
      const double gy = hy ? log_depth(x, yd) - log_depth(x, yu) : 0.0;
      const double norm = std::hypot(gx, gy);
      if (!(norm > 1e-9)) continue;
      const double ux = gx / norm, uy = gy / norm;
      // Walk out of the band both ways: samples from side a (t < 0) to side b (t > 0).
      walk.clear();
      walk.push_back({x, y, 0});
      for (const int sign : {-1, 1}) {
        for (int t = 1; t <= options.max_reach_px; ++t) {
          const int sx = wrap(x + static_cast<int>(std::lround(sign * t * ux)));
          const int sy = clamp_y(y + static_cast<int>(std::lround(sign * t * uy)));
          walk.push_back({sx, sy, sign * t});
          if (!in_band(sx, sy)) break;
        }
      }
      std::sort(walk.begin(), walk.end(),
                [](const Sample& a, const Sample& b) { return a.t < b.t; });
      const Sample& a = walk.front();
      const Sample& b = walk.back();
      const float da = depth.at(a.x, a.y), db = depth.at(b.x, b.y);
      if (a.t == 0 || b.t == 0 || !finite_depth(da) || !finite_depth(db)) continue;
      const double disp_a = 1.0 / da, disp_b = 1.0 / db;
      if (std::abs(disp_a - disp_b) <= options.min_disparity_jump * std::max(disp_a, disp_b)) {
        continue;
      }
      // The largest colour step along the walk.
      double best_step = -1.0;
      size_t best = 0;
      for (size_t i = 0; i + 1 < walk.size(); ++i) {
        double sq = 0.0;
        for (int c = 0; c < 3; ++c) {
          const double diff =
              srgb.at(walk[i + 1].x, walk[i + 1].y, c) - srgb.at(walk[i].x, walk[i].y, c);
          sq += diff * diff;
        }
        const double step = std::sqrt(sq);
        if (step > best_step) {
          best_step = step;
          best = i;
        }
      }
      bool take_b;
      if (best_step >= options.min_color_step) {
        // The edge lies between walk[best] and walk[best + 1]: the pixel is on b's side when the
        // edge is behind it (at or before t = 0).
        take_b = walk[best + 1].t <= 0;
        ++counts.color_decided;
      } else {
        const double ld = std::log(static_cast<double>(d));
        take_b = std::abs(ld - std::log(static_cast<double>(db))) <
                 std::abs(ld - std::log(static_cast<double>(da)));
      }
      out.at(x, y) = take_b ? db : da;
      ++counts.snapped_pixels;
    }
  }
  if (stats != nullptr) *stats = counts;
  return out;
}

}  // namespace eyelevel
