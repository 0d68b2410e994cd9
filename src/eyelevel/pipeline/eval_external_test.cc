#include "eyelevel/pipeline/eval_external.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "eyelevel/image/io.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

class EvalExternalTest : public ::testing::Test {
 protected:
  // A 4x2 single-channel 16-bit PNG holding `codes` (row-major).
  fs::path WriteCodes(const std::string& name, const std::vector<uint16_t>& codes) const {
    ImageU16 image(4, 2, 1);
    for (size_t i = 0; i < codes.size(); ++i) image.values()[i] = codes[i];
    WriteInstances(dir_ / name, image);
    return dir_ / name;
  }

  // An empty file standing in for an image (listing reads names only).
  void Touch(const std::string& name) const { std::ofstream(dir_ / name) << "x"; }

  TempDir temp_{"eyelevel_eval_external_"};
  const fs::path& dir_ = temp_.path();
};

// Expects `depth` to hold `metres` (NaN = invalid) pixel by pixel.
void ExpectDepth(const DepthMap& depth, const std::vector<double>& metres) {
  ASSERT_EQ(depth.num_pixels(), metres.size());
  for (size_t i = 0; i < metres.size(); ++i) {
    const float v = depth.values()[i];
    if (std::isnan(metres[i])) {
      EXPECT_TRUE(std::isnan(v)) << "pixel " << i << " is " << v << ", expected invalid";
    } else if (std::isinf(metres[i])) {
      EXPECT_EQ(v, metres[i]) << "pixel " << i;
    } else {
      EXPECT_NEAR(v, metres[i], 1e-6 * std::max(1.0, metres[i])) << "pixel " << i;
    }
  }
}

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

TEST_F(EvalExternalTest, ReadsEachSixteenBitConvention) {
  const std::vector<uint16_t> codes = {0, 1000, 2500, 4000, 512, 7597, 65534, 65535};
  const fs::path png = WriteCodes("d.png", codes);
  // Structured3D: millimetres, 0 invalid.
  const DepthFile mm = ReadDepthFile(png, DepthConvention::kMillimetres, "depth");
  EXPECT_TRUE(mm.integer);
  EXPECT_FALSE(mm.relative);
  ExpectDepth(mm.depth, {kNan, 1.0, 2.5, 4.0, 0.512, 7.597, 65.534, 65.535});
  // Stanford2D3D: 1/512 m, 0 and 65535 invalid.
  ExpectDepth(
      ReadDepthFile(png, DepthConvention::kStanford, "depth").depth,
      {kNan, 1000 / 512.0, 2500 / 512.0, 4000 / 512.0, 1.0, 7597 / 512.0, 65534 / 512.0, kNan});
  // Matterport3D: 1/4000 m, 0 invalid.
  ExpectDepth(ReadDepthFile(png, DepthConvention::kMatterport, "depth").depth,
              {kNan, 0.25, 0.625, 1.0, 0.128, 7597 / 4000.0, 65534 / 4000.0, 65535 / 4000.0});
  // Relative: the codes as they are, 0 invalid.
  const DepthFile relative = ReadDepthFile(png, DepthConvention::kRelative, "depth");
  EXPECT_TRUE(relative.relative);
  ExpectDepth(relative.depth, {kNan, 1000, 2500, 4000, 512, 7597, 65534, 65535});
}

