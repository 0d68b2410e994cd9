#include "eyelevel/pipeline/adapt.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <limits>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/level.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

TEST(ResolveShiftTest, ExplicitShiftOrHeights) {
  EXPECT_DOUBLE_EQ(ResolveShift(0.2, std::nullopt, std::nullopt), 0.2);
  EXPECT_DOUBLE_EQ(ResolveShift(std::nullopt, 1.40, 1.65), 0.25);
  EXPECT_DOUBLE_EQ(ResolveShift(std::nullopt, 1.40, 1.15), -0.25);
  EXPECT_THROW(ResolveShift(std::nullopt, std::nullopt, std::nullopt), Error);
  EXPECT_THROW(ResolveShift(std::nullopt, 1.4, std::nullopt), Error);
  EXPECT_THROW(ResolveShift(0.1, 1.4, 1.5), Error);
  EXPECT_THROW(ResolveShift(0.1, std::nullopt, 1.5), Error);
  EXPECT_DOUBLE_EQ(ResolveShift(0.1, 1.4, std::nullopt), 0.1);  // H only scales the depth.
  EXPECT_THROW(ResolveShift(std::nullopt, -1.0, 1.5), Error);
}

TEST(VerticalClearanceTest, FloorAndCeilingDistances) {
  // A room whose floor is 1.4 m below and ceiling 1.2 m above the eye, walls far away.
  const int w = 128, h = 64;
  DepthMap depth(w, h, 1);
  for (int y = 0; y < h; ++y) {
    const double lat = (0.5 - (y + 0.5) / h) * 3.14159265358979;
    const double s = std::sin(lat);
    for (int x = 0; x < w; ++x)
      depth.at(x, y) = static_cast<float>(std::min(50.0, s > 0 ? 1.2 / s : -1.4 / s));
  }
  EXPECT_NEAR(*VerticalClearance(depth, 0.3), 1.2, 1e-4);
  EXPECT_NEAR(*VerticalClearance(depth, -0.3), 1.4, 1e-4);
  EXPECT_FALSE(VerticalClearance(depth, 0.0).has_value());
  // Open sky above: nothing to hit going up.
  for (int y = 0; y < h / 2; ++y) {
    for (int x = 0; x < w; ++x) depth.at(x, y) = std::numeric_limits<float>::infinity();
  }
  EXPECT_FALSE(VerticalClearance(depth, 0.3).has_value());
}

TEST(AdaptTest, PerspectiveOutputNames) {
  PerspectiveCamera camera;
  camera.yaw_deg = 30;
  camera.pitch_deg = -10;
  camera.hfov_deg = 90;
  EXPECT_EQ(PerspectiveOutputPath("out/a.png", camera),
            fs::path("out/a_yaw30_pitch-10_hfov90.png"));
}

// Writes dir/pano.png and dir/depth.exr and returns the options adapting them by +0.25 m into
// dir/out.png.
AdaptOptions WritePanoAndDepth(const fs::path& dir, const ImageF& rgb, const DepthMap& depth) {
  WriteColor(dir / "pano.png", {rgb, ColorEncoding::kSrgb});
  WriteDepth(dir / "depth.exr", depth);
  AdaptOptions options;
  options.input = dir / "pano.png";
  options.depth = dir / "depth.exr";
  options.output = dir / "out.png";
  options.shift_m = 0.25;
  return options;
}

