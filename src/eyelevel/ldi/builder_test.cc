#include "eyelevel/ldi/builder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "eyelevel/inpaint/diffusion.h"
#include "eyelevel/ldi/test_scene.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/render/parallax.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

using testing::RenderTwoPlanes;
using testing::TwoPlaneView;

constexpr double kCaptureY = 1.5;
constexpr int kW = 512, kH = 256;

// Distance along the ray of pixel (x, y) from the capture eye to the wall plane.
double WallDepth(int x, int y) {
  const Eigen::Vector3d d = EquirectPixelToDirection(x, y, kW, kH);
  return testing::kTwoPlaneWallZ / d.z();
}

class LdiBuilderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    capture_ = new TwoPlaneView(RenderTwoPlanes(kCaptureY, kW, kH));
    inpainter_ = MakeDiffusionInpainter({}).release();
    ldi_ = new Ldi(BuildLdi({capture_->rgb, ColorEncoding::kSrgb}, capture_->depth,
                            &capture_->labels, nullptr, *inpainter_, {}, &stats_));
  }
  static void TearDownTestSuite() {
    delete ldi_;
    delete inpainter_;
    delete capture_;
  }
  static TwoPlaneView* capture_;
  static Inpainter* inpainter_;
  static Ldi* ldi_;
  static LdiBuildStats stats_;
};
TwoPlaneView* LdiBuilderTest::capture_ = nullptr;
Inpainter* LdiBuilderTest::inpainter_ = nullptr;
Ldi* LdiBuilderTest::ldi_ = nullptr;
LdiBuildStats LdiBuilderTest::stats_;

TEST_F(LdiBuilderTest, AddsALinkedLayerBehindTheOccluder) {
  ldi_->Validate();  // Symmetric links, neighbours adjacent, layer order.
  EXPECT_GE(stats_.edges, 1);
  EXPECT_GT(stats_.inpainted_samples, 500u);
  EXPECT_GE(ldi_->num_layers(), 2);
  // Some inpainted samples are linked to the captured background across the cut.
  int linked_to_context = 0;
  for (size_t i = static_cast<size_t>(kW) * kH; i < ldi_->num_samples(); ++i) {
    for (const int32_t n : ldi_->sample(i).link) {
      linked_to_context += n != kNoSample && ldi_->sample(n).layer == 0;
    }
  }
  EXPECT_GT(linked_to_context, 100);
}

TEST_F(LdiBuilderTest, HiddenRegionGetsBackgroundDepthAndNoForegroundColour) {
  int behind_occluder = 0, wrong_depth = 0, red = 0;
  for (size_t i = static_cast<size_t>(kW) * kH; i < ldi_->num_samples(); ++i) {
    const LdiSample& s = ldi_->sample(i);
    if (capture_->labels.at(s.x, s.y) != 5) continue;  // Only samples behind the occluder.
    ++behind_occluder;
    const double wall = WallDepth(s.x, s.y);
    wrong_depth += std::abs(s.depth_m - wall) > 0.05 * wall;
    red += s.rgb[0] > 0.6f && s.rgb[1] < 0.3f;
  }
  EXPECT_GT(behind_occluder, 500);
  EXPECT_LT(wrong_depth, behind_occluder / 50) << "of " << behind_occluder;
  EXPECT_EQ(red, 0);
}

TEST_F(LdiBuilderTest, ZeroShiftStillReproducesTheInput) {
  const LdiRenderResult r = RenderLdi(*ldi_, {});
  float worst = 0.0f;
  for (size_t i = 0; i < capture_->rgb.values().size(); ++i) {
    worst = std::max(worst, std::abs(r.color.values()[i] - capture_->rgb.values()[i]));
  }
  EXPECT_LT(worst, 1e-5f);
  EXPECT_EQ(std::count(r.layer_mask.values().begin(), r.layer_mask.values().end(), 1), 0);
}