TEST_F(EvalExternalTest, FloatFilesAreMetresWhateverTheIntegerConvention) {
  DepthMap depth(4, 2, 1);
  const std::vector<double> metres = {1.5, kNan, kInf, 0.0, 1e10, 2.0, 3.25, 100.0};
  for (size_t i = 0; i < metres.size(); ++i) depth.values()[i] = static_cast<float>(metres[i]);
  WriteDepth(dir_ / "d.exr", depth);
  const std::vector<double> expected = {1.5, kNan, kInf, kNan, 1e10, 2.0, 3.25, 100.0};
  for (const std::optional<DepthConvention> convention :
       {std::optional<DepthConvention>(), std::optional(DepthConvention::kMillimetres),
        std::optional(DepthConvention::kStanford), std::optional(DepthConvention::kMatterport)}) {
    const DepthFile file = ReadDepthFile(dir_ / "d.exr", convention, "depth");
    EXPECT_FALSE(file.integer);
    ExpectDepth(file.depth, expected);
  }
  // Relative float values are taken as they are too.
  const DepthFile relative = ReadDepthFile(dir_ / "d.exr", DepthConvention::kRelative, "depth");
  EXPECT_TRUE(relative.relative);
  ExpectDepth(relative.depth, expected);
}

TEST_F(EvalExternalTest, IntegerDepthWithoutUnitsAndEightBitFilesAreErrors) {
  const fs::path png = WriteCodes("d.png", {1, 2, 3, 4, 5, 6, 7, 8});
  const std::string message = ErrorMessage(
      [&] { ReadDepthFile(png, std::nullopt, "true depth map", "say mm or relative"); });
  EXPECT_NE(message.find(png.string()), std::string::npos) << message;
  EXPECT_NE(message.find("unknown units"), std::string::npos) << message;
  EXPECT_NE(message.find("say mm or relative"), std::string::npos) << message;
  WriteLabels(dir_ / "grey.png", LabelMap(4, 2, 1, 3));
  EXPECT_NE(ErrorMessage([&] {
              ReadDepthFile(dir_ / "grey.png", DepthConvention::kMillimetres, "depth");
            }).find("not a depth map"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([&] {
              ReadDepthFile(dir_ / "missing.png", DepthConvention::kMillimetres, "depth");
            }).find("missing.png"),
            std::string::npos);
}

TEST_F(EvalExternalTest, ParsesDepthEvalNames) {
  DepthEvalName n = ParseDepthEvalName("mp3d_render_rgb.png");
  EXPECT_EQ(n.kind, DepthEvalName::kRgb);
  EXPECT_EQ(n.name, "mp3d_render");
  n = ParseDepthEvalName("a_b_rgb.JPEG");
  EXPECT_EQ(n.kind, DepthEvalName::kRgb);
  EXPECT_EQ(n.name, "a_b");
  n = ParseDepthEvalName("mp3d_render_depth.exr");
  EXPECT_EQ(n.kind, DepthEvalName::kDepth);
  EXPECT_EQ(n.name, "mp3d_render");
  EXPECT_FALSE(n.suffix.has_value());
  const std::vector<std::pair<std::string, DepthConvention>> suffixes = {
      {"realsee_render_depth_relative.png", DepthConvention::kRelative},
      {"s3d_depth_mm.png", DepthConvention::kMillimetres},
      {"area_depth_stanford.tif", DepthConvention::kStanford},
      {"mp_depth_matterport.tiff", DepthConvention::kMatterport}};
  for (const auto& [file, convention] : suffixes) {
    n = ParseDepthEvalName(file);
    EXPECT_EQ(n.kind, DepthEvalName::kDepth) << file;
    ASSERT_TRUE(n.suffix.has_value()) << file;
    EXPECT_EQ(*n.suffix, convention) << file;
  }
  // The last "_depth" splits the name.
  n = ParseDepthEvalName("my_depth_scene_depth_mm.png");
  EXPECT_EQ(n.name, "my_depth_scene");
  EXPECT_EQ(n.suffix, DepthConvention::kMillimetres);
  // Other names are ignored.
  for (const char* other : {"SOURCES.md", "room.png", "room_rgb.tif", "room_depth.jpg",
                            ".room_depth.exr", "room_labels.png"}) {
    EXPECT_EQ(ParseDepthEvalName(other).kind, DepthEvalName::kOther) << other;
  }
  // Unknown suffixes and missing names are errors.
  for (const char* bad :
       {"room_depth_cm.png", "room_depth_m.png", "room_depthmap.png", "_depth.exr", "_rgb.png"}) {
    EXPECT_FALSE(ErrorMessage([&] { ParseDepthEvalName(bad); }).empty()) << bad;
  }
  const std::string message = ErrorMessage([&] { ParseDepthEvalName("room_depth_cm.png"); });
  EXPECT_NE(message.find("unknown depth unit suffix"), std::string::npos) << message;
  EXPECT_NE(message.find("matterport"), std::string::npos) << message;
}

TEST_F(EvalExternalTest, PairsColourAndDepthFiles) {
  for (const char* f : {"b_rgb.jpg", "b_depth_relative.png", "a_rgb.png", "a_depth.exr",
                        "SOURCES.md", "notes.txt"}) {
    Touch(f);
  }
  fs::create_directory(dir_ / "c_rgb.png");  // A folder is not a panorama.
  const std::vector<DepthPanoramaFiles> p = ListDepthPanoramas(dir_);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].name, "a");
  EXPECT_EQ(p[0].rgb, dir_ / "a_rgb.png");
  EXPECT_EQ(p[0].depth, dir_ / "a_depth.exr");
  EXPECT_FALSE(p[0].suffix.has_value());
  EXPECT_EQ(p[1].name, "b");
  EXPECT_EQ(p[1].depth, dir_ / "b_depth_relative.png");
  EXPECT_EQ(p[1].suffix, DepthConvention::kRelative);
}

