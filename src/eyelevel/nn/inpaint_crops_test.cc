// The inpainting crop set: holes never overlap the context, the nearer foreground next to a hole
// is left out, cutting is deterministic, the cache round-trips, and the encodings invert.
#include "eyelevel/nn/inpaint_crops.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eyelevel/image/depth_edges.h"
#include "eyelevel/nn/inpaint_net.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {

class InpaintCropsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("eyelevel_crops_");
    SynthOptions synth;
    synth.generator = 2;
    synth.families = {SceneFamily::kRoom, SceneFamily::kStreet};
    synth.count = 3;
    synth.seed = 4242;
    synth.width = 512;
    synth.height = 256;
    synth.shifts_m = {-0.25, 0.25};
    synth.aa_samples = 1;
    synth.output = dir_->path() / "data";
    RunSynth(synth);
  }
  static void TearDownTestSuite() { delete dir_; }

  static InpaintCropOptions Options() {
    InpaintCropOptions o;
    o.size = 64;
    o.crops_per_view = 3;
    o.val_scenes = 1;
    o.band_px = 8;
    o.seed = 5;
    return o;
  }

  static TempDir* dir_;
};

TempDir* InpaintCropsTest::dir_ = nullptr;

TEST_F(InpaintCropsTest, HolesContextAndForeground) {
  const InpaintCropOptions o = Options();
  const InpaintCropSet set = BuildInpaintCrops(dir_->path() / "data", o);
  ASSERT_FALSE(set.train.empty());
  ASSERT_FALSE(set.val.empty());
  EXPECT_EQ(set.train_scenes, 2);
  for (const InpaintCrop& c : set.train) {
    const size_t n = static_cast<size_t>(o.size) * o.size;
    ASSERT_EQ(c.hole.size(), n);
    int holes = 0;
    for (size_t i = 0; i < n; ++i) {
      EXPECT_FALSE(c.hole[i] != 0 && c.context[i] != 0) << "hole overlaps context at " << i;
      EXPECT_FALSE(c.edges[i] != 0 && c.context[i] == 0) << "edge outside the context at " << i;
      holes += c.hole[i];
    }
    EXPECT_GE(holes, 16);
  }
  // Same options, same bytes.
  const InpaintCropSet again = BuildInpaintCrops(dir_->path() / "data", o);
  ASSERT_EQ(again.train.size(), set.train.size());
  EXPECT_EQ(again.train.front().hole, set.train.front().hole);
  EXPECT_EQ(again.train.back().rgb, set.train.back().rgb);
}

TEST_F(InpaintCropsTest, CacheRoundTripAndStaleness) {
  const InpaintCropOptions o = Options();
  const std::filesystem::path cache = dir_->path() / "crops.bin";
  const InpaintCropSet built = LoadOrBuildInpaintCrops(dir_->path() / "data", cache, o);
  const std::optional<InpaintCropSet> read = LoadInpaintCrops(cache, o);
  ASSERT_TRUE(read.has_value());
  ASSERT_EQ(read->val.size(), built.val.size());
  EXPECT_EQ(read->val.back().depth_m, built.val.back().depth_m);
  EXPECT_EQ(read->train.back().labels, built.train.back().labels);
  InpaintCropOptions other = o;
  other.seed = 6;
  EXPECT_FALSE(LoadInpaintCrops(cache, other).has_value());
  // The Telea baseline gives finite numbers on them.
  const HoleMetrics telea = EvaluateTeleaBaseline(built.val, o.size);
  EXPECT_GT(telea.hole_pixels, 0);
  EXPECT_TRUE(std::isfinite(telea.depth_abs_rel));
  EXPECT_GT(telea.color_psnr_db, 5.0);
}

TEST(InpaintCrops, MissingFolderIsAnError) {
  EXPECT_THROW(BuildInpaintCrops("/nonexistent/eyelevel/data", InpaintCropOptions{}), Error);
  TempDir empty;
  EXPECT_THROW(BuildInpaintCrops(empty.path(), InpaintCropOptions{}), Error);
}

TEST(InpaintEncoding, DisparityRoundTripAndSky) {
  for (const float d : {0.5f, 1.0f, 3.0f, 40.0f}) {
    EXPECT_NEAR(DecodeDisparity(EncodeDisparity(d, 2.0), 2.0), d, 1e-4 * d);
  }
  EXPECT_EQ(EncodeDisparity(INFINITY, 2.0), 0.0f);
  EXPECT_EQ(EncodeDisparity(NAN, 2.0), 0.0f);
  const float far = DecodeDisparity(0.0f, 2.0);
  EXPECT_TRUE(std::isfinite(far));
  EXPECT_GT(far, 0.0f);
  EXPECT_TRUE(std::isfinite(DecodeDisparity(NAN, 2.0)));
}

TEST(InpaintEncoding, NearestFillExtendsTheContext) {
  // 5x1: context at x = 0 (value 1) and x = 4 (value 3); x = 1 and 3 copy their neighbour, x = 2
  // ties and takes the first context pixel in scan order.
  const uint8_t context[5] = {1, 0, 0, 0, 1};
  float planes[10] = {1, 9, 9, 9, 3, 10, 9, 9, 9, 30};
  NearestFill(5, 1, context, 2, planes);
  const float expected[10] = {1, 1, 1, 3, 3, 10, 10, 10, 30, 30};
  for (int i = 0; i < 10; ++i) EXPECT_EQ(planes[i], expected[i]) << i;
  const uint8_t none[2] = {0, 0};
  float lonely[2] = {5, 6};
  NearestFill(2, 1, none, 1, lonely);
  EXPECT_EQ(lonely[0], 0.0f);
  EXPECT_EQ(lonely[1], 0.0f);
}

TEST(InpaintEncoding, EdgesMarkTheNearerContextPixel) {
  DepthMap depth(4, 1, 1, 2.0f);
  depth.at(2, 0) = 5.0f;
  depth.at(3, 0) = INFINITY;
  ImageU8 context(4, 1, 1, 1);
  const ImageU8 edges = ContextDepthEdges(depth, context);
  EXPECT_EQ(edges.at(0, 0), 0);
  EXPECT_EQ(edges.at(1, 0), 1);  // 2 m next to 5 m.
  EXPECT_EQ(edges.at(2, 0), 1);  // 5 m next to the sky.
  EXPECT_EQ(edges.at(3, 0), 0);
  context.at(2, 0) = 0;
  const ImageU8 no_context = ContextDepthEdges(depth, context);
  EXPECT_EQ(no_context.at(1, 0), 0);
}

}  // namespace
}  // namespace eyelevel