TEST_F(LdiBuilderTest, RaisedEyeSeesTheInpaintedWallNotAHole) {
  const double dy = 0.25;
  const TwoPlaneView truth = RenderTwoPlanes(kCaptureY + dy, kW, kH);
  LdiRenderOptions options;
  options.shift_m = dy;
  const LdiRenderResult ldi = RenderLdi(*ldi_, options);
  ParallaxOptions parallax_options;
  parallax_options.shift_m = dy;
  const ParallaxResult parallax = RenderParallax(capture_->rgb, capture_->depth, parallax_options);
  // The disoccluded band: wall points seen from the raised eye that the occluder hides from the
  // capture eye.
  ImageU8 band(kW, kH, 1, 0);
  int band_pixels = 0, wall_depth = 0, from_layers = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (truth.labels.at(x, y) != 3) continue;
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, kW, kH);
      const Eigen::Vector3d wall_point =
          Eigen::Vector3d(0, kCaptureY + dy, 0) + d * truth.depth.at(x, y);
      const Eigen::Vector3d from_capture = wall_point - Eigen::Vector3d(0, kCaptureY, 0);
      const double t = testing::kTwoPlaneOccluderZ / from_capture.z();
      if (kCaptureY + from_capture.y() * t >= testing::kTwoPlaneOccluderTopY) continue;
      band.at(x, y) = 1;
      ++band_pixels;
      const float depth = truth.depth.at(x, y);
      wall_depth += std::abs(ldi.depth.at(x, y) - depth) < 0.05f * depth;
      from_layers += ldi.layer_mask.at(x, y);
    }
  }
  ASSERT_GT(band_pixels, 500);
  EXPECT_GT(wall_depth, band_pixels * 95 / 100);
  EXPECT_GT(from_layers, band_pixels * 90 / 100);
  const double psnr_ldi = Psnr(ldi.color, truth.rgb, {&band});
  const double psnr_parallax = Psnr(parallax.color, truth.rgb, {&band});
  EXPECT_GT(psnr_ldi, psnr_parallax + 2.0) << "parallax " << psnr_parallax;
  EXPECT_GT(Psnr(ldi.color, truth.rgb), Psnr(parallax.color, truth.rgb));
}

TEST(LdiBuilderOptionsTest, RejectsBadOptions) {
  LdiBuildOptions options;
  options.max_shift_m = 0.0;
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("max shift"), std::string::npos);
  options = {};
  options.max_view_px = 100;
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("multiple of 32"), std::string::npos);
}

TEST(LdiBuilderOptionsTest, NoEdgesGiveOneLayer) {
  const int w = 64, h = 32;
  ImageF rgb(w, h, 3, 0.3f);
  DepthMap depth(w, h, 1, 3.0f);
  const auto inpainter = MakeDiffusionInpainter({});
  const Ldi ldi = BuildLdi({rgb, ColorEncoding::kSrgb}, depth, nullptr, nullptr, *inpainter, {});
  EXPECT_EQ(ldi.num_layers(), 1);
  EXPECT_EQ(ldi.num_samples(), static_cast<size_t>(w * h));
}

TEST(LdiBuilderOptionsTest, UnmixedEdgesStillReproduceTheInputAtZeroShift) {
  // The analytic room is anti-aliased (3x3 samples), so its depth edges carry mixed colours.
  ImageF rgb;
  DepthMap depth;
  LabelMap labels;
  AnalyticRoom().Render(Eigen::Vector3d(0.3, 1.4, 0.4), 256, 128, &rgb, &depth, &labels);
  const auto inpainter = MakeDiffusionInpainter({});
  LdiBuildOptions options;
  options.unmix_edges = true;
  const Ldi ldi =
      BuildLdi({rgb, ColorEncoding::kSrgb}, depth, &labels, nullptr, *inpainter, options);
  ldi.Validate();
  int mattes = 0;
  for (size_t i = 0; i < static_cast<size_t>(rgb.num_pixels()); ++i) {
    for (const uint8_t m : ldi.sample(i).matte) mattes += m != kNoMatte && m > 0;
  }
  EXPECT_GT(mattes, 20);
  // The fringe at each matte composites the un-mixed background back to the captured colour
  // (exactly, except where un-mixing had to clamp a channel at 0).
  const LdiRenderResult r = RenderLdi(ldi, {});
  float worst = 0.0f;
  for (size_t i = 0; i < rgb.values().size(); ++i) {
    worst = std::max(worst, std::abs(r.color.values()[i] - rgb.values()[i]));
  }
  EXPECT_LT(worst, 0.05f);
  EXPECT_GT(Psnr(r.color, rgb), 60.0);
}

}  // namespace
}  // namespace eyelevel
