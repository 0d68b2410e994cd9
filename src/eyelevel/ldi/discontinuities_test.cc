#include "eyelevel/ldi/discontinuities.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Sets columns x0..x1 (inclusive, wrapping: x0 > x1 crosses the seam) of rows y0..y1 to value.
template <typename T>
void FillRect(Image<T>& image, int x0, int x1, int y0, int y1, T value) {
  const int w = image.width();
  const int cols = WrapColumn(x1 - x0, w) + 1;
  for (int y = y0; y <= y1; ++y) {
    for (int i = 0; i < cols; ++i) image.at(WrapColumn(x0 + i, w), y) = value;
  }
}

// Pixel indices of the border of the rectangle x0..x1, y0..y1 (no wrap), sorted.
std::vector<int32_t> RectBorder(int w, int x0, int x1, int y0, int y1) {
  std::vector<int32_t> pixels;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (y == y0 || y == y1 || x == x0 || x == x1) pixels.push_back(y * w + x);
    }
  }
  return pixels;
}

bool Cut(const Discontinuities& disc, int x, int y, LinkDir dir) {
  return (disc.cuts.at(x, y) & LinkBit(dir)) != 0;
}

// Number of cut links (each counted once, from its right / down end's partner).
int CountCutLinks(const Discontinuities& disc) {
  int count = 0;
  for (int y = 0; y < disc.cuts.height(); ++y) {
    for (int x = 0; x < disc.cuts.width(); ++x) {
      count += Cut(disc, x, y, kLinkRight) ? 1 : 0;
      count += Cut(disc, x, y, kLinkDown) ? 1 : 0;
    }
  }
  return count;
}

// Checks every link of every pixel, across the seam and the poles: a cut is seen from both ends,
// pole links are never cut, and every cut link has a kept edge pixel at one end.
void ExpectSymmetricCuts(const Discontinuities& disc) {
  const int w = disc.cuts.width(), h = disc.cuts.height();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (const LinkDir dir : {kLinkRight, kLinkLeft, kLinkUp, kLinkDown}) {
        int qx = x, qy = y;
        LinkDir back = kLinkLeft;
        bool pole = false;
        switch (dir) {
          case kLinkRight:
            qx = WrapColumn(x + 1, w);
            back = kLinkLeft;
            break;
          case kLinkLeft:
            qx = WrapColumn(x - 1, w);
            back = kLinkRight;
            break;
          case kLinkUp:
            pole = y == 0;
            qy = pole ? 0 : y - 1;
            qx = pole ? WrapColumn(x + w / 2, w) : x;
            back = pole ? kLinkUp : kLinkDown;
            break;
          case kLinkDown:
            pole = y == h - 1;
            qy = pole ? y : y + 1;
            qx = pole ? WrapColumn(x + w / 2, w) : x;
            back = pole ? kLinkDown : kLinkUp;
            break;
        }
        ASSERT_EQ(Cut(disc, x, y, dir), Cut(disc, qx, qy, back))
            << "link " << int{dir} << " of (" << x << ", " << y << ") to (" << qx << ", " << qy
            << ")";
        if (pole) {
          ASSERT_FALSE(Cut(disc, x, y, dir)) << "pole link of (" << x << ", " << y << ")";
        }
        if (Cut(disc, x, y, dir)) {
          ASSERT_TRUE(disc.edge_id.at(x, y) >= 0 || disc.edge_id.at(qx, qy) >= 0)
              << "cut without a kept edge at (" << x << ", " << y << ")";
        }
      }
    }
  }
}

DiscontinuityOptions DepthOnly() {
  DiscontinuityOptions options;
  options.use_semantics = false;
  return options;
}

