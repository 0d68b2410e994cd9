// The learned inpainter with the shipped weights (models/): it loads, fills a synthetic
// disocclusion with the background, leaves the context alone and never looks at the foreground.
#include "eyelevel/inpaint/learned.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {

// A 128x128 local view: a textured background plane at 4 m, a foreground box at 1.5 m on the
// left, and the hole a 14 px band right of the box edge (what the box hides from a shifted eye).
// The box's pixels are unknown (neither context nor hole) and painted red at 1.5 m.
InpaintRegion MakeRegion(int size, float foreground_depth_m, float foreground_red) {
  InpaintRegion r;
  r.color = ImageF(size, size, 3, 0.0f);
  r.depth = DepthMap(size, size, 1, 4.0f);
  r.context = ImageU8(size, size, 1, 0);
  r.hole = ImageU8(size, size, 1, 0);
  const int edge_x = size / 2;
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const float v = 0.35f + 0.1f * std::sin(0.3f * x) * std::cos(0.2f * y);
      if (x < edge_x) {  // Foreground box: unknown.
        r.depth.at(x, y) = foreground_depth_m;
        r.color.at(x, y, 0) = foreground_red;
        r.color.at(x, y, 1) = 0.05f;
        r.color.at(x, y, 2) = 0.05f;
      } else if (x < edge_x + 14) {
        r.hole.at(x, y) = 1;
        r.depth.at(x, y) = NAN;  // Unknown until filled.
        for (int c = 0; c < 3; ++c) r.color.at(x, y, c) = NAN;
      } else {
        r.context.at(x, y) = 1;
        r.depth.at(x, y) = 4.0f + 0.002f * y;
        r.color.at(x, y, 0) = v;
        r.color.at(x, y, 1) = v + 0.05f;
        r.color.at(x, y, 2) = v + 0.1f;
      }
    }
  }
  r.edges = ContextDepthEdges(r.depth, r.context);
  return r;
}

TEST(LearnedInpainter, ShippedWeightsFillTheBackground) {
  const std::unique_ptr<Inpainter> inpainter = MakeLearnedInpainter(InpainterOptions{});
  EXPECT_EQ(inpainter->name(), "learned");
  std::vector<InpaintRegion> regions = {MakeRegion(128, 1.5f, 0.9f), MakeRegion(64, 1.5f, 0.9f)};
  const InpaintRegion before = regions[0];
  inpainter->InpaintDepth(regions);
  inpainter->InpaintColor(regions);
  for (const InpaintRegion& r : regions) {
    double rel_sum = 0.0, red_excess = 0.0;
    int n = 0;
    for (int y = 0; y < r.height(); ++y) {
      for (int x = 0; x < r.width(); ++x) {
        if (r.hole.at(x, y) == 0) continue;
        const float d = r.depth.at(x, y);
        ASSERT_TRUE(std::isfinite(d) && d > 0.0f) << x << "," << y << ": " << d;
        rel_sum += std::abs(d - 4.0f) / 4.0f;
        for (int c = 0; c < 3; ++c) {
          const float v = r.color.at(x, y, c);
          ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f) << x << "," << y;
        }
        red_excess += r.color.at(x, y, 0) - r.color.at(x, y, 2);
        ++n;
      }
    }
    ASSERT_GT(n, 0);
    // Near the background plane (4 m), far from the foreground (1.5 m).
    EXPECT_LT(rel_sum / n, 0.2) << "size " << r.width();
    // The background is bluish (r < b); the red foreground must not leak in.
    EXPECT_LT(red_excess / n, 0.1) << "size " << r.width();
  }
  // Context pixels are left unchanged (bit-exact), and so are the unknown foreground pixels.
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      if (regions[0].hole.at(x, y) != 0) continue;
      ASSERT_EQ(regions[0].depth.at(x, y), before.depth.at(x, y));
      for (int c = 0; c < 3; ++c) ASSERT_EQ(regions[0].color.at(x, y, c), before.color.at(x, y, c));
    }
  }
}

TEST(LearnedInpainter, ForegroundValuesHaveNoInfluence) {
  const std::unique_ptr<Inpainter> inpainter = MakeLearnedInpainter(InpainterOptions{});
  std::vector<InpaintRegion> a = {MakeRegion(96, 1.5f, 0.9f)};
  std::vector<InpaintRegion> b = {MakeRegion(96, 0.7f, 0.1f)};
  for (auto* regions : {&a, &b}) {
    inpainter->InpaintDepth(*regions);
    inpainter->InpaintColor(*regions);
  }
  for (int y = 0; y < 96; ++y) {
    for (int x = 0; x < 96; ++x) {
      if (a[0].hole.at(x, y) == 0) continue;
      ASSERT_EQ(a[0].depth.at(x, y), b[0].depth.at(x, y)) << x << "," << y;
      ASSERT_EQ(a[0].color.at(x, y, 0), b[0].color.at(x, y, 0)) << x << "," << y;
    }
  }
}

// Not a check: prints the wall time of depth + colour for 16 regions of 128x128 (run with
// --gtest_also_run_disabled_tests; the model card quotes it).
TEST(LearnedInpainter, DISABLED_TimeBatchOf16) {
  const std::unique_ptr<Inpainter> inpainter = MakeLearnedInpainter(InpainterOptions{});
  std::vector<InpaintRegion> warmup(16, MakeRegion(128, 1.5f, 0.9f));
  inpainter->InpaintDepth(warmup);
  inpainter->InpaintColor(warmup);
  for (int run = 0; run < 3; ++run) {
    std::vector<InpaintRegion> regions(16, MakeRegion(128, 1.5f, 0.9f));
    const auto t0 = std::chrono::steady_clock::now();
    inpainter->InpaintDepth(regions);
    const auto t1 = std::chrono::steady_clock::now();
    inpainter->InpaintColor(regions);
    const auto t2 = std::chrono::steady_clock::now();
    std::printf("16 x 128x128: depth %.1f ms, colour %.1f ms\n",
                std::chrono::duration<double, std::milli>(t1 - t0).count(),
                std::chrono::duration<double, std::milli>(t2 - t1).count());
  }
}

TEST(ResolveModelsDir, ExplicitFolderWithoutWeightsIsAnError) {
  TempDir empty;
  InpainterOptions options;
  options.models_dir = empty.path().string();
  try {
    ResolveModelsDir(options);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(empty.path().string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeLearnedInpainter(options), Error);
}

TEST(ResolveModelsDir, FindsTheShippedModels) {
  const std::filesystem::path dir = ResolveModelsDir(InpainterOptions{});
  EXPECT_TRUE(std::filesystem::exists(dir / "inpaint_depth.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "inpaint_color.pt"));
}

}  // namespace
}  // namespace eyelevel
