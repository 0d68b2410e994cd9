#include "eyelevel/inpaint/exemplar.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <iostream>
#include <vector>

#include "eyelevel/inpaint/diffusion.h"
#include "eyelevel/inpaint/inpaint_test_util.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

using testing_util::Band;
using testing_util::Disk;
using testing_util::Flat;
using testing_util::MakeScene;
using testing_util::PixelKind;
using testing_util::Scene;

using testing_util::Inpaint;
using testing_util::SameBits;

double HolePsnr(const InpaintRegion& region, const ImageF& truth) {
  return Psnr(region.color, truth, MetricMask{&region.hole});
}

InpainterOptions Seeded(int seed) {
  InpainterOptions options;
  options.seed = seed;
  return options;
}

TEST(ExemplarInpainterTest, IsNamedExemplar) {
  EXPECT_EQ(MakeExemplarInpainter({})->name(), "exemplar");
  EXPECT_EQ(MakeInpainter(InpainterKind::kExemplar, {})->name(), "exemplar");
}

TEST(ExemplarInpainterTest, FillsEveryHolePixelAndNothingElse) {
  const Scene scene =
      MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), testing_util::Checker(4));
  InpaintRegion region = scene.region;
  Inpaint(*MakeExemplarInpainter({}), region);
  testing_util::ExpectHoleFilled(region);
  testing_util::ExpectNonHoleUnchanged(scene.region, region);
  EXPECT_EQ(region.context.values(), scene.region.context.values());
  EXPECT_EQ(region.hole.values(), scene.region.hole.values());
}

TEST(ExemplarInpainterTest, UnknownPixelsNeverReachTheFill) {
  const Scene scene =
      MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), Flat(0.3f, 0.45f, 0.6f));
  const auto inpainter = MakeExemplarInpainter({});
  InpaintRegion red = scene.region;
  Inpaint(*inpainter, red);
  EXPECT_LT(testing_util::MaxHoleColorError(red, 0.3f, 0.45f, 0.6f), 1e-4);
  EXPECT_LT(testing_util::MaxHoleDepthRelError(red, scene.truth_depth), 0.02);
  // Other outlier values give the very same bits.
  InpaintRegion green = scene.region;
  testing_util::RepaintUnknown(green);
  Inpaint(*inpainter, green);
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      if (!red.hole.at(x, y)) continue;
      ASSERT_EQ(std::memcmp(red.color.pixel(x, y), green.color.pixel(x, y), 3 * sizeof(float)), 0)
          << "colour at (" << x << ", " << y << ")";
      ASSERT_EQ(red.depth.at(x, y), green.depth.at(x, y)) << "depth at (" << x << ", " << y << ")";
    }
  }
}

TEST(ExemplarInpainterTest, TexturedUnknownPixelsNeverReachTheFill) {
  const Scene scene = MakeScene(128, 128, Band(64, 88), testing_util::Stripes(8));
  const auto inpainter = MakeExemplarInpainter({});
  InpaintRegion red = scene.region;
  Inpaint(*inpainter, red);
  InpaintRegion green = scene.region;
  testing_util::RepaintUnknown(green);
  Inpaint(*inpainter, green);
  EXPECT_TRUE(SameBits(red, [&] {
    InpaintRegion g = green;  // Compare hole pixels only: unknown ones differ by construction.
    for (int y = 0; y < 128; ++y) {
      for (int x = 88; x < 128; ++x) {
        std::memcpy(g.color.pixel(x, y), red.color.pixel(x, y), 3 * sizeof(float));
        g.depth.at(x, y) = red.depth.at(x, y);
      }
    }
    return g;
  }()));
  // No hole pixel is reddish: every one is close to one of the two stripe colours.
  for (int y = 0; y < 128; ++y) {
    for (int x = 64; x < 88; ++x) {
      ASSERT_LT(red.color.at(x, y, 0) - red.color.at(x, y, 1), 0.2f)
          << "(" << x << ", " << y << ")";
    }
  }
}