TEST_F(EvalExternalTest, DepthFolderErrors) {
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_ / "missing"); }).find("does not exist"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_); }).find("no panorama"), std::string::npos);
  Touch("a_rgb.png");
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_); }).find("no depth map beside it"),
            std::string::npos);
  Touch("a_depth.exr");
  Touch("a_depth_mm.png");
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_); }).find("two depth maps"),
            std::string::npos);
  fs::remove(dir_ / "a_depth_mm.png");
  Touch("b_depth.exr");
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_); }).find("no colour panorama"),
            std::string::npos);
  fs::remove(dir_ / "b_depth.exr");
  Touch("b_depth_furlong.png");
  EXPECT_NE(ErrorMessage([&] { ListDepthPanoramas(dir_); }).find("b_depth_furlong.png"),
            std::string::npos);
}

TEST_F(EvalExternalTest, DepthEvalRefusesBadInputBeforeTheNetwork) {
  // Errors found from the files alone, before any weights are loaded (the weight file given does
  // not exist, so reaching the network would be another error).
  DepthEvalOptions options;
  options.folder = dir_ / "in";
  options.output = dir_ / "out";
  options.weights = dir_ / "no_such_weights.pt";
  fs::create_directory(options.folder);
  WriteColor(options.folder / "a_rgb.png", {ImageF(64, 32, 3, 0.5f), ColorEncoding::kSrgb});
  WriteDepth(options.folder / "a_depth.exr", DepthMap(64, 64, 1, 2.0f));
  EXPECT_NE(ErrorMessage([&] { RunDepthEval(options); }).find("different aspect ratios"),
            std::string::npos);
  fs::remove(options.folder / "a_depth.exr");
  ImageU16 codes(32, 16, 1, 1000);
  WriteInstances(options.folder / "a_depth.png", codes);
  const std::string units = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(units.find("a_depth.png"), std::string::npos) << units;
  EXPECT_NE(units.find("--units"), std::string::npos) << units;
  options.units = DepthConvention::kRelative;
  options.capture_heights_m = {{"b", 1.3}};
  EXPECT_NE(ErrorMessage([&] { RunDepthEval(options); }).find("no panorama b"), std::string::npos);
  options.capture_heights_m = {{"a", 1.3}};
  EXPECT_NE(ErrorMessage([&] { RunDepthEval(options); }).find("relative depth"), std::string::npos);
  options.capture_heights_m.clear();
  options.output = options.folder / "report";
  EXPECT_NE(ErrorMessage([&] { RunDepthEval(options); }).find("inside the input folder"),
            std::string::npos);
  options.output = dir_ / "out";
  options.max_depth_m = 0.0;
  EXPECT_NE(ErrorMessage([&] { RunDepthEval(options); }).find("--max-depth"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(EvalExternalTest, PairsTopAndBottomImages) {
  for (const char* f : {"room_top.png", "room_bottom.png", "hall_top.jpg", "hall_bottom.png",
                        "SOURCES.md", "room_ldi.png"}) {
    Touch(f);
  }
  const std::vector<ImagePairFiles> pairs = ListImagePairs(dir_);
  ASSERT_EQ(pairs.size(), 2u);
  EXPECT_EQ(pairs[0].name, "hall");
  EXPECT_EQ(pairs[0].top, dir_ / "hall_top.jpg");
  EXPECT_EQ(pairs[1].name, "room");
  EXPECT_EQ(pairs[1].bottom, dir_ / "room_bottom.png");
  Touch("lone_top.png");
  EXPECT_NE(ErrorMessage([&] { ListImagePairs(dir_); }).find("no lone_bottom image"),
            std::string::npos);
  fs::remove(dir_ / "lone_top.png");
  Touch("room_top.jpg");
  EXPECT_NE(ErrorMessage([&] { ListImagePairs(dir_); }).find("two top images"), std::string::npos);
  TempDir empty("eyelevel_eval_external_empty_");
  EXPECT_NE(ErrorMessage([&] { ListImagePairs(empty.path()); }).find("no two-height pair"),
            std::string::npos);
}

TEST_F(EvalExternalTest, PairsEvalRefusesSizeMismatchBeforeTheNetwork) {
  PairsEvalOptions options;
  options.folder = dir_ / "in";
  options.output = dir_ / "out";
  options.weights = dir_ / "no_such_weights.pt";
  fs::create_directory(options.folder);
  WriteColor(options.folder / "a_top.png", {ImageF(64, 32, 3, 0.5f), ColorEncoding::kSrgb});
  WriteColor(options.folder / "a_bottom.png", {ImageF(32, 16, 3, 0.5f), ColorEncoding::kSrgb});
  EXPECT_NE(ErrorMessage([&] { RunPairsEval(options); }).find("is 32x16"), std::string::npos);
  WriteColor(options.folder / "a_top.png", {ImageF(32, 32, 3, 0.5f), ColorEncoding::kSrgb});
  EXPECT_NE(ErrorMessage([&] { RunPairsEval(options); }).find("not 2:1"), std::string::npos);
  options.shift_m = 50.0;
  EXPECT_FALSE(ErrorMessage([&] { RunPairsEval(options); }).empty());
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// A textured image: every row differs from every other.
ImageF RandomImage(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  ImageF image(width, height, 3);
  for (float& v : image.values()) v = value(rng);
  return image;
}

TEST_F(EvalExternalTest, ShiftRowsRepeatsTheEdgeRows) {
  const ImageF image = RandomImage(8, 6, 1);
  const ImageF down = ShiftRows(image, 2);
  const ImageF up = ShiftRows(image, -2);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(down.at(x, y, c), image.at(x, std::max(0, y - 2), c)) << x << "," << y;
        EXPECT_EQ(up.at(x, y, c), image.at(x, std::min(5, y + 2), c)) << x << "," << y;
      }
    }
  }
  const ImageF same = ShiftRows(image, 0);
  EXPECT_EQ(same.values(), image.values());
}

TEST_F(EvalExternalTest, BestRowShiftFindsAKnownShiftExactly) {
  const ImageF image = RandomImage(64, 32, 2);
  for (const int rows : {-7, -1, 0, 3, 12}) {
    const ImageF reference = ShiftRows(image, rows);
    EXPECT_EQ(BestRowShift(image, reference, 15), rows);
  }
  // Beyond the search range the nearest candidate wins, never the true shift.
  const int found = BestRowShift(image, ShiftRows(image, 12), 5);
  EXPECT_LE(std::abs(found), 5);
  // A blurred, noisy reference still gives the shift.
  ImageF noisy = ShiftRows(image, -4);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  for (float& v : noisy.values()) v += noise(rng);
  EXPECT_EQ(BestRowShift(image, noisy, 40), -4);
}

TEST_F(EvalExternalTest, BestRowShiftWithARangeBeyondTheImageFindsTheShift) {
  // Shifts of H - 1 rows or more all give the same image: a range far beyond the image is
  // searched as H - 1 and still finds the true shift (its cost is in the bench, not here).
  const ImageF image = RandomImage(16, 8, 4);
  EXPECT_EQ(BestRowShift(image, ShiftRows(image, 7), 10'000'000), 7);
  EXPECT_EQ(BestRowShift(image, ShiftRows(image, -3), 10'000'000), -3);
}

// An `eval depth` folder in dir/in holding a_rgb.png (64x32) and the depth file `depth_name`
// written by `write`; the options point at a weight file that does not exist, so any error
// found after the inputs would be about the weights.
DepthEvalOptions DepthFolder(const fs::path& dir, const std::string& depth_name,
                             const std::function<void(const fs::path&)>& write) {
  DepthEvalOptions options;
  options.folder = dir / "in";
  options.output = dir / "out";
  options.weights = dir / "no_such_weights.pt";
  fs::create_directories(options.folder);
  WriteColor(options.folder / "a_rgb.png", {RandomImage(64, 32, 5), ColorEncoding::kSrgb});
  write(options.folder / depth_name);
  return options;
}

TEST_F(EvalExternalTest, DepthEvalRefusesTruthWithoutValidPixelsBeforeTheNetwork) {
  for (const float value : {0.0f, -2.0f, std::numeric_limits<float>::quiet_NaN(),
                            std::numeric_limits<float>::infinity(), 1e10f}) {
    fs::remove_all(dir_ / "in");
    const DepthEvalOptions options = DepthFolder(
        dir_, "a_depth.exr", [&](const fs::path& p) { WriteDepth(p, DepthMap(64, 32, 1, value)); });
    const std::string message = ErrorMessage([&] { RunDepthEval(options); });
    EXPECT_NE(message.find("no pixel of the true depth is valid"), std::string::npos)
        << value << ": " << message;
    EXPECT_NE(message.find("a_depth.exr"), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(options.output)) << value;
  }
  // 16-bit codes that the units make invalid: 0 in millimetres, 65535 in Stanford units.
  fs::remove_all(dir_ / "in");
  DepthEvalOptions options = DepthFolder(
      dir_, "a_depth_mm.png", [](const fs::path& p) { WriteInstances(p, ImageU16(64, 32, 1, 0)); });
  std::string message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("read as mm units"), std::string::npos) << message;
  fs::remove_all(dir_ / "in");
  options = DepthFolder(dir_, "a_depth.png",
                        [](const fs::path& p) { WriteInstances(p, ImageU16(64, 32, 1, 65535)); });
  options.units = DepthConvention::kStanford;
  message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("read as stanford units"), std::string::npos) << message;
  // Valid relative depth far above --max-depth is fine (the limit is for metric depth): the
  // error is then the missing weights.
  fs::remove_all(dir_ / "in");
  options = DepthFolder(dir_, "a_depth_relative.png",
                        [](const fs::path& p) { WriteInstances(p, ImageU16(64, 32, 1, 60000)); });
  options.max_depth_m = 10.0;
  message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("no_such_weights.pt"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(options.output));
}

