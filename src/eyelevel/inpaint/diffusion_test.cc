#include "eyelevel/inpaint/diffusion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <iostream>
#include <limits>
#include <vector>

#include "eyelevel/inpaint/inpaint_test_util.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

using ::testing::HasSubstr;
using testing_util::Band;
using testing_util::Disk;
using testing_util::Flat;
using testing_util::MakeScene;
using testing_util::PixelKind;
using testing_util::Scene;

using testing_util::Inpaint;
using testing_util::SameBits;

TEST(DiffusionInpainterTest, IsNamedDiffusion) {
  EXPECT_EQ(MakeDiffusionInpainter({})->name(), "diffusion");
  EXPECT_EQ(MakeInpainter(InpainterKind::kDiffusion, {})->name(), "diffusion");
}

TEST(DiffusionInpainterTest, FillsEveryHolePixelAndNothingElse) {
  const Scene scene = MakeScene(128, 128, Band(64, 88), testing_util::Checker(4));
  InpaintRegion region = scene.region;
  Inpaint(*MakeDiffusionInpainter({}), region);
  testing_util::ExpectHoleFilled(region);
  testing_util::ExpectNonHoleUnchanged(scene.region, region);
  EXPECT_EQ(region.context.values(), scene.region.context.values());
  EXPECT_EQ(region.hole.values(), scene.region.hole.values());
}

TEST(DiffusionInpainterTest, UnknownPixelsNeverReachTheFill) {
  const Scene scene = MakeScene(128, 128, Band(64, 88), Flat(0.3f, 0.45f, 0.6f));
  const auto inpainter = MakeDiffusionInpainter({});
  InpaintRegion red = scene.region;
  Inpaint(*inpainter, red);
  // Next to red at 0.5 m, the hole keeps the background's colour and plane.
  EXPECT_LT(testing_util::MaxHoleColorError(red, 0.3f, 0.45f, 0.6f), 0.01);
  EXPECT_LT(testing_util::MaxHoleDepthRelError(red, scene.truth_depth), 0.02);
  // Other outlier values give the very same bits.
  InpaintRegion green = scene.region;
  testing_util::RepaintUnknown(green);
  Inpaint(*inpainter, green);
  for (int y = 0; y < 128; ++y) {
    for (int x = 64; x < 88; ++x) {
      ASSERT_EQ(std::memcmp(red.color.pixel(x, y), green.color.pixel(x, y), 3 * sizeof(float)), 0)
          << "colour at (" << x << ", " << y << ")";
      ASSERT_EQ(red.depth.at(x, y), green.depth.at(x, y)) << "depth at (" << x << ", " << y << ")";
    }
  }
}

TEST(DiffusionInpainterTest, ContinuesAPlanarBackgroundBehindADisk) {
  const Scene scene = MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), Flat(0.5f, 0.2f, 0.7f));
  ASSERT_GT(testing_util::CountHole(scene.region), 1500);
  InpaintRegion region = scene.region;
  Inpaint(*MakeDiffusionInpainter({}), region);
  testing_util::ExpectHoleFilled(region);
  EXPECT_LT(testing_util::MaxHoleDepthRelError(region, scene.truth_depth), 0.02);
  EXPECT_LT(testing_util::MaxHoleColorError(region, 0.5f, 0.2f, 0.7f), 0.01);
}

TEST(DiffusionInpainterTest, RegionWithoutContextGetsTheDocumentedFallback) {
  Scene scene = MakeScene(
      32, 24, [](int x, int) { return x < 10 ? PixelKind::kHole : PixelKind::kUnknown; },
      Flat(0.1f, 0.1f, 0.1f));
  Inpaint(*MakeDiffusionInpainter({}), scene.region);
  for (int y = 0; y < 24; ++y) {
    for (int x = 0; x < 10; ++x) {
      ASSERT_EQ(scene.region.depth.at(x, y), 100.0f);
      for (int c = 0; c < 3; ++c) ASSERT_EQ(scene.region.color.at(x, y, c), 0.5f);
    }
  }
}

