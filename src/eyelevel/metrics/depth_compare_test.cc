#include "eyelevel/metrics/depth_compare.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// Reference with depths in [0.5, 20).
DepthMap Reference(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.5f, 20.0f);
  DepthMap depth(width, height, 1);
  for (float& v : depth.values()) v = uniform(rng);
  return depth;
}

DepthMap Scaled(const DepthMap& depth, double factor) {
  DepthMap out = depth;
  for (float& v : out.values()) v = static_cast<float>(v * factor);
  return out;
}

TEST(DepthCompareTest, IdenticalMapsHaveNoErrorAndUnitScale) {
  const DepthMap b = Reference(32, 16, 1);
  const std::optional<DepthComparison> c = CompareDepth(b, b);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->valid_pixels, 512u);
  EXPECT_EQ(c->scale, 1.0);
  EXPECT_FALSE(c->resized);
  for (const DepthMetrics& m : {c->raw, c->aligned}) {
    EXPECT_EQ(m.abs_rel, 0.0);
    EXPECT_EQ(m.rmse, 0.0);
    EXPECT_EQ(m.delta1, 1.0);
    EXPECT_EQ(m.pixels, 512u);
  }
}

TEST(DepthCompareTest, MedianAlignmentUndoesAGlobalScale) {
  // A = k B: raw AbsRel |k - 1|, aligned scale 1 / k and no error, for both directions.
  const DepthMap b = Reference(40, 20, 2);
  for (const double k : {2.0, 0.5, 1.7}) {
    const std::optional<DepthComparison> c = CompareDepth(Scaled(b, k), b);
    ASSERT_TRUE(c.has_value());
    EXPECT_NEAR(c->scale, 1.0 / k, 1e-6) << k;
    EXPECT_NEAR(c->raw.abs_rel, std::abs(k - 1.0), 1e-6) << k;
    EXPECT_NEAR(c->raw.rmse_log, std::abs(std::log(k)), 1e-6) << k;
    EXPECT_EQ(c->raw.delta1, 0.0) << k;
    EXPECT_NEAR(c->aligned.abs_rel, 0.0, 1e-6) << k;
    EXPECT_NEAR(c->aligned.rmse, 0.0, 1e-5) << k;
    EXPECT_EQ(c->aligned.delta1, 1.0) << k;
  }
}

TEST(DepthCompareTest, HandComputedMediansOverTheValidPixelsOnly) {
  // Pixels (a, b): (1, 2) (2, 3) (4, 8) (8, 9) valid; (NaN, 5) and (3, 0) not.
  DepthMap a(6, 1, 1), b(6, 1, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float av[6] = {1, 2, 4, 8, nan, 3}, bv[6] = {2, 3, 8, 9, 5, 0};
  for (int x = 0; x < 6; ++x) {
    a.at(x, 0) = av[x];
    b.at(x, 0) = bv[x];
  }
  const std::optional<DepthComparison> c = CompareDepth(a, b);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->valid_pixels, 4u);
  EXPECT_EQ(c->selected_pixels, 5u);   // B's 0 is never selected; A's NaN only fails validity.
  EXPECT_DOUBLE_EQ(c->median_a, 3.0);  // (2 + 4) / 2.
  EXPECT_DOUBLE_EQ(c->median_b, 5.5);  // (3 + 8) / 2.
  EXPECT_DOUBLE_EQ(c->scale, 5.5 / 3.0);
  EXPECT_EQ(c->max_b, 9.0);  // Not B's invalid pixels (5 is next to A's NaN).
  EXPECT_NEAR(c->raw.abs_rel, (0.5 + 1.0 / 3.0 + 0.5 + 1.0 / 9.0) / 4.0, 1e-12);
  const double s = 5.5 / 3.0;
  const double aligned_abs_rel = (std::abs(s - 2) / 2 + std::abs(2 * s - 3) / 3 +
                                  std::abs(4 * s - 8) / 8 + std::abs(8 * s - 9) / 9) /
                                 4.0;
  EXPECT_NEAR(c->aligned.abs_rel, aligned_abs_rel, 1e-6);
}

TEST(DepthCompareTest, MaxDepthAndMaskRestrictThePixels) {
  DepthMap a(4, 2, 1, 1.0f), b(4, 2, 1, 1.0f);
  b.at(0, 0) = 1e10f;  // A far "invalid" marker: wrong by far in A, excluded by max_depth.
  a.at(1, 0) = 3.0f;   // Wrong, but outside the mask below.
  ImageU8 mask(4, 2, 1, 1);
  mask.at(1, 0) = 0;
  DepthCompareOptions options;
  options.max_depth = 100.0;
  options.mask.mask = &mask;
  const std::optional<DepthComparison> c = CompareDepth(a, b, options);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->valid_pixels, 6u);
  EXPECT_EQ(c->raw.abs_rel, 0.0);
  EXPECT_EQ(c->raw.rmse, 0.0);
  const std::optional<DepthComparison> all = CompareDepth(a, b);
  ASSERT_TRUE(all.has_value());
  EXPECT_EQ(all->valid_pixels, 8u);
  EXPECT_GT(all->raw.rmse, 1e8);
  EXPECT_EQ(all->max_b, 1e10f);
  EXPECT_EQ(c->max_b, 1.0);
}

TEST(DepthCompareTest, ResizesTheDepthUnderTestToTheReference) {
  const DepthMap b(64, 32, 1, 4.0f);
  const DepthMap a(32, 16, 1, 2.0f);
  const std::optional<DepthComparison> c = CompareDepth(a, b);
  ASSERT_TRUE(c.has_value());
  EXPECT_TRUE(c->resized);
  EXPECT_EQ(c->valid_pixels, 64u * 32u);
  EXPECT_DOUBLE_EQ(c->scale, 2.0);
  EXPECT_DOUBLE_EQ(c->raw.abs_rel, 0.5);
  EXPECT_DOUBLE_EQ(c->aligned.abs_rel, 0.0);
}

TEST(DepthCompareTest, NoValidPixelIsNullopt) {
  const DepthMap a(8, 4, 1, std::numeric_limits<float>::quiet_NaN());
  const DepthMap b(8, 4, 1, 1.0f);
  EXPECT_FALSE(CompareDepth(a, b).has_value());
  DepthCompareOptions near;
  near.max_depth = 0.5;  // Every reference depth is 1.
  EXPECT_FALSE(CompareDepth(b, b, near).has_value());
}

TEST(DepthCompareTest, RejectsMismatchedShapes) {
  const DepthMap b(8, 4, 1, 1.0f);
  EXPECT_THROW(CompareDepth(DepthMap(8, 8, 1, 1.0f), b), Error);
  EXPECT_THROW(CompareDepth(DepthMap(8, 4, 3, 1.0f), b), Error);
  EXPECT_THROW(CompareDepth(DepthMap(), b), Error);
  const ImageU8 mask(4, 2, 1, 1);
  DepthCompareOptions options;
  options.mask.mask = &mask;
  EXPECT_THROW(CompareDepth(b, b, options), Error);
  DepthCompareOptions negative;
  negative.max_depth = -1.0;
  EXPECT_THROW(CompareDepth(b, b, negative), Error);
}

}  // namespace
}  // namespace eyelevel