TEST(DiscontinuitiesTest, BoxInFrontOfWallIsOneEdge) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 5.0f);
  FillRect(depth, 20, 29, 10, 17, 2.0f);
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});

  ASSERT_EQ(disc.edges.size(), 1u);
  const DepthEdge& edge = disc.edges[0];
  EXPECT_EQ(edge.pixels, RectBorder(w, 20, 29, 10, 17));
  EXPECT_FLOAT_EQ(edge.foreground_depth_m, 2.0f);
  EXPECT_FLOAT_EQ(edge.background_depth_m, 5.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool border = std::binary_search(edge.pixels.begin(), edge.pixels.end(), y * w + x);
      EXPECT_EQ(disc.edge_id.at(x, y), border ? 0 : -1) << x << ", " << y;
    }
  }
  // Each boundary link is cut from both sides; the interior and the wall stay linked.
  EXPECT_TRUE(Cut(disc, 20, 12, kLinkLeft));
  EXPECT_TRUE(Cut(disc, 19, 12, kLinkRight));
  EXPECT_TRUE(Cut(disc, 25, 10, kLinkUp));
  EXPECT_TRUE(Cut(disc, 25, 9, kLinkDown));
  EXPECT_TRUE(Cut(disc, 29, 17, kLinkRight));
  EXPECT_TRUE(Cut(disc, 29, 17, kLinkDown));
  EXPECT_EQ(disc.cuts.at(24, 13), 0);
  EXPECT_EQ(disc.cuts.at(5, 5), 0);
  EXPECT_EQ(CountCutLinks(disc), 10 + 10 + 8 + 8);
  ExpectSymmetricCuts(disc);
  // The sharpened depth of a clean step is the input.
  EXPECT_EQ(disc.depth.values(), depth.values());
}

TEST(DiscontinuitiesTest, EdgesShorterThanTenPixelsAreDroppedAndStayLinked) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 5.0f);
  FillRect(depth, 5, 13, 8, 8, 2.0f);     // 9 pixels: dropped.
  FillRect(depth, 30, 39, 20, 20, 2.0f);  // 10 pixels: kept.
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});

  ASSERT_EQ(disc.edges.size(), 1u);
  EXPECT_EQ(disc.edges[0].pixels, RectBorder(w, 30, 39, 20, 20));
  for (int y = 6; y <= 10; ++y) {
    for (int x = 3; x <= 15; ++x) {
      EXPECT_EQ(disc.cuts.at(x, y), 0) << x << ", " << y;
      EXPECT_EQ(disc.edge_id.at(x, y), -1) << x << ", " << y;
    }
  }
  EXPECT_TRUE(Cut(disc, 30, 20, kLinkLeft));
  EXPECT_TRUE(Cut(disc, 35, 20, kLinkUp));
  EXPECT_TRUE(Cut(disc, 35, 21, kLinkUp));
  EXPECT_EQ(CountCutLinks(disc), 10 + 10 + 2);
  ExpectSymmetricCuts(disc);

  // The threshold is the option: with min_edge_px = 9 both are kept.
  DiscontinuityOptions options;
  options.min_edge_px = 9;
  EXPECT_EQ(FindDiscontinuities(depth, nullptr, nullptr, options).edges.size(), 2u);
}

TEST(DiscontinuitiesTest, EdgeCrossingTheSeamIsOneEdge) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 6.0f);
  FillRect(depth, w - 3, 2, 10, 15, 1.5f);  // Columns 61, 62, 63, 0, 1, 2.
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});

  ASSERT_EQ(disc.edges.size(), 1u);
  const DepthEdge& edge = disc.edges[0];
  EXPECT_EQ(edge.pixels.size(), 2u * 6u + 2u * 4u);
  EXPECT_EQ(edge.pixels.front(), 10 * w + 0);
  EXPECT_EQ(edge.pixels.back(), 15 * w + w - 1);
  for (int y = 10; y <= 15; ++y) {
    EXPECT_EQ(disc.edge_id.at(w - 3, y), 0);
    EXPECT_EQ(disc.edge_id.at(2, y), 0);
    // Inside the object the seam link is kept; its sides are cut.
    EXPECT_FALSE(Cut(disc, w - 1, y, kLinkRight));
    EXPECT_FALSE(Cut(disc, 0, y, kLinkLeft));
    EXPECT_TRUE(Cut(disc, w - 3, y, kLinkLeft));
    EXPECT_TRUE(Cut(disc, 2, y, kLinkRight));
  }
  EXPECT_FLOAT_EQ(edge.foreground_depth_m, 1.5f);
  EXPECT_FLOAT_EQ(edge.background_depth_m, 6.0f);
  ExpectSymmetricCuts(disc);
}

