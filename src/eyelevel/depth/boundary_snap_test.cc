#include "eyelevel/depth/boundary_snap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "eyelevel/util/error.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

// A 64 x 32 panorama: a near object (2 m, dark) on columns [0, edge_x) and a far wall (6 m,
// bright) beyond; the network-like depth ramps from 2 to 6 m over columns ramp_start..ramp_end.
struct RampScene {
  DepthMap depth{64, 32, 1};
  ImageF boundary{64, 32, 1};
  ImageF srgb{64, 32, 3};
};

RampScene MakeRamp(int edge_x, int ramp_start, int ramp_end, bool colour_edge) {
  RampScene s;
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      double d = 2.0;
      if (x >= ramp_end) {
        d = 6.0;
      } else if (x > ramp_start) {
        const double t = static_cast<double>(x - ramp_start) / (ramp_end - ramp_start);
        d = std::exp(std::log(2.0) + t * (std::log(6.0) - std::log(2.0)));
      }
      // Columns near 63 | 0 form a second edge (the seam): keep them away by a flat far wall.
      if (x >= 40) d = 6.0;
      s.depth.at(x, y) = static_cast<float>(d);
      s.boundary.at(x, y) = (x > ramp_start && x < ramp_end) ? 0.9f : 0.1f;
      const float v = colour_edge ? (x < edge_x ? 0.2f : 0.8f) : 0.5f;
      for (int c = 0; c < 3; ++c) s.srgb.at(x, y, c) = v;
    }
  }
  return s;
}

TEST(BoundarySnapTest, ARampBecomesAStepOnTheColourEdge) {
  // Ramp over columns 10..16 (band 11..15), colour edge between columns 12 and 13.
  const RampScene s = MakeRamp(13, 10, 16, true);
  BoundarySnapStats stats;
  const DepthMap out = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, {}, &stats);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 40; ++x) {
      const float expected = x < 13 ? 2.0f : 6.0f;
      if (x <= 10 || x >= 16) {
        EXPECT_FLOAT_EQ(out.at(x, y), s.depth.at(x, y)) << x << "," << y;  // Outside the band.
      } else {
        EXPECT_FLOAT_EQ(out.at(x, y), expected) << x << "," << y;
      }
    }
  }
  EXPECT_EQ(stats.band_pixels, 5 * 32);
  EXPECT_EQ(stats.snapped_pixels, 5 * 32);
  EXPECT_EQ(stats.color_decided, 5 * 32);
}

TEST(BoundarySnapTest, WithoutAColourEdgeTheStepIsAtTheRampsMiddle) {
  const RampScene s = MakeRamp(13, 10, 16, false);
  BoundarySnapStats stats;
  const DepthMap out = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, {}, &stats);
  EXPECT_EQ(stats.color_decided, 0);
  // Log depth is linear over the ramp: columns 11, 12 are nearer the near side, 14, 15 the far
  // side, 13 is the exact middle (ties go to the near side).
  for (int y = 0; y < 32; ++y) {
    EXPECT_FLOAT_EQ(out.at(11, y), 2.0f);
    EXPECT_FLOAT_EQ(out.at(12, y), 2.0f);
    EXPECT_FLOAT_EQ(out.at(14, y), 6.0f);
    EXPECT_FLOAT_EQ(out.at(15, y), 6.0f);
  }
}

TEST(BoundarySnapTest, SmallJumpsSkyAndPixelsOutsideTheBandAreLeftAlone) {
  RampScene s = MakeRamp(13, 10, 16, true);
  // A 5% depth change across the band is no discontinuity.
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 40; ++x)
      s.depth.at(x, y) = 2.0f + 0.1f * static_cast<float>(x > 12) + 0.001f * x;
  }
  BoundarySnapStats stats;
  DepthMap out = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, {}, &stats);
  EXPECT_EQ(stats.snapped_pixels, 0);
  for (size_t i = 0; i < out.num_pixels(); ++i) EXPECT_EQ(out.data()[i], s.depth.data()[i]);
  // A ramp towards the sky is the labels' business.
  s = MakeRamp(13, 10, 16, true);
  for (int y = 0; y < 32; ++y) {
    for (int x = 16; x < 64; ++x) s.depth.at(x, y) = std::numeric_limits<float>::infinity();
  }
  out = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, {}, &stats);
  for (int y = 0; y < 32; ++y) {
    // Pixels whose walk reaches the sky keep their depth.
    EXPECT_EQ(out.at(14, y), s.depth.at(14, y));
    EXPECT_EQ(out.at(15, y), s.depth.at(15, y));
  }
  // No band, nothing changes.
  s = MakeRamp(13, 10, 16, true);
  for (float& v : s.boundary.values()) v = 0.2f;
  out = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, {}, &stats);
  EXPECT_EQ(stats.band_pixels, 0);
  for (size_t i = 0; i < out.num_pixels(); ++i) EXPECT_EQ(out.data()[i], s.depth.data()[i]);
}

TEST(BoundarySnapTest, WrapsAcrossTheSeam) {
  // The scene rolled by 52 columns: the ramp (columns 10..16) now spans the seam (62, 63, 0..4):
  // the result is the rolled result.
  const RampScene s = MakeRamp(13, 10, 16, true);
  RampScene r = s;
  const int roll = 52;
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      const int sx = (x + 64 - roll) % 64;
      r.depth.at(x, y) = s.depth.at(sx, y);
      r.boundary.at(x, y) = s.boundary.at(sx, y);
      for (int c = 0; c < 3; ++c) r.srgb.at(x, y, c) = s.srgb.at(sx, y, c);
    }
  }
  const DepthMap a = SnapDepthToBoundaries(s.depth, s.boundary, s.srgb);
  const DepthMap b = SnapDepthToBoundaries(r.depth, r.boundary, r.srgb);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) EXPECT_EQ(b.at((x + roll) % 64, y), a.at(x, y)) << x << "," << y;
  }
}

TEST(BoundarySnapTest, BadInputsAreErrors) {
  const RampScene s = MakeRamp(13, 10, 16, true);
  EXPECT_NE(ErrorMessage([&] {
              SnapDepthToBoundaries(s.depth, ImageF(32, 16, 1), s.srgb);
            }).find("sizes differ"),
            std::string::npos);
  BoundarySnapOptions o;
  o.threshold = 1.5;
  EXPECT_NE(ErrorMessage([&] {
              SnapDepthToBoundaries(s.depth, s.boundary, s.srgb, o);
            }).find("threshold"),
            std::string::npos);
}

}  // namespace
}  // namespace eyelevel