TEST(ExemplarInpainterTest, ContinuesAPlanarBackgroundDepth) {
  const Scene scene = MakeScene(128, 128, Band(64, 88), testing_util::Checker(4));
  InpaintRegion region = scene.region;
  Inpaint(*MakeExemplarInpainter({}), region);
  EXPECT_LT(testing_util::MaxHoleDepthRelError(region, scene.truth_depth), 0.02);
}

// The point of the exemplar inpainter: periodic textures continue where diffusion blurs them.
// Observed here (hole PSNR): checker 4 px / disk hole: exemplar +inf (exact copy), diffusion
// 10.3 dB; stripes 8 px / band hole: +inf vs 9.3 dB; noisy oblique grating / disk hole: 35.6 dB
// (the noise floor) vs 11.1 dB. Asserted with wide headroom: +15 dB and at least 28 dB.
TEST(ExemplarInpainterTest, ReproducesPeriodicTexturesFarBetterThanDiffusion) {
  struct Case {
    const char* name;
    Scene scene;
  };
  std::vector<Case> cases;
  cases.push_back({"checker/disk", MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f),
                                             testing_util::Checker(4))});
  cases.push_back({"stripes/band", MakeScene(128, 128, Band(64, 88), testing_util::Stripes(8))});
  cases.push_back({"noisy grating/disk", MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f),
                                                   testing_util::NoisyGrating())});
  const auto exemplar = MakeExemplarInpainter({});
  const auto diffusion = MakeDiffusionInpainter({});
  for (Case& c : cases) {
    InpaintRegion by_exemplar = c.scene.region;
    Inpaint(*exemplar, by_exemplar);
    InpaintRegion by_diffusion = c.scene.region;
    Inpaint(*diffusion, by_diffusion);
    const double psnr_exemplar = HolePsnr(by_exemplar, c.scene.truth_color);
    const double psnr_diffusion = HolePsnr(by_diffusion, c.scene.truth_color);
    std::cout << c.name << ": hole PSNR exemplar " << psnr_exemplar << " dB, diffusion "
              << psnr_diffusion << " dB\n";
    EXPECT_GT(psnr_exemplar, psnr_diffusion + 15.0) << c.name;
    EXPECT_GT(psnr_exemplar, 28.0) << c.name;
  }
}

TEST(ExemplarInpainterTest, ContinuesTheTextureNextToTheHole) {
  // Context: checker far from the hole (columns < 32), stripes next to it; the hole continues
  // the stripes.
  const auto stripes = testing_util::Stripes(8);
  const auto checker = testing_util::Checker(4);
  const Scene scene = MakeScene(128, 96, Band(72, 92), [&](int x, int y, float rgb[3]) {
    if (x < 32) {
      checker(x, y, rgb);
    } else {
      stripes(x, y, rgb);
    }
  });
  InpaintRegion region = scene.region;
  Inpaint(*MakeExemplarInpainter({}), region);
  EXPECT_GT(HolePsnr(region, scene.truth_color), 28.0);
}

TEST(ExemplarInpainterTest, SameSeedSameBytesAndThreadCountDoesNotMatter) {
  std::vector<InpaintRegion> batch;
  batch.push_back(
      MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), testing_util::Checker(4)).region);
  batch.push_back(MakeScene(64, 48, Band(30, 40), testing_util::NoisyGrating()).region);
  batch.push_back(
      MakeScene(40, 40, Disk(20.0f, 20.0f, 12.0f, 5.0f), testing_util::Checker(3)).region);
  const int threads_before = NumThreads();
  auto run = [&](int seed, int threads) {
    SetNumThreads(threads);
    std::vector<InpaintRegion> regions = batch;
    const auto inpainter = MakeExemplarInpainter(Seeded(seed));
    inpainter->InpaintDepth(regions);
    inpainter->InpaintColor(regions);
    return regions;
  };
  const std::vector<InpaintRegion> a = run(7, 1);
  const std::vector<InpaintRegion> b = run(7, 3);
  const std::vector<InpaintRegion> c = run(7, 1);
  const std::vector<InpaintRegion> other = run(8, 1);
  SetNumThreads(threads_before);
  bool any_differs = false;
  for (size_t i = 0; i < batch.size(); ++i) {
    EXPECT_TRUE(SameBits(a[i], b[i])) << "region " << i << ": 1 vs 3 threads";
    EXPECT_TRUE(SameBits(a[i], c[i])) << "region " << i << ": rerun";
    testing_util::ExpectHoleFilled(other[i]);
    any_differs = any_differs || !SameBits(a[i], other[i]);
  }
  // The seed does drive the search (on these textures a few pixels land elsewhere).
  EXPECT_TRUE(any_differs);
}