TEST(DiscontinuitiesTest, DiscontinuityOnTheSeamIsCutFromBothSides) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 6.0f);
  FillRect(depth, 0, 9, 10, 15, 1.5f);  // Left side of the object on the seam.
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});
  ASSERT_EQ(disc.edges.size(), 1u);
  for (int y = 10; y <= 15; ++y) {
    EXPECT_TRUE(Cut(disc, 0, y, kLinkLeft)) << y;
    EXPECT_TRUE(Cut(disc, w - 1, y, kLinkRight)) << y;
    EXPECT_EQ(disc.edge_id.at(w - 1, y), -1) << y;  // The background side is not an edge pixel.
  }
  ExpectSymmetricCuts(disc);
}

TEST(DiscontinuitiesTest, TouchingObjectsAtDifferentDepthsGiveSeparateEdges) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 10.0f);
  FillRect(depth, 10, 19, 8, 20, 2.0f);  // Near object.
  FillRect(depth, 20, 29, 8, 20, 4.0f);  // Farther object, touching it on the right.
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});

  ASSERT_EQ(disc.edges.size(), 2u);
  // Sorted by parallax: the near object (1/2 - 1/10) before the far one (1/4 - 1/10).
  EXPECT_FLOAT_EQ(disc.edges[0].foreground_depth_m, 2.0f);
  EXPECT_FLOAT_EQ(disc.edges[0].background_depth_m, 10.0f);
  EXPECT_EQ(disc.edges[0].pixels, RectBorder(w, 10, 19, 8, 20));
  EXPECT_FLOAT_EQ(disc.edges[1].foreground_depth_m, 4.0f);
  EXPECT_FLOAT_EQ(disc.edges[1].background_depth_m, 10.0f);
  for (size_t e = 0; e < disc.edges.size(); ++e) {
    for (const int32_t p : disc.edges[e].pixels) {
      EXPECT_EQ(disc.depth.data()[p], disc.edges[e].foreground_depth_m) << "pixel " << p;
      EXPECT_EQ(disc.edge_id.data()[p], static_cast<int32_t>(e)) << "pixel " << p;
    }
  }
  // The far object's left column is background to the near one (only its corners, which face
  // the wall, are its own edge pixels).
  EXPECT_EQ(disc.edge_id.at(20, 14), -1);
  EXPECT_EQ(disc.edge_id.at(20, 8), 1);
  EXPECT_TRUE(Cut(disc, 19, 14, kLinkRight));
  EXPECT_TRUE(Cut(disc, 20, 14, kLinkLeft));
  ExpectSymmetricCuts(disc);
}

TEST(DiscontinuitiesTest, CutsAreSymmetricOverTheWholeImage) {
  const int w = 96, h = 48;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> noise(0.99f, 1.01f);
  DepthMap depth(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) depth.at(x, y) = (y < 6 ? kInf : 8.0f) * noise(rng);
  }
  FillRect(depth, 0, 0, 3, 3, kNaN);      // A NaN hole in the sky.
  FillRect(depth, 90, 5, 20, 30, 2.0f);   // Across the seam.
  FillRect(depth, 0, 12, 35, 40, 3.0f);   // Starting on the seam.
  FillRect(depth, 40, 55, 2, 12, 1.0f);   // Into the sky.
  FillRect(depth, 50, 70, 10, 47, 4.0f);  // Down to the bottom row (pole).
  FillRect(depth, 60, 62, 15, 16, 1.0f);  // Small: dropped.
  FillRect(depth, 10, 30, 0, 1, 2.5f);    // Top row (pole).
  LabelMap labels(w, h, 1, 3);
  FillRect(labels, 50, 70, 10, 47, uint8_t{5});
  FillRect(labels, 0, 12, 35, 40, uint8_t{6});
  for (const bool semantics : {false, true}) {
    DiscontinuityOptions options;
    options.use_semantics = semantics;
    const Discontinuities disc = FindDiscontinuities(depth, &labels, nullptr, options);
    EXPECT_GE(disc.edges.size(), 3u);
    ExpectSymmetricCuts(disc);
    int seam_cuts = 0;
    for (int y = 0; y < h; ++y) seam_cuts += Cut(disc, w - 1, y, kLinkRight) ? 1 : 0;
    EXPECT_GT(seam_cuts, 0);
    // edge_id and the edges' pixel lists agree.
    int64_t listed = 0;
    for (size_t e = 0; e < disc.edges.size(); ++e) {
      EXPECT_TRUE(std::is_sorted(disc.edges[e].pixels.begin(), disc.edges[e].pixels.end()));
      EXPECT_GE(disc.edges[e].pixels.size(), 10u);
      for (const int32_t p : disc.edges[e].pixels) {
        EXPECT_EQ(disc.edge_id.data()[p], static_cast<int32_t>(e));
      }
      listed += static_cast<int64_t>(disc.edges[e].pixels.size());
    }
    EXPECT_EQ(listed, std::count_if(disc.edge_id.values().begin(), disc.edge_id.values().end(),
                                    [](int32_t id) { return id >= 0; }));
  }
}