TEST_F(EvalExternalTest, DepthEvalDecodesTheColourPanoramaBeforeTheNetwork) {
  DepthEvalOptions options = DepthFolder(
      dir_, "a_depth.exr", [](const fs::path& p) { WriteDepth(p, DepthMap(64, 32, 1, 2.0f)); });
  // The header is intact, the pixel data cut short.
  const fs::path rgb = options.folder / "a_rgb.png";
  fs::resize_file(rgb, fs::file_size(rgb) / 2);
  const std::string message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("a_rgb.png"), std::string::npos) << message;
  EXPECT_NE(message.find("cannot read colour panorama"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(options.output));
}

TEST_F(EvalExternalTest, DepthEvalRefusesACameraHeightThatAppliesToNoPanorama) {
  DepthEvalOptions options = DepthFolder(dir_, "a_depth_relative.png", [](const fs::path& p) {
    WriteInstances(p, ImageU16(64, 32, 1, 500));
  });
  options.capture_height_m = 1.4;
  std::string message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("--capture-height-m 1.4"), std::string::npos) << message;
  EXPECT_NE(message.find("relative depth"), std::string::npos) << message;
  // A metric panorama with its own NAME=H leaves H unused too.
  fs::remove_all(dir_ / "in");
  options = DepthFolder(dir_, "a_depth.exr",
                        [](const fs::path& p) { WriteDepth(p, DepthMap(64, 32, 1, 2.0f)); });
  options.capture_height_m = 1.4;
  options.capture_heights_m = {{"a", 1.3}};
  message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("applies to none"), std::string::npos) << message;
  // With a metric panorama it applies to, the next error is the missing weights.
  options.capture_heights_m.clear();
  message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("no_such_weights.pt"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(options.output));
}