TEST(AdaptTest, RunAdaptMatchesTheTrueViewAndResamplesSmallerDepth) {
  const TempDir temp("eyelevel_adapt_");
  const fs::path& dir = temp.path();
  const AnalyticRoom room;
  ImageF rgb, truth_rgb;
  DepthMap depth;
  room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), 256, 128, &rgb, nullptr, nullptr);
  room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), 128, 64, nullptr, &depth, nullptr);
  room.Render(Eigen::Vector3d(0.3, 1.65, 0.4), 256, 128, &truth_rgb, nullptr, nullptr);
  AdaptOptions options = WritePanoAndDepth(dir, rgb, depth);
  for (const AdaptMethod method : {AdaptMethod::kLdi, AdaptMethod::kParallax}) {
    for (const InpainterKind kind :
         {InpainterKind::kLearned, InpainterKind::kExemplar, InpainterKind::kDiffusion}) {
      if (method == AdaptMethod::kParallax && kind != InpainterKind::kLearned) continue;
      options.method = method;
      options.inpainter = kind;
      const AdaptReport report = RunAdapt(options);
      ASSERT_EQ(report.written.size(), 1u);
      const ImageF out = ReadColor(dir / "out.png").rgb;
      // Even with half-resolution depth, adapting beats the unshifted input clearly.
      EXPECT_GT(Psnr(out, truth_rgb), Psnr(rgb, truth_rgb) + 5.0)
          << (method == AdaptMethod::kLdi ? "ldi " : "parallax ") << InpainterKindName(kind);
    }
  }
}

TEST(AdaptTest, TiltedCaptureWithPhotoSpherePoseIsLevelledForTheShift) {
  const TempDir temp("eyelevel_adapt_level_");
  const fs::path& dir = temp.path();
  const AnalyticRoom room;
  ImageF rgb, truth;
  DepthMap depth;
  room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), 256, 128, &rgb, &depth, nullptr);
  room.Render(Eigen::Vector3d(0.3, 1.65, 0.4), 256, 128, &truth, nullptr, nullptr);
  // A camera pitched up 8 degrees and rolled -5: its image shows the level one rotated.
  const Eigen::Matrix3d to_camera = LevelFromCamera(8.0, -5.0).transpose();
  WriteColor(dir / "tilted.png", {RotateEquirect(rgb, to_camera), ColorEncoding::kSrgb});
  WriteDepth(dir / "depth.exr", RotateEquirectDepth(depth, to_camera));
  const ImageF tilted_truth = RotateEquirect(truth, to_camera);
  {
    std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open((dir / "tilted.png").string()));
    file->readMetadata();
    Exiv2::XmpData xmp = file->xmpData();
    xmp["Xmp.GPano.ProjectionType"] = "equirectangular";
    xmp["Xmp.GPano.PosePitchDegrees"] = "8";
    xmp["Xmp.GPano.PoseRollDegrees"] = "-5";
    file->setXmpData(xmp);
    file->writeMetadata();
  }
  AdaptOptions options;
  options.input = dir / "tilted.png";
  options.depth = dir / "depth.exr";
  options.output = dir / "out.png";
  options.method = AdaptMethod::kParallax;
  options.shift_m = 0.25;
  RunAdapt(options);
  const double levelled = Psnr(ReadColor(dir / "out.png").rgb, tilted_truth);
  options.level = false;
  RunAdapt(options);
  const double unlevelled = Psnr(ReadColor(dir / "out.png").rgb, tilted_truth);
  // The shift along the tilted camera's own axis is 1.4% of it off vertically and misplaces the
  // whole room; levelled, the result matches the tilted truth (up to two resamplings).
  EXPECT_GT(levelled, unlevelled + 3.0) << "levelled " << levelled << " unlevelled " << unlevelled;
  EXPECT_GT(levelled, Psnr(ReadColor(dir / "tilted.png").rgb, tilted_truth) + 5.0);
  // Without a pose and without estimated depth nothing is levelled.
  EXPECT_FALSE(FindLeveling(dir / "depth.exr", std::nullopt).has_value());
  // The output is in the capture's frame again, and says so: the input's pose, as Photo Sphere
  // XMP, with the shift and the method in EyeLevel's own properties.
  const std::optional<PanoPose> pose = ReadPanoPose(dir / "out.png");
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->projection_type, "equirectangular");
  EXPECT_EQ(pose->pitch_deg, 8.0);
  EXPECT_EQ(pose->roll_deg, -5.0);
  std::unique_ptr<Exiv2::Image> out(Exiv2::ImageFactory::open((dir / "out.png").string()));
  out->readMetadata();
  const Exiv2::XmpData& xmp = out->xmpData();
  const auto value = [&](const char* key) {
    const auto it = xmp.findKey(Exiv2::XmpKey(key));
    return it == xmp.end() ? std::string("(absent)") : it->toString();
  };
  EXPECT_EQ(value("Xmp.eyelevel.EyeShiftMeters"), "0.25");
  EXPECT_EQ(value("Xmp.eyelevel.Method"), "parallax");
  EXPECT_EQ(value("Xmp.GPano.FullPanoWidthPixels"), "256");
}