TEST(DiscontinuitiesTest, SemanticsGateDepthJumps) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 5.0f);
  FillRect(depth, 20, 29, 10, 17, 2.0f);
  LabelMap same(w, h, 1, 3);
  const DiscontinuityOptions semantic;

  // Same class, no instances: the jump is not a discontinuity.
  Discontinuities disc = FindDiscontinuities(depth, &same, nullptr, semantic);
  EXPECT_TRUE(disc.edges.empty());
  EXPECT_EQ(CountCutLinks(disc), 0);
  // Depth-only fallback: semantics off, or no labels.
  EXPECT_EQ(FindDiscontinuities(depth, &same, nullptr, DepthOnly()).edges.size(), 1u);
  EXPECT_EQ(FindDiscontinuities(depth, nullptr, nullptr, semantic).edges.size(), 1u);
  const LabelMap empty;
  EXPECT_EQ(FindDiscontinuities(depth, &empty, nullptr, semantic).edges.size(), 1u);
  // Class change.
  LabelMap furniture = same;
  FillRect(furniture, 20, 29, 10, 17, uint8_t{5});
  disc = FindDiscontinuities(depth, &furniture, nullptr, semantic);
  ASSERT_EQ(disc.edges.size(), 1u);
  EXPECT_EQ(disc.edges[0].pixels, RectBorder(w, 20, 29, 10, 17));
  // Same class, different instances.
  ImageU16 instances(w, h, 1, 1);
  FillRect(instances, 20, 29, 10, 17, uint16_t{2});
  EXPECT_EQ(FindDiscontinuities(depth, &same, &instances, semantic).edges.size(), 1u);
  const ImageU16 one_instance(w, h, 1, 1);
  EXPECT_TRUE(FindDiscontinuities(depth, &same, &one_instance, semantic).edges.empty());
}

TEST(DiscontinuitiesTest, TheBoundaryHeadPassesTheSemanticTestWhereItFires) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 5.0f);
  FillRect(depth, 20, 29, 10, 17, 2.0f);
  const LabelMap same(w, h, 1, 3);
  const DiscontinuityOptions semantic;
  // A boundary band one pixel wide on each side of the box's border: the same-class jump is cut.
  ImageF boundary(w, h, 1, 0.1f);
  for (const int32_t p : RectBorder(w, 20, 29, 10, 17)) boundary.data()[p] = 0.8f;
  const Discontinuities disc = FindDiscontinuities(depth, &same, nullptr, semantic, &boundary);
  ASSERT_EQ(disc.edges.size(), 1u);
  EXPECT_EQ(disc.edges[0].pixels, RectBorder(w, 20, 29, 10, 17));
  // Below the threshold, or without labels to guide (depth only anyway), nothing changes.
  const ImageF quiet(w, h, 1, 0.4f);
  EXPECT_TRUE(FindDiscontinuities(depth, &same, nullptr, semantic, &quiet).edges.empty());
  // The boundary map never invents a jump: a flat depth stays uncut.
  const DepthMap flat(w, h, 1, 5.0f);
  EXPECT_TRUE(FindDiscontinuities(flat, &same, nullptr, semantic, &boundary).edges.empty());
  const ImageF small(w / 2, h, 1);
  EXPECT_THROW(FindDiscontinuities(depth, &same, nullptr, semantic, &small), Error);
}

