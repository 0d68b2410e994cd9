#include "eyelevel/depth/estimator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/nn/depth_inference.h"
#include "eyelevel/synth/families.h"
#include "eyelevel/synth/textures.h"
#include "eyelevel/synth/tracer.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

const std::filesystem::path kExample =
    std::filesystem::path(EYELEVEL_SOURCE_DIR) / "examples" / "synth_room";

struct Example {
  ImageF rgb;
  DepthMap depth;
  double capture_height_m = 0.0;
};

const Example& SynthRoom() {
  static const Example e = [] {
    Example x;
    x.rgb = ConvertEncoding(ReadColor(kExample / "rgb.png"), ColorEncoding::kSrgb).rgb;
    x.depth = ReadDepth(kExample / "depth.exr");
    std::ifstream meta(kExample / "meta.json");
    x.capture_height_m = nlohmann::json::parse(meta).at("capture_height_m").get<double>();
    return x;
  }();
  return e;
}

const DepthNetwork& Shipped() {
  static const std::shared_ptr<const DepthNetwork> net = LoadDepthNetwork();
  return *net;
}

TEST(DepthEstimatorTest, ShippedWeightsGiveDepthWhoseFloorIsAtTheTrueHeight) {
  const Example& room = SynthRoom();
  const DepthEstimate e = EstimateDepth(room.rgb, Shipped());
  ASSERT_EQ(e.depth.width(), room.rgb.width());
  ASSERT_EQ(e.labels.height(), room.rgb.height());
  size_t positive = 0, within_25 = 0, valid = 0;
  for (size_t i = 0; i < e.depth.num_pixels(); ++i) {
    const float d = e.depth.data()[i], t = room.depth.data()[i];
    positive += d > 0.0f;
    if (!std::isfinite(t) || !std::isfinite(d)) continue;
    ++valid;
    within_25 += std::max(d / t, t / d) < 1.25f;
  }
  EXPECT_EQ(positive, e.depth.num_pixels());
  // Depth in the right range on most of a room never seen in training.
  EXPECT_GT(static_cast<double>(within_25) / static_cast<double>(valid), 0.5);
  // The floor fit of the unscaled depth puts the camera within 10% of its true height (the
  // shipped weights: 1.227 for 1.302 m, -5.8%). One scene is a draw (the stage-3 weights were
  // 10.1% low here); the next test measures the criterion over many scenes.
  ASSERT_TRUE(e.floor.has_value());
  EXPECT_NEAR(e.floor->camera_height / room.capture_height_m, 1.0, 0.10)
      << "camera height " << e.floor->camera_height << " for a true " << room.capture_height_m;
  EXPECT_EQ(e.scale, 1.0);
  EXPECT_EQ(e.scale_source, "network (unscaled)");
}

// The network's metric scale: the floor fit of the unscaled depth finds the true camera height
// within 10% (median over eight generated indoor scenes never trained on, at camera heights
// 1.25-1.67 m). A single scene can miss it: on the 40 bench scenes the shipped weights are within
// 10% on 37 (median error 3.2%). They give a median of 3.1% here (8 of 8 within 10%; the stage-3
// weights gave 4.9%, 7 of 8).
TEST(DepthEstimatorTest, FloorFitOfUnscaledDepthFindsTheCameraHeightOnHeldOutScenes) {
  const TextureLibrary textures = TextureLibrary::Load(TextureLibrary::DefaultFolders());
  std::vector<double> errors;
  for (int i = 0; i < 8; ++i) {
    const SceneFamily family = i % 2 == 0 ? SceneFamily::kRoom : SceneFamily::kCorridor;
    const SynthScene scene = GenerateScene(family, 424300 + static_cast<uint64_t>(i), textures);
    const double height_m = 1.25 + 0.06 * i;
    TraceOptions trace;
    trace.width = 512;
    trace.height = 256;
    const TracedView view =
        SceneTracer(scene, textures)
            .Render({scene.camera_xz.x(), height_m, scene.camera_xz.y()}, trace);
    const DepthEstimate e = EstimateDepth(view.rgb, Shipped());
    ASSERT_TRUE(e.floor.has_value()) << "scene " << i;
    errors.push_back(std::abs(e.floor->camera_height / height_m - 1.0));
  }
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const double median = 0.5 * (sorted[3] + sorted[4]);
  RecordProperty("height_errors", ::testing::PrintToString(errors));
  EXPECT_LT(median, 0.10) << "errors: " << ::testing::PrintToString(errors);
}

