// Test support: a closed-form two-plane scene (an occluder plane in front of a striped wall)
// rendered as an equirect panorama from any eye height, for the LDI and renderer tests.
#pragma once

#include <cmath>
#include <limits>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/image.h"

namespace eyelevel::testing {

// An unbounded wall at z = -5 m and an unbounded occluder at z = -2 m whose top edge is at
// y = 1 m (world); rays with d.z >= 0 see sky. The wall has vertical and
// horizontal stripes; the occluder is plain red, so any foreground leaking behind it shows.
struct TwoPlaneView {
  ImageF rgb;
  DepthMap depth;
  LabelMap labels;
};

inline constexpr double kTwoPlaneOccluderZ = -2.0;
inline constexpr double kTwoPlaneWallZ = -5.0;
inline constexpr double kTwoPlaneOccluderTopY = 1.0;

inline TwoPlaneView RenderTwoPlanes(double eye_y, int width, int height) {
  TwoPlaneView view{ImageF(width, height, 3), DepthMap(width, height, 1),
                    LabelMap(width, height, 1)};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, width, height);
      float* c = view.rgb.pixel(x, y);
      if (d.z() >= -1e-6) {
        view.depth.at(x, y) = std::numeric_limits<float>::infinity();
        c[0] = 0.45f, c[1] = 0.65f, c[2] = 0.95f;
        view.labels.at(x, y) = 4;
        continue;
      }
      const double t_occ = kTwoPlaneOccluderZ / d.z();
      const double y_occ = eye_y + d.y() * t_occ;
      if (y_occ < kTwoPlaneOccluderTopY) {
        view.depth.at(x, y) = static_cast<float>(t_occ);
        c[0] = 0.9f, c[1] = 0.05f, c[2] = 0.05f;
        view.labels.at(x, y) = 5;
        continue;
      }
      const double t_wall = kTwoPlaneWallZ / d.z();
      const double wx = d.x() * t_wall, wy = eye_y + d.y() * t_wall;
      view.depth.at(x, y) = static_cast<float>(t_wall);
      const float s = static_cast<float>(0.5 + 0.2 * std::sin(wx * 6.0) + 0.2 * std::sin(wy * 9.0));
      c[0] = 0.2f * s + 0.1f, c[1] = 0.6f * s + 0.1f, c[2] = 0.4f * s + 0.2f;
      view.labels.at(x, y) = 3;
    }
  }
  return view;
}

}  // namespace eyelevel::testing