TEST(DiscontinuitiesTest, SmoothSlantedSurfacesHaveNoEdges) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      depth.at(x, y) = static_cast<float>(3.0 + 0.5 * std::sin(kTwoPi * x / w) + 0.05 * y);
    }
  }
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, DepthOnly());
  EXPECT_TRUE(disc.edges.empty());
  EXPECT_EQ(CountCutLinks(disc), 0);
}

TEST(DiscontinuitiesTest, FarStepsBelowTheAbsoluteDisparityAreNotCut) {
  const int w = 64, h = 32;
  DepthMap depth(w, h, 1, 120.0f);
  FillRect(depth, 20, 29, 10, 17, 100.0f);  // 20% farther, but 1/100 - 1/120 < 0.02 / m.
  EXPECT_TRUE(FindDiscontinuities(depth, nullptr, nullptr, DepthOnly()).edges.empty());
  DiscontinuityOptions options = DepthOnly();
  options.min_disparity_abs = 0.001;
  EXPECT_EQ(FindDiscontinuities(depth, nullptr, nullptr, options).edges.size(), 1u);
}

TEST(DiscontinuitiesTest, SkyBehindAnObjectIsAnEdgeWithInfiniteBackground) {
  const int w = 64, h = 32;
  for (const float sky : {kInf, kNaN}) {
    DepthMap depth(w, h, 1, sky);
    FillRect(depth, 20, 29, 10, 17, 3.0f);
    LabelMap labels(w, h, 1, 0);  // Same label everywhere: sky needs no semantic change.
    const Discontinuities disc = FindDiscontinuities(depth, &labels, nullptr, {});
    ASSERT_EQ(disc.edges.size(), 1u);
    EXPECT_EQ(disc.edges[0].pixels, RectBorder(w, 20, 29, 10, 17));
    EXPECT_FLOAT_EQ(disc.edges[0].foreground_depth_m, 3.0f);
    EXPECT_EQ(disc.edges[0].background_depth_m, kInf);
    EXPECT_TRUE(Cut(disc, 20, 12, kLinkLeft));
    EXPECT_TRUE(Cut(disc, 19, 12, kLinkRight));
    EXPECT_EQ(disc.edge_id.at(19, 12), -1);
    EXPECT_TRUE(std::isnan(disc.depth.at(0, 0)) == std::isnan(sky));
    ExpectSymmetricCuts(disc);
  }
}

TEST(DiscontinuitiesTest, EdgesAreSortedByParallax) {
  const int w = 96, h = 32;
  DepthMap depth(w, h, 1, 20.0f);
  FillRect(depth, 5, 14, 5, 10, 4.0f);    // Parallax 1/4 - 1/20 = 0.2.
  FillRect(depth, 30, 39, 5, 10, 1.0f);   // 0.95.
  FillRect(depth, 60, 69, 5, 10, 2.0f);   // 0.45.
  FillRect(depth, 80, 89, 20, 25, 4.0f);  // 0.2 again: after the first by pixel index.
  const Discontinuities disc = FindDiscontinuities(depth, nullptr, nullptr, {});
  ASSERT_EQ(disc.edges.size(), 4u);
  EXPECT_FLOAT_EQ(disc.edges[0].foreground_depth_m, 1.0f);
  EXPECT_FLOAT_EQ(disc.edges[1].foreground_depth_m, 2.0f);
  EXPECT_FLOAT_EQ(disc.edges[2].foreground_depth_m, 4.0f);
  EXPECT_EQ(disc.edges[2].pixels.front(), 5 * w + 5);
  EXPECT_FLOAT_EQ(disc.edges[3].foreground_depth_m, 4.0f);
  EXPECT_EQ(disc.edges[3].pixels.front(), 20 * w + 80);
  EXPECT_EQ(disc.edge_id.at(30, 5), 0);
  EXPECT_EQ(disc.edge_id.at(80, 20), 3);
}