TEST(DiffusionInpainterTest, SkyContextGivesAFiniteFarDepth) {
  Scene scene = MakeScene(48, 32, Band(24, 36), Flat(0.6f, 0.7f, 0.9f));
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 24; ++x)
      scene.region.depth.at(x, y) = std::numeric_limits<float>::infinity();
  }
  Inpaint(*MakeDiffusionInpainter({}), scene.region);
  testing_util::ExpectHoleFilled(scene.region);
  for (int y = 0; y < 32; ++y) {
    for (int x = 24; x < 36; ++x) ASSERT_GE(scene.region.depth.at(x, y), 999.0f);
  }
}

TEST(DiffusionInpainterTest, ContextWithInvalidDepthIsIgnored) {
  Scene scene = MakeScene(64, 32, Band(32, 44), Flat(0.2f, 0.2f, 0.2f));
  for (int y = 0; y < 32; ++y) {
    for (int x = 28; x < 32; ++x)
      scene.region.depth.at(x, y) = std::numeric_limits<float>::quiet_NaN();
  }
  Inpaint(*MakeDiffusionInpainter({}), scene.region);
  testing_util::ExpectHoleFilled(scene.region);
  EXPECT_LT(testing_util::MaxHoleDepthRelError(scene.region, scene.truth_depth), 0.02);
}

TEST(DiffusionInpainterTest, ABatchEqualsRegionsOneByOne) {
  std::vector<InpaintRegion> batch;
  batch.push_back(MakeScene(64, 48, Band(30, 40), testing_util::Checker(3)).region);
  batch.push_back(
      MakeScene(40, 40, Disk(20.0f, 20.0f, 12.0f, 5.0f), testing_util::Stripes(6)).region);
  batch.push_back(MakeScene(16, 16, Band(4, 12), Flat(0.9f, 0.1f, 0.4f)).region);
  std::vector<InpaintRegion> single = batch;
  const auto inpainter = MakeDiffusionInpainter({});
  inpainter->InpaintDepth(batch);
  inpainter->InpaintColor(batch);
  for (size_t i = 0; i < single.size(); ++i) {
    Inpaint(*inpainter, single[i]);
    EXPECT_TRUE(SameBits(batch[i], single[i])) << "region " << i;
  }
}

TEST(DiffusionInpainterTest, RejectsAnInconsistentRegion) {
  InpaintRegion region = MakeScene(16, 16, Band(4, 12), Flat(0.5f, 0.5f, 0.5f)).region;
  region.edges = ImageU8(16, 15, 1);
  const auto inpainter = MakeDiffusionInpainter({});
  EXPECT_THAT(ErrorMessage([&] { inpainter->InpaintDepth(std::span<InpaintRegion>(&region, 1)); }),
              HasSubstr("edges"));
  EXPECT_THAT(ErrorMessage([&] { inpainter->InpaintColor(std::span<InpaintRegion>(&region, 1)); }),
              HasSubstr("edges"));
}

// Not a pass/fail check: reports the time of one 128 x 128 region for the record.
TEST(DiffusionInpainterTest, ReportsTheTimeOfA128Region) {
  const Scene scene =
      MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), testing_util::Checker(4));
  const auto inpainter = MakeDiffusionInpainter({});
  InpaintRegion region = scene.region;
  const auto start = std::chrono::steady_clock::now();
  constexpr int kRuns = 5;
  for (int i = 0; i < kRuns; ++i) {
    region = scene.region;
    Inpaint(*inpainter, region);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
      kRuns;
  std::cout << "diffusion: 128x128 region, " << testing_util::CountHole(region)
            << " hole px: " << ms << " ms (depth + colour)\n";
  testing_util::ExpectHoleFilled(region);
}

}  // namespace
}  // namespace eyelevel