TEST(ExemplarInpainterTest, ThinContextFallsBackWithoutFailing) {
  // Context 3 columns wide: no 7x7 or 5x5 source patch, but 3x3 ones exist.
  Scene thin = MakeScene(32, 32, Band(3, 20), testing_util::Stripes(4));
  Inpaint(*MakeExemplarInpainter({}), thin.region);
  testing_util::ExpectHoleFilled(thin.region);
  // Context of single scattered pixels: no patch at all; the colour diffusion takes over.
  Scene sparse = MakeScene(
      24, 24,
      [](int x, int y) {
        if (x % 4 == 0 && y % 4 == 0) return PixelKind::kContext;
        return x < 16 ? PixelKind::kHole : PixelKind::kUnknown;
      },
      Flat(0.25f, 0.5f, 0.75f));
  Inpaint(*MakeExemplarInpainter({}), sparse.region);
  testing_util::ExpectHoleFilled(sparse.region);
  EXPECT_LT(testing_util::MaxHoleColorError(sparse.region, 0.25f, 0.5f, 0.75f), 0.01);
  // No context at all: the documented fallback.
  Scene none = MakeScene(16, 16, Band(0, 8), Flat(0.1f, 0.1f, 0.1f));
  Inpaint(*MakeExemplarInpainter({}), none.region);
  EXPECT_EQ(none.region.depth.at(3, 3), 100.0f);
  EXPECT_EQ(none.region.color.at(3, 3, 1), 0.5f);
}

TEST(ExemplarInpainterTest, LeavesARegionWithoutHoleUntouched) {
  const Scene scene = MakeScene(32, 32, Band(32, 32), testing_util::Checker(4));
  InpaintRegion region = scene.region;
  Inpaint(*MakeExemplarInpainter({}), region);
  EXPECT_TRUE(SameBits(region, scene.region));
}

// Not a pass/fail check: reports the time of one 128 x 128 region for the record.
TEST(ExemplarInpainterTest, ReportsTheTimeOfA128Region) {
  const Scene scene =
      MakeScene(128, 128, Disk(70.0f, 60.0f, 34.0f, 12.0f), testing_util::Checker(4));
  const auto inpainter = MakeExemplarInpainter({});
  InpaintRegion region = scene.region;
  constexpr int kRuns = 5;
  double depth_ms = 0.0;
  double color_ms = 0.0;
  for (int i = 0; i < kRuns; ++i) {
    region = scene.region;
    const auto t0 = std::chrono::steady_clock::now();
    inpainter->InpaintDepth(std::span<InpaintRegion>(&region, 1));
    const auto t1 = std::chrono::steady_clock::now();
    inpainter->InpaintColor(std::span<InpaintRegion>(&region, 1));
    const auto t2 = std::chrono::steady_clock::now();
    depth_ms += std::chrono::duration<double, std::milli>(t1 - t0).count() / kRuns;
    color_ms += std::chrono::duration<double, std::milli>(t2 - t1).count() / kRuns;
  }
  std::cout << "exemplar: 128x128 region, " << testing_util::CountHole(region) << " hole px: depth "
            << depth_ms << " ms, colour " << color_ms << " ms\n";
  testing_util::ExpectHoleFilled(region);
}

}  // namespace
}  // namespace eyelevel