TEST(DiscontinuitiesTest, OptionsCheckRejectsBadValues) {
  EXPECT_NO_THROW(DiscontinuityOptions{}.Check());
  const auto expect_bad = [](auto set) {
    DiscontinuityOptions options;
    set(options);
    EXPECT_THROW(options.Check(), Error);
  };
  expect_bad([](DiscontinuityOptions& o) { o.min_disparity_jump = -0.1; });
  expect_bad([](DiscontinuityOptions& o) { o.min_disparity_jump = 1.0; });
  expect_bad([](DiscontinuityOptions& o) { o.min_disparity_jump = std::nan(""); });
  expect_bad([](DiscontinuityOptions& o) { o.min_disparity_abs = -1.0; });
  expect_bad([](DiscontinuityOptions& o) { o.min_disparity_abs = HUGE_VAL; });
  expect_bad([](DiscontinuityOptions& o) { o.min_edge_px = 0; });
  expect_bad([](DiscontinuityOptions& o) { o.median_radius_px = -1; });
  expect_bad([](DiscontinuityOptions& o) { o.median_range = -0.5; });
  expect_bad([](DiscontinuityOptions& o) { o.median_range = std::nan(""); });
  try {
    DiscontinuityOptions options;
    options.min_edge_px = 0;
    options.Check();
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("min_edge_px"), std::string::npos) << e.what();
  }
  // FindDiscontinuities checks its options.
  DiscontinuityOptions bad;
  bad.median_range = -1.0;
  EXPECT_THROW(FindDiscontinuities(DepthMap(8, 4, 1, 1.0f), nullptr, nullptr, bad), Error);
}

TEST(DiscontinuitiesTest, RejectsInconsistentInputs) {
  const DepthMap depth(16, 8, 1, 2.0f);
  const LabelMap small_labels(16, 7, 1, 0);
  try {
    FindDiscontinuities(depth, &small_labels, nullptr, {});
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("label map is 16x7"), std::string::npos) << e.what();
  }
  const LabelMap labels(16, 8, 1, 0);
  const ImageU16 wide_instances(18, 8, 1, 0);
  EXPECT_THROW(FindDiscontinuities(depth, &labels, &wide_instances, {}), Error);
  EXPECT_THROW(FindDiscontinuities(DepthMap(16, 8, 2, 1.0f), nullptr, nullptr, {}), Error);
  EXPECT_THROW(FindDiscontinuities(DepthMap(15, 8, 1, 1.0f), nullptr, nullptr, {}), Error);
  EXPECT_THROW(FindDiscontinuities(DepthMap(), nullptr, nullptr, {}), Error);
  DepthMap negative = depth;
  negative.at(3, 3) = -1.0f;
  EXPECT_THROW(FindDiscontinuities(negative, nullptr, nullptr, {}), Error);
}

TEST(DiscontinuitiesTest, FullResolutionIsDeterministic) {
  const int w = 1024, h = 512;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> noise(0.995f, 1.005f);
  DepthMap depth(w, h, 1);
  LabelMap labels(w, h, 1, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) depth.at(x, y) = (y < 80 ? kInf : 9.0f) * noise(rng);
  }
  for (int i = 0; i < 40; ++i) {
    const int x0 = static_cast<int>(rng() % w), y0 = 60 + static_cast<int>(rng() % 400);
    const int x1 = WrapColumn(x0 + 5 + static_cast<int>(rng() % 80), w);
    const int y1 = std::min(h - 1, y0 + 5 + static_cast<int>(rng() % 60));
    FillRect(depth, x0, x1, y0, y1, 1.0f + static_cast<float>(i % 7));
    FillRect(labels, x0, x1, y0, y1, static_cast<uint8_t>(5 + i % 3));
  }
  const auto start = std::chrono::steady_clock::now();
  const Discontinuities a = FindDiscontinuities(depth, &labels, nullptr, {});
  const auto stop = std::chrono::steady_clock::now();
  std::cout << "FindDiscontinuities 1024x512: "
            << std::chrono::duration<double, std::milli>(stop - start).count() << " ms, "
            << a.edges.size() << " edges\n";
  const Discontinuities b = FindDiscontinuities(depth, &labels, nullptr, {});
  EXPECT_GT(a.edges.size(), 10u);
  EXPECT_EQ(a.cuts.values(), b.cuts.values());
  EXPECT_EQ(a.edge_id.values(), b.edge_id.values());
  ASSERT_EQ(a.edges.size(), b.edges.size());
  for (size_t e = 0; e < a.edges.size(); ++e) EXPECT_EQ(a.edges[e].pixels, b.edges[e].pixels);
  ExpectSymmetricCuts(a);
}