TEST(DepthEstimatorTest, CaptureHeightScalesTheDepthToTheFloor) {
  const Example& room = SynthRoom();
  DepthEstimateOptions options;
  options.capture_height_m = 2.0 * room.capture_height_m;
  const DepthEstimate unscaled = EstimateDepth(room.rgb, Shipped());
  const DepthEstimate scaled = EstimateDepth(room.rgb, Shipped(), options);
  ASSERT_TRUE(unscaled.floor.has_value());
  EXPECT_NEAR(scaled.scale, options.capture_height_m.value() / unscaled.floor->camera_height, 1e-9);
  EXPECT_EQ(scaled.scale_source, "floor fit");
  // The scale is applied before the (nonlinear) upsampling: compare medians.
  std::vector<float> ratio;
  for (size_t i = 0; i < scaled.depth.num_pixels(); ++i) {
    const float a = scaled.depth.data()[i], b = unscaled.depth.data()[i];
    if (std::isfinite(a) && std::isfinite(b)) ratio.push_back(a / b);
  }
  std::nth_element(ratio.begin(), ratio.begin() + static_cast<std::ptrdiff_t>(ratio.size() / 2),
                   ratio.end());
  EXPECT_NEAR(ratio[ratio.size() / 2], scaled.scale, 1e-3 * scaled.scale);
}

TEST(DepthEstimatorTest, AnyInputSizeGivesOutputsOfThatSize) {
  const Example& room = SynthRoom();
  for (const int w : {128, 1024}) {
    const DepthEstimate e = EstimateDepth(ResizeEquirect(room.rgb, w, w / 2), Shipped());
    EXPECT_EQ(e.depth.width(), w);
    EXPECT_EQ(e.depth.height(), w / 2);
    EXPECT_EQ(e.labels.width(), w);
  }
}

TEST(DepthEstimatorTest, HdrInputIsExposedToMidGreyForTheNetwork) {
  // A linear image ten times brighter than display white: clamping would make it all white.
  ImageF hdr(64, 32, 3);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      for (int c = 0; c < 3; ++c) hdr.at(x, y, c) = 10.0f * (0.5f + 0.5f * (x % 8) / 8.0f);
    }
  }
  const ImageF seen = NetworkInput({hdr, ColorEncoding::kLinear});
  std::vector<float> values(seen.values().begin(), seen.values().end());
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  EXPECT_NEAR(values[values.size() / 2], 0.46f, 0.03f);  // sRGB of linear 0.18.
  EXPECT_LT(*std::max_element(values.begin(), values.end()), 1.0f);
  // sRGB input is passed through untouched.
  const ImageF srgb(8, 4, 3, 0.3f);
  EXPECT_EQ(NetworkInput({srgb, ColorEncoding::kSrgb}).values(), srgb.values());
}

TEST(DepthEstimatorTest, BadInputsAreClearErrors) {
  EXPECT_NE(ErrorMessage([] { EstimateDepth(ImageF(100, 100, 3), Shipped()); }).find("2:1"),
            std::string::npos);
  DepthEstimateOptions options;
  options.capture_height_m = -1.0;
  EXPECT_NE(ErrorMessage([&] {
              EstimateDepth(SynthRoom().rgb, Shipped(), options);
            }).find("capture height"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { LoadDepthNetwork("/nonexistent/depth.pt"); }).find("depth.pt"),
            std::string::npos);
}

}  // namespace
}  // namespace eyelevel