// Pixels of tile `index` (0-based, 2 columns) of an inspection sheet with tiles tile_w wide
// that are within 0.1 of `rgb` in every channel.
int CountTileColor(const ImageF& sheet, int index, int tile_w, const std::array<float, 3>& rgb) {
  const int tile_h = tile_w / 2, g = 4;
  const int x0 = g + (index % 2) * (tile_w + g), y0 = g + (index / 2) * (tile_h + g);
  int count = 0;
  for (int y = y0; y < y0 + tile_h; ++y) {
    for (int x = x0; x < x0 + tile_w; ++x) {
      const float* p = sheet.pixel(x, y);
      count += std::abs(p[0] - rgb[0]) < 0.1f && std::abs(p[1] - rgb[1]) < 0.1f &&
               std::abs(p[2] - rgb[2]) < 0.1f;
    }
  }
  return count;
}

TEST(AdaptTest, InspectionSheetShowsTheDepthEdgesAndTheHiddenLayer) {
  const TempDir temp("eyelevel_adapt_inspect_");
  const fs::path& dir = temp.path();
  const AnalyticRoom room;
  ImageF rgb;
  DepthMap depth;
  room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), 256, 128, &rgb, &depth, nullptr);
  AdaptOptions options = WritePanoAndDepth(dir, rgb, depth);
  options.inpainter = InpainterKind::kDiffusion;
  options.inspect_out = dir / "sheet.png";
  options.inspect_tile_width = 128;
  const AdaptReport report = RunAdapt(options);
  ASSERT_EQ(report.written.size(), 2u);
  EXPECT_EQ(report.written[1], options.inspect_out);
  const ImageF sheet = ReadColor(options.inspect_out).rgb;
  ASSERT_EQ(sheet.width(), 4 + 2 * (128 + 4));
  ASSERT_EQ(sheet.height(), 4 + 4 * (64 + 4));
  const std::array<float, 3> kGrey{32 / 255.0f, 32 / 255.0f, 32 / 255.0f};
  constexpr int kTilePixels = 128 * 64;
  // Tile 5 marks the room's depth edges in red; tile 4 (no boundary map) and tile 3 (no labels)
  // are left grey; tile 6 shows hidden samples, so it is not just the dimmed input.
  EXPECT_GT(CountTileColor(sheet, 4, 128, {1.0f, 0.1f, 0.1f}), 20);
  EXPECT_EQ(CountTileColor(sheet, 3, 128, kGrey), kTilePixels);
  EXPECT_EQ(CountTileColor(sheet, 2, 128, kGrey), kTilePixels);
  EXPECT_LT(CountTileColor(sheet, 1, 128, kGrey), kTilePixels / 10);
  int bright_hidden = 0;  // The dimmed input is at most 0.35; hidden samples are not dimmed.
  for (int y = 4 + 2 * 68; y < 4 + 2 * 68 + 64; ++y) {
    for (int x = 4 + 132; x < 4 + 132 + 128; ++x) bright_hidden += sheet.at(x, y, 1) > 0.45f;
  }
  EXPECT_GT(bright_hidden, 10);

  // Parallax has no edges or layers: tiles 5 and 6 stay grey.
  options.method = AdaptMethod::kParallax;
  RunAdapt(options);
  const ImageF parallax_sheet = ReadColor(options.inspect_out).rgb;
  EXPECT_EQ(CountTileColor(parallax_sheet, 4, 128, kGrey), kTilePixels);
  EXPECT_EQ(CountTileColor(parallax_sheet, 5, 128, kGrey), kTilePixels);
  EXPECT_EQ(CountTileColor(parallax_sheet, 4, 128, {1.0f, 0.1f, 0.1f}), 0);
}