// Straightforward bilateral median: upper median of the accepted window values.
DepthMap ReferenceBilateralMedian(const DepthMap& depth, int radius, double range) {
  const int w = depth.width(), h = depth.height();
  DepthMap out = depth;
  std::vector<float> values;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float c = depth.at(x, y);
      if (!std::isfinite(c)) continue;
      const float tol = static_cast<float>(range) * c;
      values.clear();
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx) {
          const float v = depth.at(WrapColumn(x + dx, w), std::clamp(y + dy, 0, h - 1));
          if (std::isfinite(v) && std::fabs(v - c) <= tol) values.push_back(v);
        }
      }
      std::sort(values.begin(), values.end());
      out.at(x, y) = values[values.size() / 2];
    }
  }
  return out;
}

TEST(BilateralMedianTest, RemovesASpikeAndKeepsAStepExactly) {
  const int w = 32, h = 16;
  DepthMap depth(w, h, 1, 4.0f);
  FillRect(depth, 16, 31, 0, 15, 8.0f);  // Vertical step at x = 16 and at the seam.
  depth.at(5, 7) = 4.1f;                 // Spike within the range: removed.
  depth.at(0, 3) = 3.9f;                 // Spike on the seam: removed using the wrapped side.
  depth.at(20, 9) = kNaN;                // Sky stays sky.
  depth.at(21, 9) = kInf;
  const DepthMap out = BilateralMedian(depth, 2, 0.05);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (x == 20 && y == 9) {
        EXPECT_TRUE(std::isnan(out.at(x, y)));
      } else if (x == 21 && y == 9) {
        EXPECT_EQ(out.at(x, y), kInf);
      } else {
        EXPECT_EQ(out.at(x, y), x < 16 ? 4.0f : 8.0f) << x << ", " << y;
      }
    }
  }
  // A spike beyond the range is a feature of its own and is kept.
  DepthMap far_spike(w, h, 1, 4.0f);
  far_spike.at(5, 7) = 2.0f;
  EXPECT_EQ(BilateralMedian(far_spike, 2, 0.05).at(5, 7), 2.0f);
}

TEST(BilateralMedianTest, MatchesAReferenceImplementation) {
  const int w = 40, h = 20;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> value(1.0f, 1.3f);
  DepthMap depth(w, h, 1);
  for (float& d : depth.values()) {
    const uint32_t r = rng() % 20;
    d = r == 0 ? kNaN : r == 1 ? kInf : value(rng) * (r < 8 ? 1.0f : 3.0f);
  }
  for (const int radius : {1, 2, 3, 4, 5}) {
    for (const double range : {0.0, 0.05, 0.2, 10.0}) {
      const DepthMap out = BilateralMedian(depth, radius, range);
      const DepthMap ref = ReferenceBilateralMedian(depth, radius, range);
      ASSERT_TRUE(out.SameShape(ref));
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          const float o = out.at(x, y), r = ref.at(x, y);
          ASSERT_TRUE(o == r || (std::isnan(o) && std::isnan(r)))
              << "radius " << radius << " range " << range << " at (" << x << ", " << y
              << "): " << o << " vs " << r;
        }
      }
    }
  }
}

TEST(BilateralMedianTest, RadiusZeroIsIdentityAndBadArgumentsThrow) {
  DepthMap depth(8, 4, 1, 2.0f);
  depth.at(1, 1) = 3.0f;
  EXPECT_EQ(BilateralMedian(depth, 0, 0.05).values(), depth.values());
  EXPECT_THROW(BilateralMedian(depth, -1, 0.05), Error);
  EXPECT_THROW(BilateralMedian(depth, 1, -0.05), Error);
  EXPECT_THROW(BilateralMedian(DepthMap(8, 4, 3), 1, 0.05), Error);
}

}  // namespace
}  // namespace eyelevel