TEST_F(EvalExternalTest, FailedDepthEvalRemovesTheReportFilesItWrote) {
  // Two panoramas of a room; the report folder exists and holds a symbolic link to a missing
  // file where b's estimate goes, so writing it fails after a's estimate is written.
  const AnalyticRoom room;
  ImageF rgb;
  DepthMap depth;
  room.Render(Eigen::Vector3d(0.3, 1.4, 0.4), 64, 32, &rgb, &depth, nullptr);
  const fs::path in = dir_ / "in", out = dir_ / "out";
  fs::create_directories(in);
  fs::create_directories(out);
  for (const char* name : {"a", "b"}) {
    WriteColor(in / (std::string(name) + "_rgb.png"), {rgb, ColorEncoding::kSrgb});
    WriteDepth(in / (std::string(name) + "_depth.exr"), depth);
  }
  fs::create_symlink(dir_ / "missing" / "b.exr", out / "b_est_depth.exr");
  DepthEvalOptions options;
  options.folder = in;
  options.output = out;
  const std::string message = ErrorMessage([&] { RunDepthEval(options); });
  EXPECT_NE(message.find("b_est_depth.exr"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(out / "a_est_depth.exr"));
  EXPECT_FALSE(fs::exists(out / "report.md"));
  // What was there before stays.
  EXPECT_TRUE(fs::is_symlink(out / "b_est_depth.exr"));
  EXPECT_TRUE(fs::is_directory(out));
}

// A pair folder dir/in with a_top.png and a_bottom.png of `width` x `height`.
PairsEvalOptions PairFolder(const fs::path& dir, int width, int height) {
  PairsEvalOptions options;
  options.folder = dir / "in";
  options.output = dir / "out";
  fs::create_directories(options.folder);
  for (const char* name : {"a_top.png", "a_bottom.png"}) {
    WriteColor(options.folder / name, {RandomImage(width, height, 6), ColorEncoding::kSrgb});
  }
  return options;
}

TEST_F(EvalExternalTest, PairsEvalChecksPixelsAndWeightsBeforeCreatingTheReport) {
  PairsEvalOptions options = PairFolder(dir_, 64, 32);
  // Weights that do not exist (or are not weights) are found before the report folder is made.
  options.weights = dir_ / "no_such_weights.pt";
  std::string message = ErrorMessage([&] { RunPairsEval(options); });
  EXPECT_NE(message.find("no_such_weights.pt"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(options.output));
  options.weights = options.folder / "a_top.png";
  EXPECT_FALSE(ErrorMessage([&] { RunPairsEval(options); }).empty());
  EXPECT_FALSE(fs::exists(options.output));
  // A bottom (or top) image cut short is found from its pixels, not only its header.
  options.weights.clear();
  for (const char* name : {"a_bottom.png", "a_top.png"}) {
    fs::remove_all(options.folder);
    options = PairFolder(dir_, 64, 32);
    const fs::path cut = options.folder / name;
    fs::resize_file(cut, fs::file_size(cut) / 2);
    message = ErrorMessage([&] { RunPairsEval(options); });
    EXPECT_NE(message.find(name), std::string::npos) << message;
    EXPECT_NE(message.find(std::string("cannot read ") +
                           (name == std::string("a_top.png") ? "top" : "bottom") + " image"),
              std::string::npos)
        << message;
    EXPECT_FALSE(fs::exists(options.output)) << name;
  }
}

TEST_F(EvalExternalTest, PairsEvalRefusesPanoramasTooSmallToAdapt) {
  PairsEvalOptions options = PairFolder(dir_, 6, 3);
  options.weights = dir_ / "no_such_weights.pt";
  const std::string message = ErrorMessage([&] { RunPairsEval(options); });
  EXPECT_NE(message.find("is 6x3, too small"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(options.output));
  // 8x4 passes the size checks: the next error is the missing weights.
  fs::remove_all(options.folder);
  options = PairFolder(dir_, 8, 4);
  options.weights = dir_ / "no_such_weights.pt";
  EXPECT_NE(ErrorMessage([&] { RunPairsEval(options); }).find("no_such_weights.pt"),
            std::string::npos);
}

TEST_F(EvalExternalTest, OptionChecks) {
  DepthEvalOptions depth;
  depth.folder = dir_;
  depth.output = dir_ / "out";
  EXPECT_NO_THROW(depth.Check());
  depth.capture_height_m = -1.0;
  EXPECT_NE(ErrorMessage([&] { depth.Check(); }).find("--capture-height-m"), std::string::npos);
  depth.capture_height_m.reset();
  depth.capture_heights_m = {{"a", std::nan("")}};
  EXPECT_NE(ErrorMessage([&] { depth.Check(); }).find("--capture-height-m a"), std::string::npos);
  depth.capture_heights_m.clear();
  // --max-depth: the value is in the message (the command line leaves the check to Check()).
  for (const double bad : {0.0, -1.0, kNan, kInf}) {
    depth.max_depth_m = bad;
    const std::string message = ErrorMessage([&] { depth.Check(); });
    EXPECT_NE(message.find("--max-depth must be a positive number of metres, got "),
              std::string::npos)
        << message;
  }
  depth.max_depth_m = 0.0;
  EXPECT_NE(ErrorMessage([&] { depth.Check(); }).find("got 0"), std::string::npos);
  PairsEvalOptions pairs;
  pairs.folder = dir_;
  pairs.output = dir_ / "out";
  EXPECT_NO_THROW(pairs.Check());
  pairs.max_row_shift = -1;
  EXPECT_NE(ErrorMessage([&] { pairs.Check(); }).find("--max-row-shift"), std::string::npos);
  pairs.max_row_shift = 40;
  for (const double bad : {0.0, -1.0, kNan, kInf}) {
    pairs.capture_height_m = bad;
    EXPECT_NE(ErrorMessage([&] { pairs.Check(); }).find("--capture-height-m"), std::string::npos);
  }
  EXPECT_EQ(ParseDepthConvention("matterport"), DepthConvention::kMatterport);
  EXPECT_FALSE(ParseDepthConvention("furlong").has_value());
  for (const DepthConvention c :
       {DepthConvention::kMetres, DepthConvention::kMillimetres, DepthConvention::kStanford,
        DepthConvention::kMatterport, DepthConvention::kRelative}) {
    EXPECT_EQ(ParseDepthConvention(DepthConventionName(c)), c);
  }
}

}  // namespace
}  // namespace eyelevel
