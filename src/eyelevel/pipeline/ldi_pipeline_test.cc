#include "eyelevel/pipeline/ldi_pipeline.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

// A panel 2 m away in front of a wall 4 m away, both of one class: the semantic test leaves its
// outline uncut (same class) unless a boundary map vouches for it.
struct SameClassStep {
  explicit SameClassStep(const fs::path& dir) {
    constexpr int w = 128, h = 64;
    ImageF rgb(w, h, 3, 0.5f);
    DepthMap depth(w, h, 1, 4.0f);
    for (int y = 24; y < 40; ++y) {
      for (int x = 32; x < 96; ++x) {
        depth.at(x, y) = 2.0f;
        rgb.at(x, y, 0) = 0.2f;
      }
    }
    WriteColor(dir / "pano.png", {rgb, ColorEncoding::kSrgb});
    WriteDepth(dir / "depth.exr", depth);
    WriteLabels(dir / "labels.png", LabelMap(w, h, 1, 3));  // All wall.
    ImageF boundary(w / 2, h / 2, 3, 0.0f);                 // Half size: resampled on reading.
    for (int y = 10; y < 22; ++y) {
      for (int x = 14; x < 50; ++x) {
        for (int c = 0; c < 3; ++c) boundary.at(x, y, c) = 1.0f;
      }
    }
    WriteColor(dir / "boundary.png", {boundary, ColorEncoding::kSrgb});
    options.input = dir / "pano.png";
    options.depth = dir / "depth.exr";
    options.labels = dir / "labels.png";
    options.output = dir / "scene.ldi";
    options.inpainter = InpainterKind::kDiffusion;
  }
  LdiBuildRunOptions options;
};

TEST(LdiBuildRunTest, BoundaryMapCutsADepthStepWithinOneClass) {
  const TempDir temp("eyelevel_ldi_boundary_");
  SameClassStep scene(temp.path());
  const LdiBuildReport without = RunLdiBuild(scene.options);
  EXPECT_EQ(without.stats.edges, 0);
  scene.options.boundary = temp.path() / "boundary.png";
  const LdiBuildReport with = RunLdiBuild(scene.options);
  EXPECT_GE(with.stats.edges, 1);
  EXPECT_GT(with.samples, without.samples);  // Hidden samples behind the cut.
}

TEST(LdiBuildRunTest, BoundaryMapsThatAreNotProbabilitiesAreRefused) {
  const TempDir temp("eyelevel_ldi_boundary_bad_");
  const fs::path& dir = temp.path();
  ImageF colour(16, 8, 3, 0.5f);
  colour.at(3, 2, 1) = 0.9f;
  WriteColor(dir / "colour.png", {colour, ColorEncoding::kSrgb});
  WriteColor(dir / "square.png", {ImageF(8, 8, 3, 0.5f), ColorEncoding::kSrgb});
  WriteDepth(dir / "big.exr", DepthMap(16, 8, 1, 1.5f));
  const auto message = [&](const std::string& name) {
    try {
      LoadBoundaryMap(dir / name, 16, 8);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("colour.png").find("must be grey (pixel 3,2"), std::string::npos);
  EXPECT_NE(message("square.png").find("boundary map is 8x8"), std::string::npos);
  EXPECT_NE(message("big.exr").find("probabilities in [0, 1]"), std::string::npos);
  EXPECT_NE(message("missing.png").find("missing.png"), std::string::npos);
  EXPECT_TRUE(LoadBoundaryMap({}, 16, 8).empty());
}

TEST(EyeHeightSweepTest, ParsesThePapersRange) {
  const EyeHeightSweep sweep = EyeHeightSweep::Parse("1.41:1.90:0.01");
  const std::vector<double> heights = sweep.Heights();
  ASSERT_EQ(heights.size(), 50u);
  EXPECT_DOUBLE_EQ(heights.front(), 1.41);
  EXPECT_NEAR(heights.back(), 1.90, 1e-9);
  EXPECT_EQ(EyeHeightSweep::Parse("1.5:1.5:0.1").Heights().size(), 1u);
}

TEST(EyeHeightSweepTest, RejectsBadRanges) {
  EXPECT_NE(ErrorMessage([] { EyeHeightSweep::Parse("1.4-1.9"); }).find("FIRST:LAST:STEP"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { EyeHeightSweep::Parse("1.9:1.4:0.01"); }).find("FIRST <= LAST"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { EyeHeightSweep::Parse("1.4:1.9:0"); }).find("STEP > 0"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { EyeHeightSweep::Parse("1:100:0.001"); }).find("10000"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([] { EyeHeightSweep::Parse("1.4:1.9:0.1x"); }).find("FIRST:LAST:STEP"),
            std::string::npos);
}

TEST(LdiRenderRunOptionsTest, NeedsExactlyOneShiftForm) {
  LdiRenderRunOptions options;
  options.ldi = "scene.ldi";
  options.views.output = "out.png";
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("exactly one"), std::string::npos);
  options.shift_m = 0.1;
  options.Check();
  options.eye_height_m = 1.6;
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("exactly one"), std::string::npos);
  options.shift_m.reset();
  options.eye_height_m.reset();
  options.sweep = EyeHeightSweep::Parse("1.41:1.90:0.01");
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("output folder"), std::string::npos);
  options.sweep_dir = "views";
  options.Check();
  options.sweep_format = "gif";
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("png, jpg or exr"), std::string::npos);
}

}  // namespace
}  // namespace eyelevel