TEST(AdaptTest, PanoramasTooSmallToRenderAreRefusedWithOrWithoutDepth) {
  const TempDir temp("eyelevel_adapt_small_");
  const fs::path& dir = temp.path();
  WriteColor(dir / "tiny.png", {ImageF(6, 3, 3, 0.5f), ColorEncoding::kSrgb});
  WriteDepth(dir / "tiny.exr", DepthMap(6, 3, 1, 2.0f));
  AdaptOptions options;
  options.input = dir / "tiny.png";
  options.output = dir / "out.png";
  options.shift_m = 0.1;
  options.method = AdaptMethod::kParallax;
  for (const bool with_depth : {true, false}) {
    options.depth = with_depth ? dir / "tiny.exr" : fs::path();
    try {
      RunAdapt(options);
      ADD_FAILURE() << "a 6x3 panorama was accepted, with_depth " << with_depth;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("too small (6x3; at least 8x4)"), std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(options.output));
  }
}

TEST(AdaptTest, OptionsAreChecked) {
  AdaptOptions options;
  options.input = "a.png";
  options.output = "b.png";
  options.depth = "d.exr";
  EXPECT_NO_THROW(options.Check());
  options.width = 300;
  options.height = 100;
  EXPECT_THROW(options.Check(), Error);
  options.width = options.height = 0;
  options.hole_mask_out = "m.jpg";
  EXPECT_THROW(options.Check(), Error);
  options.hole_mask_out.clear();
  options.depth.clear();  // Fine: the network estimates the depth.
  EXPECT_NO_THROW(options.Check());
  options.capture_height_m = -1.0;
  EXPECT_THROW(options.Check(), Error);
  options.capture_height_m.reset();
  options.depth = "d.exr";
  options.estimated_depth_out = "e.exr";  // Needs estimation.
  EXPECT_THROW(options.Check(), Error);
  options.estimated_depth_out.clear();
  options.labels_out = "l.png";  // No labels to write with a depth file and no --labels.
  EXPECT_THROW(options.Check(), Error);
  options.labels_out.clear();
  EXPECT_THROW(ParseAdaptMethod("nerf"), Error);
  EXPECT_EQ(ParseAdaptMethod("ldi"), AdaptMethod::kLdi);
  EXPECT_EQ(ParseAdaptMethod("parallax"), AdaptMethod::kParallax);
  // LDI-only options need the LDI method.
  options.depth = "d.exr";
  options.method = AdaptMethod::kParallax;
  options.ldi_out = "scene.ldi";
  EXPECT_THROW(options.Check(), Error);
  options.method = AdaptMethod::kLdi;
  EXPECT_NO_THROW(options.Check());
  // A boundary map goes with a depth file and the LDI.
  options.boundary = "b.png";
  EXPECT_NO_THROW(options.Check());
  options.method = AdaptMethod::kParallax;
  EXPECT_THROW(options.Check(), Error);
  options.method = AdaptMethod::kLdi;
  options.depth.clear();
  EXPECT_THROW(options.Check(), Error);
  options.depth = "d.exr";
  options.boundary.clear();
  // The inspection sheet is a PNG with tiles of an even width in 16..4096.
  options.inspect_out = "sheet.jpg";
  EXPECT_THROW(options.Check(), Error);
  options.inspect_out = "sheet.png";
  EXPECT_NO_THROW(options.Check());
  for (const int width : {0, 15, 17, 4098}) {
    options.inspect_tile_width = width;
    EXPECT_THROW(options.Check(), Error) << width;
  }
}

}  // namespace
}  // namespace eyelevel
