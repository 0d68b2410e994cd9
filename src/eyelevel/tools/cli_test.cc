// End-to-end tests of the `eyelevel` binary: every bad input gets one clear line and a non-zero
// exit, good input writes every output, and no partial or temporary file is ever left behind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/tools/cli_test_support.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

TEST_F(CliTest, AdaptWritesEveryOutput) {
  const RunResult r =
      RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                  " --capture-height-m 1.4 --eye-height-m 1.65 -o " + Path("out.png") +
                  " --hole-mask-out " + Path("holes.png") + " --depth-out " +
                  Path("out_depth.exr") + " --perspective 30,-10,90,64x48");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const ColorImage out = ReadColor(Path("out.png"));
  EXPECT_EQ(out.rgb.width(), 128);
  EXPECT_EQ(ReadMask(Path("holes.png")).width(), 128);
  const DepthMap new_depth = ReadDepth(Path("out_depth.exr"));
  // The eye moved 0.25 m up: straight down, the floor is 1.65 m away.
  EXPECT_NEAR(new_depth.at(0, 63), 1.65, 0.01);
  const ColorImage view = ReadColor(Path("out_yaw30_pitch-10_hfov90.png"));
  EXPECT_EQ(view.rgb.width(), 64);
  EXPECT_EQ(view.rgb.height(), 48);
  EXPECT_EQ(ExtraFiles().size(), 4u);  // No temporary file left.
}

TEST_F(CliTest, SizeOptionSetsTheOutputSize) {
  const RunResult r = RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                                  " --shift-m -0.1 --size 64x32 -o " + Path("small.jpg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadColor(Path("small.jpg")).rgb.width(), 64);
}

TEST_F(CliTest, MissingInputFile) {
  ExpectAdaptError(
      Path("nope.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "nope.png: input panorama does not exist");
}

TEST_F(CliTest, MissingDepthFile) {
  ExpectAdaptError(
      Path("pano.png") + " --depth " + Path("nope.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "nope.exr: depth map does not exist");
}

TEST_F(CliTest, UnreadableInputFile) {
  {
    std::ofstream garbage(Path("broken.png"), std::ios::binary);
    garbage << "this is not a PNG file at all";
  }
  fixtures_.insert("broken.png");
  ExpectAdaptError(
      Path("broken.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "broken.png: cannot read");
}

TEST_F(CliTest, PanoramaNotTwoToOne) {
  WriteColor(Path("wide.png"), {ImageF(100, 30, 3, 0.5f), ColorEncoding::kSrgb});
  fixtures_.insert("wide.png");
  ExpectAdaptError(
      Path("wide.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "not 2:1");
}

TEST_F(CliTest, DepthOfAnotherAspect) {
  WriteDepth(Path("square.exr"), DepthMap(64, 64, 1, 2.0f));
  fixtures_.insert("square.exr");
  ExpectAdaptError(
      Path("pano.png") + " --depth " + Path("square.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "aspect ratios differ");
}

TEST_F(CliTest, DepthOfAnotherSizeIsResampledWithANote) {
  WriteDepth(Path("half.exr"), DepthMap(64, 32, 1, 2.0f));
  const RunResult r = RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("half.exr") +
                                  " --shift-m 0.1 -o " + Path("out.png"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("resampled"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(Path("out.png")));
}

TEST_F(CliTest, AllInvalidDepth) {
  WriteDepth(Path("nan.exr"), DepthMap(128, 64, 1, std::numeric_limits<float>::quiet_NaN()));
  fixtures_.insert("nan.exr");
  ExpectAdaptError(
      Path("pano.png") + " --depth " + Path("nan.exr") + " --shift-m 0.1 -o " + Path("out.png"),
      "no valid pixel");
}

TEST_F(CliTest, ShiftBeyondTheFloorWarns) {
  const RunResult r = RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                                  " --shift-m -1.6 -o " + Path("out.png"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nearest surface below"), std::string::npos) << r.output;
  const RunResult fine = RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                                     " --shift-m -1.2 -o " + Path("out.png"));
  EXPECT_EQ(fine.output.find("warning"), std::string::npos) << fine.output;
}

TEST_F(CliTest, OutputFolderMissing) {
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " +
                       Path("no/such/folder/out.png"),
                   "does not exist");
}

TEST_F(CliTest, OutputEqualsInput) {
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " +
                       (dir_ / "." / "pano.png").string(),
                   "same file as input");
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " +
                       Path("out.png") + " --depth-out " + Path("depth.exr"),
                   "same file as input");
}

TEST_F(CliTest, ShiftMissingOrGivenTwice) {
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " -o " + Path("out.png"),
                   "eye shift is missing");
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") +
                       " --capture-height-m 1.4 -o " + Path("out.png"),
                   "eye shift is missing");
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") +
                       " --shift-m 0.1 --capture-height-m 1.4 --eye-height-m 1.6 -o " +
                       Path("out.png"),
                   "not both");
}

TEST_F(CliTest, BadPerspectiveAndSize) {
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " +
                       Path("out.png") + " --perspective 30,0,200,64x48",
                   "hfov");
  ExpectAdaptError(Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " +
                       Path("out.png") + " --size 100x100",
                   "not 2:1");
  ExpectAdaptError(
      Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("out.gif"),
      "must end in");
}

TEST_F(CliTest, StereoWritesBothEyesAndRefusesWhatItCannotDo) {
  const RunResult r = RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                                  " --shift-m 0.2 --stereo side-by-side --ipd-mm 70 -o " +
                                  Path("sbs.png") + " --hole-mask-out " + Path("sbs_holes.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(ReadColor(Path("sbs.png")).rgb.width(), 256);
  EXPECT_EQ(ReadMask(Path("sbs_holes.png")).width(), 256);
  fs::remove(Path("sbs.png"));
  fs::remove(Path("sbs_holes.png"));
  const std::string base =
      Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.2 -o " + Path("s.png");
  ExpectAdaptError(base + " --stereo top-bottom --method parallax", "--stereo needs --method ldi");
  ExpectAdaptError(base + " --stereo top-bottom --ipd-mm 0.5", "--ipd-mm must be in 1..500");
  ExpectAdaptError(base + " --stereo top-bottom --perspective 0,0,90,64x48", "--perspective");
  // Usage errors: an unknown layout, and an eye separation without stereo.
  EXPECT_EQ(RunEyelevel("adapt " + base + " --stereo anaglyph").exit_code, 2);
  EXPECT_EQ(RunEyelevel("adapt " + base + " --ipd-mm 60").exit_code, 2);
  EXPECT_TRUE(ExtraFiles().empty());
}

TEST_F(CliTest, CompareReportsMetricsAsJson) {
  ASSERT_EQ(RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --shift-m 0.0 -o " + Path("same.png"))
                .exit_code,
            0);
  const RunResult r =
      RunEyelevel("compare " + Path("same.png") + " " + Path("pano.png") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto json = nlohmann::json::parse(r.output);
  ASSERT_TRUE(json["psnr_db"].is_number() || json["identical"].get<bool>());
  if (json["psnr_db"].is_number()) {
    EXPECT_GT(json["psnr_db"].get<double>(), 45.0);
  }
  EXPECT_GT(json["ssim"].get<double>(), 0.99);
  EXPECT_TRUE(json["ws_psnr_db"].is_number() || json["identical"].get<bool>());
  EXPECT_EQ(json["pixels"].get<int>(), 128 * 64);
}

TEST_F(CliTest, CompareRejectsDifferentSizes) {
  WriteColor(Path("small.png"), {ImageF(64, 32, 3, 0.5f), ColorEncoding::kSrgb});
  const RunResult r = RunEyelevel("compare " + Path("small.png") + " " + Path("pano.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("is 64x32 but"), std::string::npos) << r.output;
  EXPECT_EQ(CountLines(r.output), 1) << r.output;
}

TEST_F(CliTest, HelpDocumentsEveryOption) {
  const RunResult r = RunEyelevel("adapt --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* option : {"--output",
                             "--shift-m",
                             "--capture-height-m",
                             "--eye-height-m",
                             "--depth",
                             "--depth-units",
                             "--depth-scale",
                             "--method",
                             "--max-depth-slope",
                             "--size",
                             "--hole-mask-out",
                             "--depth-out",
                             "--perspective",
                             "--jpeg-quality",
                             "--inpaint",
                             "--labels",
                             "--models",
                             "--ldi-out",
                             "--max-shift-m",
                             "--edge-disparity-jump",
                             "--min-edge-px",
                             "--labels-out",
                             "--estimated-depth-out",
                             "--export-glb",
                             "--stereo",
                             "--ipd-mm"}) {
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
  }
  const RunResult top = RunEyelevel("--help");
  EXPECT_NE(top.output.find("adapt"), std::string::npos);
  EXPECT_NE(top.output.find("compare"), std::string::npos);
  EXPECT_NE(top.output.find("estimate"), std::string::npos);
  EXPECT_NE(top.output.find("export"), std::string::npos);
  EXPECT_NE(top.output.find("serve"), std::string::npos);
  const RunResult exp = RunEyelevel("export --help");
  for (const char* option :
       {"--output", "--capture-height-m", "--simplify-deg", "--max-block-deg", "--sky-radius-m"}) {
    EXPECT_NE(exp.output.find(option), std::string::npos) << option;
  }
}

TEST_F(CliTest, ReducedBenchSetSynthesizesAndEvaluates) {
  // The fixed evaluation set, one scene per family at a small size, scored end to end.
  const RunResult synth =
      RunEyelevel("synth --preset bench --count 1 --size 256x128 -o " + Path("bench"));
  ASSERT_EQ(synth.exit_code, 0) << synth.output;
  const RunResult eval = RunEyelevel(
      "eval " + Path("bench") +
      " --shift-m -0.25,0.25 --methods identity,parallax,ldi-diffusion -o " + Path("report"));
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  std::ifstream md(Path("report") + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("made by eyelevel-synth 3"), std::string::npos) << text;
  for (const char* family : {"home", "hall", "yard"}) {
    EXPECT_NE(text.find(std::string("| ") + family + " | parallax |"), std::string::npos) << text;
    EXPECT_NE(text.find(std::string("| ") + family + " | ldi-diffusion |"), std::string::npos);
  }
  // The same with the network's depth, scaled by the floor, reporting depth metrics.
  const RunResult estimated = RunEyelevel(
      "eval " + Path("bench") +
      " --shift-m 0.25 --methods identity,parallax --depth estimated --floor-scale -o " +
      Path("r2"));
  ASSERT_EQ(estimated.exit_code, 0) << estimated.output;
  std::ifstream md2(Path("r2") + "/report.md");
  const std::string text2((std::istreambuf_iterator<char>(md2)), {});
  EXPECT_NE(text2.find("Estimated depth against the truth"), std::string::npos) << text2;
  EXPECT_NE(text2.find("Floor-fit scale error"), std::string::npos) << text2;
  EXPECT_NE(text2.find("median signed error"), std::string::npos) << text2;
  for (const char* family : {"home", "hall", "yard"}) {
    EXPECT_NE(text2.find(std::string("| ") + family + " | 0."), std::string::npos) << family;
  }
  // One signed camera-height ratio per scene whose floor was fitted, each a positive number.
  std::ifstream json2(Path("r2") + "/report.json");
  const nlohmann::json report2 = nlohmann::json::parse(json2);
  const auto& ratios = report2.at("network_height_ratios");
  EXPECT_EQ(ratios.size() + report2.at("floor_failures").get<size_t>(), 3u);  // 3 families.
  for (const auto& r : ratios) EXPECT_GT(r.get<double>(), 0.0);
  const RunResult bad = RunEyelevel("eval " + Path("bench") + " --depth network -o " + Path("r3"));
  EXPECT_NE(bad.exit_code, 0);
  const RunResult bad_scale =
      RunEyelevel("eval " + Path("bench") + " --floor-scale -o " + Path("r3"));
  EXPECT_NE(bad_scale.exit_code, 0);
  EXPECT_NE(bad_scale.output.find("--depth estimated"), std::string::npos) << bad_scale.output;
}

const std::string kSynthRoom =
    (fs::path(EYELEVEL_SOURCE_DIR) / "examples" / "synth_room" / "rgb.png").string();

TEST_F(CliTest, EstimateWritesDepthAndLabelsOfTheInputSize) {
  const RunResult r = RunEyelevel("estimate " + kSynthRoom + " -o " + Path("d.exr") +
                                  " --labels-out " + Path("l.png") + " --capture-height-m 1.3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("floor fit"), std::string::npos) << r.output;
  const DepthMap depth = ReadDepth(Path("d.exr"));
  const LabelMap labels = ReadLabels(Path("l.png"));
  EXPECT_EQ(depth.width(), 512);
  EXPECT_EQ(depth.height(), 256);
  EXPECT_EQ(labels.width(), 512);
  size_t floor = 0;
  for (uint8_t l : labels.values()) floor += l == 1;
  EXPECT_GT(floor, labels.num_pixels() / 10) << "a room's lower part is floor";
}

TEST_F(CliTest, EstimateBadInputs) {
  const RunResult not_exr = RunEyelevel("estimate " + kSynthRoom + " -o " + Path("d.png"));
  EXPECT_NE(not_exr.exit_code, 0);
  EXPECT_NE(not_exr.output.find(".exr"), std::string::npos) << not_exr.output;
  WriteColor(Path("square.png"), {ImageF(32, 32, 3, 0.5f), ColorEncoding::kSrgb});
  const RunResult square = RunEyelevel("estimate " + Path("square.png") + " -o " + Path("d.exr"));
  EXPECT_NE(square.exit_code, 0);
  EXPECT_NE(square.output.find("not 2:1"), std::string::npos) << square.output;
  const RunResult missing = RunEyelevel("estimate " + Path("nope.png") + " -o " + Path("d.exr"));
  EXPECT_NE(missing.output.find("nope.png"), std::string::npos) << missing.output;
  const RunResult weights = RunEyelevel("estimate " + kSynthRoom + " -o " + Path("d.exr") +
                                        " --weights " + Path("pano.png"));
  EXPECT_NE(weights.exit_code, 0);
  EXPECT_NE(weights.output.find("pano.png"), std::string::npos) << weights.output;
  EXPECT_FALSE(fs::exists(Path("d.exr")));
}

TEST_F(CliTest, AdaptWithoutDepthEstimatesIt) {
  const RunResult r = RunEyelevel("adapt " + kSynthRoom +
                                  " --capture-height-m 1.3 --eye-height-m "
                                  "1.55 --labels-out " +
                                  Path("l.png") + " --estimated-depth-out " + Path("d.exr") +
                                  " -o " + Path("out.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("estimated by the network, scaled"), std::string::npos) << r.output;
  for (const char* f : {"out.png", "l.png", "d.exr"}) EXPECT_TRUE(fs::exists(Path(f))) << f;
  const RunResult help = RunEyelevel("estimate --help");
  for (const char* option :
       {"--output", "--labels-out", "--capture-height-m", "--models", "--weights"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option;
  }
}

TEST_F(CliTest, LdiBuildOnceRenderMany) {
  // Built with the fast inpainter; the learned one is covered by the adapt tests.
  const RunResult build =
      RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                  " --inpaint diffusion --capture-height-m 1.4 -o " + Path("scene.ldi"));
  ASSERT_EQ(build.exit_code, 0) << build.output;
  EXPECT_TRUE(fs::is_regular_file(Path("scene.ldi") + "/manifest.json"));
  EXPECT_TRUE(fs::is_regular_file(Path("scene.ldi") + "/layer0_links.png"));

  const RunResult one = RunEyelevel("ldi render " + Path("scene.ldi") + " --eye-height-m 1.65 -o " +
                                    Path("up.png") + " --perspective 0,-20,90,64x48");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  const ColorImage up = ReadColor(Path("up.png"));
  EXPECT_EQ(up.rgb.width(), 128);
  EXPECT_TRUE(fs::is_regular_file(Path("up_yaw0_pitch-20_hfov90.png")));

  const RunResult sweep = RunEyelevel("ldi render " + Path("scene.ldi") +
                                      " --sweep 1.41:1.45:0.01 -o " + Path("views"));
  ASSERT_EQ(sweep.exit_code, 0) << sweep.output;
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(Path("views"))) names.insert(e.path().filename());
  EXPECT_EQ(names, (std::set<std::string>{"eye_1410mm.png", "eye_1420mm.png", "eye_1430mm.png",
                                          "eye_1440mm.png", "eye_1450mm.png"}));
  // The same height twice gives the same image; another height a different one.
  const ColorImage a = ReadColor(Path("views") + "/eye_1410mm.png");
  const ColorImage b = ReadColor(Path("views") + "/eye_1450mm.png");
  ASSERT_EQ(
      RunEyelevel("ldi render " + Path("scene.ldi") + " --shift-m 0.05 -o " + Path("again.png"))
          .exit_code,
      0);
  const ColorImage again = ReadColor(Path("again.png"));
  EXPECT_EQ(again.rgb.values(), b.rgb.values());
  EXPECT_NE(a.rgb.values(), b.rgb.values());
}

TEST_F(CliTest, LdiBadInputs) {
  const RunResult missing =
      RunEyelevel("ldi render " + Path("nothing.ldi") + " --shift-m 0.1 -o " + Path("x.png"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("not an LDI folder"), std::string::npos) << missing.output;
  EXPECT_EQ(CountLines(missing.output), 1) << missing.output;
  ASSERT_EQ(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --inpaint diffusion -o " + Path("s.ldi"))
                .exit_code,
            0);
  const RunResult no_height =
      RunEyelevel("ldi render " + Path("s.ldi") + " --eye-height-m 1.6 -o " + Path("x.png"));
  EXPECT_NE(no_height.exit_code, 0);
  EXPECT_NE(no_height.output.find("capture height is unknown"), std::string::npos)
      << no_height.output;
  const RunResult bad_inpaint =
      RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                  " --inpaint magic -o " + Path("t.ldi"));
  EXPECT_NE(bad_inpaint.exit_code, 0);
  EXPECT_NE(bad_inpaint.output.find("learned"), std::string::npos) << bad_inpaint.output;
  EXPECT_FALSE(fs::exists(Path("t.ldi")));
  const RunResult bad_sweep =
      RunEyelevel("ldi render " + Path("s.ldi") + " --sweep 1.9:1.4:0.01 -o " + Path("v"));
  EXPECT_NE(bad_sweep.exit_code, 0);
  EXPECT_NE(bad_sweep.output.find("FIRST <= LAST"), std::string::npos) << bad_sweep.output;
}

TEST_F(CliTest, ExportWritesAGlbAndAManifestForTheViewer) {
  ASSERT_EQ(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --inpaint diffusion --capture-height-m 1.4 -o " + Path("scene.ldi"))
                .exit_code,
            0);
  const RunResult r = RunEyelevel("export " + Path("scene.ldi") + " -o " + Path("scene.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("triangles"), std::string::npos) << r.output;
  // A glTF binary: the "glTF" magic, version 2, and the total length in its 12-byte header.
  std::ifstream glb(Path("scene.glb"), std::ios::binary);
  std::array<uint32_t, 3> header{};
  glb.read(reinterpret_cast<char*>(header.data()), sizeof(header));
  EXPECT_EQ(header[0], 0x46546C67u);
  EXPECT_EQ(header[1], 2u);
  EXPECT_EQ(header[2], fs::file_size(Path("scene.glb")));
  std::ifstream in(Path("scene.json"));
  const nlohmann::json manifest = nlohmann::json::parse(in);
  EXPECT_EQ(manifest.at("format"), "eyelevel-scene");
  EXPECT_DOUBLE_EQ(manifest.at("capture_height_m").get<double>(), 1.4);
  EXPECT_EQ(manifest.at("glb"), "scene.glb");
  EXPECT_GT(manifest.at("triangles").get<int64_t>(), 1000);

  // The same scene straight from adapt.
  const RunResult adapt =
      RunEyelevel("adapt " + Path("pano.png") + " --depth " + Path("depth.exr") +
                  " --inpaint diffusion " + "--capture-height-m 1.4 --eye-height-m 1.6 -o " +
                  Path("out.png") + " --export-glb " + Path("adapted.glb"));
  ASSERT_EQ(adapt.exit_code, 0) << adapt.output;
  EXPECT_TRUE(fs::is_regular_file(Path("adapted.glb")));
  EXPECT_TRUE(fs::is_regular_file(Path("adapted.json")));
}

TEST_F(CliTest, ExportBadInputs) {
  ExpectAdaptError("--depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("o.png") +
                       " --export-glb " + Path("o.glb") + " " + Path("pano.png"),
                   "--export-glb needs --capture-height-m");
  ExpectAdaptError("--depth " + Path("depth.exr") + " --capture-height-m 1.4 --shift-m 0.1 -o " +
                       Path("o.png") + " --export-glb " + Path("missing/o.glb") + " " +
                       Path("pano.png"),
                   "does not exist");
  const RunResult missing = RunEyelevel("export " + Path("nothing.ldi") + " -o " + Path("x.glb"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("nothing.ldi"), std::string::npos) << missing.output;
  ASSERT_EQ(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --inpaint diffusion -o " + Path("s.ldi"))
                .exit_code,
            0);
  const RunResult no_height = RunEyelevel("export " + Path("s.ldi") + " -o " + Path("x.glb"));
  EXPECT_NE(no_height.exit_code, 0);
  EXPECT_NE(no_height.output.find("--capture-height-m"), std::string::npos) << no_height.output;
  EXPECT_EQ(CountLines(no_height.output), 1) << no_height.output;
  const RunResult bad_ext =
      RunEyelevel("export " + Path("s.ldi") + " --capture-height-m 1.4 -o " + Path("x.gltf"));
  EXPECT_NE(bad_ext.exit_code, 0);
  EXPECT_NE(bad_ext.output.find(".glb"), std::string::npos) << bad_ext.output;
  EXPECT_FALSE(fs::exists(Path("x.glb")));
  EXPECT_FALSE(fs::exists(Path("x.json")));
}

TEST_F(CliTest, UnknownSubcommandFails) {
  const RunResult r = RunEyelevel("frobnicate");
  EXPECT_NE(r.exit_code, 0);
}

// compare --depth: depth map A against reference depth B.

// The fixture's depth multiplied by `factor`, written as `name`.
void WriteScaledDepth(const std::string& from, const std::string& name, double factor) {
  DepthMap depth = ReadDepth(from);
  for (float& v : depth.values()) v = static_cast<float>(v * factor);
  WriteDepth(name, depth);
}

// The line of `output` that starts with `name` and a space ("" if none).
std::string TableRow(const std::string& output, const std::string& name) {
  size_t start = 0;
  while (start < output.size()) {
    const size_t end = std::min(output.find('\n', start), output.size());
    const std::string line = output.substr(start, end - start);
    if (line.rfind(name + " ", 0) == 0) return line;
    start = end + 1;
  }
  return "";
}

nlohmann::json CompareDepthJson(const std::string& args) {
  const RunResult r = RunEyelevel("compare --depth " + args + " --json");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (r.exit_code != 0) return {};
  return nlohmann::json::parse(r.output);
}

// Runs a `compare --depth` that must fail with exit code 1 and one error line naming `message`.
void ExpectCompareDepthError(const std::string& args, const std::string& message) {
  const RunResult r = RunEyelevel("compare --depth " + args);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(message), std::string::npos) << "output: " << r.output;
  EXPECT_EQ(CountLines(r.output), 1) << "output: " << r.output;
  EXPECT_EQ(r.output.rfind("eyelevel: error: ", 0), 0u) << r.output;
}

TEST_F(CliTest, CompareDepthWithItselfIsPerfect) {
  const nlohmann::json j = CompareDepthJson(Path("depth.exr") + " " + Path("depth.exr"));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["pixels"].get<int>(), 128 * 64);
  EXPECT_EQ(j["scale"].get<double>(), 1.0);
  for (const char* row : {"raw", "aligned"}) {
    EXPECT_EQ(j[row]["abs_rel"].get<double>(), 0.0) << row;
    EXPECT_EQ(j[row]["rmse"].get<double>(), 0.0) << row;
    EXPECT_EQ(j[row]["delta1"].get<double>(), 1.0) << row;
  }
  // The text table: one raw and one aligned row, both perfect.
  const RunResult text =
      RunEyelevel("compare --depth " + Path("depth.exr") + " " + Path("depth.exr"));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  for (const char* row : {"raw", "aligned"}) {
    const std::string line = TableRow(text.output, row);
    EXPECT_NE(line.find(" 0.0000 "), std::string::npos) << row << " in " << text.output;
    EXPECT_NE(line.find(" 100.00%"), std::string::npos) << row << " in " << text.output;
  }
  EXPECT_EQ(text.output.find("not meaningful"), std::string::npos) << text.output;
}

TEST_F(CliTest, CompareDepthAgainstAScaledCopy) {
  WriteScaledDepth(Path("depth.exr"), Path("double.exr"), 2.0);
  // A = 2 B: |2g - g| / g = 1; the ratio 2 fails all three thresholds (1.25^3 = 1.953125 < 2);
  // median scale 1/2.
  const nlohmann::json ab = CompareDepthJson(Path("double.exr") + " " + Path("depth.exr"));
  ASSERT_TRUE(ab.is_object());
  EXPECT_NEAR(ab["raw"]["abs_rel"].get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(ab["raw"]["rmse_log"].get<double>(), std::log(2.0), 1e-6);
  EXPECT_EQ(ab["raw"]["delta1"].get<double>(), 0.0);
  EXPECT_EQ(ab["raw"]["delta2"].get<double>(), 0.0);
  EXPECT_EQ(ab["raw"]["delta3"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(ab["scale"].get<double>(), 0.5);
  EXPECT_NEAR(ab["aligned"]["abs_rel"].get<double>(), 0.0, 1e-6);
  EXPECT_EQ(ab["aligned"]["delta1"].get<double>(), 1.0);
  // The other way round, A = B / 2: |g/2 - g| / g = 0.5, scale 2.
  const nlohmann::json ba = CompareDepthJson(Path("depth.exr") + " " + Path("double.exr"));
  ASSERT_TRUE(ba.is_object());
  EXPECT_NEAR(ba["raw"]["abs_rel"].get<double>(), 0.5, 1e-6);
  EXPECT_EQ(ba["raw"]["delta1"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(ba["scale"].get<double>(), 2.0);
  EXPECT_NEAR(ba["aligned"]["abs_rel"].get<double>(), 0.0, 1e-6);
  EXPECT_EQ(ba["aligned"]["delta1"].get<double>(), 1.0);
}

TEST_F(CliTest, CompareDepthJsonHasEveryField) {
  const nlohmann::json j = CompareDepthJson(Path("depth.exr") + " " + Path("depth.exr"));
  ASSERT_TRUE(j.is_object());
  for (const char* field : {"mode", "a", "b", "units_a", "units_b", "rmse_units", "raw_meaningful",
                            "a_size", "b_size", "resized", "weighting", "max_depth", "pixels",
                            "selected_pixels", "median_a", "median_b", "scale", "raw", "aligned"}) {
    EXPECT_TRUE(j.contains(field)) << field << " in " << j.dump();
  }
  for (const char* row : {"raw", "aligned"}) {
    for (const char* metric : {"abs_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3"}) {
      EXPECT_TRUE(j[row][metric].is_number()) << row << "." << metric << " in " << j.dump();
    }
  }
  EXPECT_EQ(j["mode"], "depth");
  EXPECT_EQ(j["rmse_units"], "m");
  EXPECT_TRUE(j["raw_meaningful"].get<bool>());
  EXPECT_FALSE(j["resized"].get<bool>());
  EXPECT_TRUE(j["max_depth"].is_null());
}

TEST_F(CliTest, CompareDepthReadsUnitsOfSixteenBitFiles) {
  // The fixture's depth as 16-bit PNGs: in millimetres, and in relative units (5000 per metre).
  const DepthMap depth = ReadDepth(Path("depth.exr"));
  ImageU16 mm(depth.width(), depth.height(), 1), relative(depth.width(), depth.height(), 1);
  for (size_t i = 0; i < depth.num_pixels(); ++i) {
    mm.values()[i] = static_cast<uint16_t>(std::lround(depth.values()[i] * 1000.0));
    relative.values()[i] = static_cast<uint16_t>(std::lround(depth.values()[i] * 5000.0));
  }
  ASSERT_LT(*std::max_element(depth.values().begin(), depth.values().end()), 13.0f);
  WriteInstances(Path("mm.png"), mm);
  WriteInstances(Path("relative.png"), relative);

  const nlohmann::json metric = CompareDepthJson(Path("depth.exr") + " " + Path("mm.png"));
  ASSERT_TRUE(metric.is_object());
  EXPECT_LT(metric["raw"]["abs_rel"].get<double>(), 1e-3);
  EXPECT_NEAR(metric["scale"].get<double>(), 1.0, 1e-3);

  const nlohmann::json rel =
      CompareDepthJson(Path("depth.exr") + " " + Path("relative.png") + " --units-b relative");
  ASSERT_TRUE(rel.is_object());
  EXPECT_FALSE(rel["raw_meaningful"].get<bool>());
  EXPECT_EQ(rel["rmse_units"], "relative");
  EXPECT_NEAR(rel["scale"].get<double>(), 5000.0, 5.0);
  EXPECT_LT(rel["aligned"]["abs_rel"].get<double>(), 1e-3);
  EXPECT_EQ(rel["aligned"]["delta1"].get<double>(), 1.0);
  EXPECT_GT(rel["raw"]["abs_rel"].get<double>(), 0.99);  // Metres against 1/5000 units.

  const RunResult text = RunEyelevel("compare --depth " + Path("depth.exr") + " " +
                                     Path("relative.png") + " --units-b relative");
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("(not meaningful)"), std::string::npos) << text.output;
  EXPECT_NE(text.output.find("B is in relative units"), std::string::npos) << text.output;
}

TEST_F(CliTest, CompareDepthResizesAToB) {
  WriteRoom("small_pano.png", "small_depth.exr", 64, 32);
  const nlohmann::json j = CompareDepthJson(Path("small_depth.exr") + " " + Path("depth.exr"));
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["resized"].get<bool>());
  EXPECT_EQ(j["pixels"].get<int>(), 128 * 64);
  EXPECT_GT(j["raw"]["delta1"].get<double>(), 0.95);
  const RunResult text =
      RunEyelevel("compare --depth " + Path("small_depth.exr") + " " + Path("depth.exr"));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_NE(text.output.find("A resized from 64x32 to 128x64"), std::string::npos) << text.output;
}

TEST_F(CliTest, CompareDepthMaskAndMaxDepthSelectPixels) {
  ImageU8 mask(128, 64, 1, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 128; ++x) mask.at(x, y) = 1;
  WriteMask(Path("mask.png"), mask);
  const nlohmann::json masked =
      CompareDepthJson(Path("depth.exr") + " " + Path("depth.exr") + " --mask " + Path("mask.png"));
  ASSERT_TRUE(masked.is_object());
  EXPECT_EQ(masked["pixels"].get<int>(), 10 * 128);
  EXPECT_EQ(masked["mask"], Path("mask.png"));

  // The room seen from 1.4 m: the floor and nearby walls are nearer than 3 m, the rest farther.
  const DepthMap depth = ReadDepth(Path("depth.exr"));
  int below = 0;
  for (const float v : depth.values()) below += v < 3.0f;
  const nlohmann::json near =
      CompareDepthJson(Path("depth.exr") + " " + Path("depth.exr") + " --max-depth 3");
  ASSERT_TRUE(near.is_object());
  EXPECT_EQ(near["pixels"].get<int>(), below);
  EXPECT_GT(below, 0);
  EXPECT_LT(below, 128 * 64);
}

TEST_F(CliTest, CompareDepthFlagsAFarInvalidCode) {
  // One reference pixel holds 1e10 (as mp3d_render_depth.exr marks an invalid pixel).
  DepthMap depth = ReadDepth(Path("depth.exr"));
  depth.at(5, 5) = 1e10f;
  WriteDepth(Path("far.exr"), depth);
  const std::string args = "compare --depth " + Path("depth.exr") + " " + Path("far.exr");
  const RunResult all = RunEyelevel(args);
  ASSERT_EQ(all.exit_code, 0) << all.output;
  EXPECT_NE(all.output.find("invalid-depth code"), std::string::npos) << all.output;
  const RunResult capped = RunEyelevel(args + " --max-depth 1000");
  ASSERT_EQ(capped.exit_code, 0) << capped.output;
  EXPECT_EQ(capped.output.find("invalid-depth code"), std::string::npos) << capped.output;
  const nlohmann::json j =
      CompareDepthJson(Path("depth.exr") + " " + Path("far.exr") + " --max-depth 1000");
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["pixels"].get<int>(), 128 * 64 - 1);
  EXPECT_EQ(j["raw"]["rmse"].get<double>(), 0.0);
}

TEST_F(CliTest, CompareDepthBadInputs) {
  ExpectCompareDepthError(Path("missing.exr") + " " + Path("depth.exr"), "missing.exr");
  ExpectCompareDepthError(Path("depth.exr") + " " + Path("missing.exr"), "does not exist");
  // A colour image is no depth map, and compare has no --depth-scale to suggest.
  ExpectCompareDepthError(Path("pano.png") + " " + Path("depth.exr"), "not a depth map");
  EXPECT_EQ(RunEyelevel("compare --depth " + Path("pano.png") + " " + Path("depth.exr"))
                .output.find("--depth-scale"),
            std::string::npos);
  DepthMap nan_depth(128, 64, 1, std::numeric_limits<float>::quiet_NaN());
  WriteDepth(Path("all_nan.exr"), nan_depth);
  ExpectCompareDepthError(Path("all_nan.exr") + " " + Path("depth.exr"), "no pixel where both");
  ExpectCompareDepthError(Path("depth.exr") + " " + Path("depth.exr") + " --max-depth 0.001",
                          "below --max-depth");
  WriteDepth(Path("square.exr"), DepthMap(64, 64, 1, 1.0f));
  ExpectCompareDepthError(Path("square.exr") + " " + Path("depth.exr"), "aspect ratio");
  WriteMask(Path("small_mask.png"), ImageU8(64, 32, 1, 1));
  ExpectCompareDepthError(
      Path("depth.exr") + " " + Path("depth.exr") + " --mask " + Path("small_mask.png"),
      "small_mask.png: mask is 64x32");
  // Depth options without --depth are a usage error.
  const RunResult usage =
      RunEyelevel("compare " + Path("pano.png") + " " + Path("pano.png") + " --units-b relative");
  EXPECT_EQ(usage.exit_code, 2) << usage.output;
  EXPECT_EQ(CountLines(usage.output), 1) << usage.output;
}

TEST_F(CliTest, CompareHelpDocumentsDepthOptions) {
  const RunResult r = RunEyelevel("compare --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* text : {"--depth", "--units-a", "--units-b", "--max-depth", "--mask", "--json",
                           "relative", "median", "solid angle"}) {
    EXPECT_NE(r.output.find(text), std::string::npos) << text << " in " << r.output;
  }
}

// eval depth / eval pairs: data from outside the generator.

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  if (!in) return {};
  return nlohmann::json::parse(in);
}

TEST_F(CliTest, EvalDepthScoresTheNetworkOnTrueDepth) {
  // The synthetic room with its true depth in metres, and the same depth as a relative 16-bit PNG.
  const fs::path folder = Path("real");
  fs::create_directory(folder);
  fs::copy_file(kSynthRoom, folder / "room_rgb.png");
  fs::copy_file(fs::path(kSynthRoom).parent_path() / "depth.exr", folder / "room_depth.exr");
  fs::copy_file(kSynthRoom, folder / "rel_rgb.png");
  const DepthMap truth = ReadDepth(folder / "room_depth.exr");
  ImageU16 relative(truth.width(), truth.height(), 1);
  for (size_t i = 0; i < truth.num_pixels(); ++i) {
    const float v = truth.values()[i];
    relative.values()[i] = std::isfinite(v) ? static_cast<uint16_t>(std::lround(v * 3000.0)) : 0;
  }
  WriteInstances(folder / "rel_depth_relative.png", relative);

  const RunResult r =
      RunEyelevel("eval depth " + folder.string() + " -o " + Path("report") +
                  " --capture-height-m room=1.30 --capture-height-m rel_unused=1.0");
  EXPECT_NE(r.exit_code, 0) << "a height for a panorama that is not there is an error";
  EXPECT_NE(r.output.find("no panorama rel_unused"), std::string::npos) << r.output;
  const RunResult ok = RunEyelevel("eval depth " + folder.string() + " -o " + Path("report") +
                                   " --capture-height-m room=1.30");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("| room | metric (m) | raw |"), std::string::npos) << ok.output;
  EXPECT_NE(ok.output.find("| rel | relative units | raw (not meaningful) |"), std::string::npos)
      << ok.output;
  const nlohmann::json j = ReadJson(Path("report") + "/report.json");
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["mode"], "depth");
  ASSERT_EQ(j["panoramas"].size(), 2u);
  for (const auto& p : j["panoramas"]) {
    for (const char* field : {"name", "rgb", "depth", "estimate", "convention", "relative",
                              "raw_meaningful", "rmse_units", "pixels", "scale", "median_truth",
                              "median_estimate", "raw", "aligned", "floor"}) {
      EXPECT_TRUE(p.contains(field)) << field << " in " << p.dump();
    }
    for (const char* row : {"raw", "aligned"}) {
      for (const char* metric : {"abs_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3"}) {
        EXPECT_TRUE(p[row][metric].is_number()) << row << "." << metric;
      }
      const double d1 = p[row]["delta1"].get<double>();
      EXPECT_GE(d1, 0.0) << row;
      EXPECT_LE(d1, 1.0) << row;
      EXPECT_LE(d1, p[row]["delta2"].get<double>()) << row;
    }
    EXPECT_GT(p["pixels"].get<int>(), 512 * 256 / 2);
  }
  // Sorted by name: rel (relative, no camera height applies), then room (metric, 1.30 m).
  const auto& rel = j["panoramas"][0];
  const auto& room = j["panoramas"][1];
  EXPECT_EQ(rel["name"], "rel");
  EXPECT_TRUE(rel["relative"].get<bool>());
  EXPECT_FALSE(rel["raw_meaningful"].get<bool>());
  EXPECT_TRUE(rel["floor"].is_null());
  EXPECT_EQ(room["convention"], "m");
  EXPECT_TRUE(room["raw_meaningful"].get<bool>());
  // The same estimate against the same truth, once in relative units: the aligned rows agree.
  EXPECT_NEAR(rel["aligned"]["delta1"].get<double>(), room["aligned"]["delta1"].get<double>(),
              0.01);
  EXPECT_NEAR(rel["scale"].get<double>(), 3000.0 * room["scale"].get<double>(),
              30.0 * room["scale"].get<double>());
  ASSERT_TRUE(room["floor"].is_object());
  EXPECT_EQ(room["floor"]["capture_height_m"].get<double>(), 1.30);
  if (room["floor"]["failure"].is_null()) {
    EXPECT_GE(room["floor"]["scale_error"].get<double>(), 0.0);
    EXPECT_LT(room["floor"]["scale_error"].get<double>(), 1.0);
  }
  EXPECT_TRUE(j["mean"]["aligned"].is_object());
  const DepthMap estimate = ReadDepth(Path("report") + "/room_est_depth.exr");
  EXPECT_EQ(estimate.width(), 512);
  EXPECT_EQ(estimate.height(), 256);
  std::ifstream md(Path("report") + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("Floor-fit scale"), std::string::npos) << text;
  EXPECT_NE(text.find("| **mean** |"), std::string::npos) << text;
}

TEST_F(CliTest, EvalDepthAndPairsBadInputs) {
  const auto expect_error = [&](const std::string& args, const std::string& message, int code) {
    const RunResult r = RunEyelevel(args);
    EXPECT_EQ(r.exit_code, code) << args << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
    EXPECT_EQ(CountLines(r.output), 1) << args << ": " << r.output;
  };
  const fs::path folder = Path("in");
  fs::create_directory(folder);
  const std::string out = " -o " + Path("out");
  expect_error("eval depth " + folder.string() + out, "no panorama with true depth", 1);
  expect_error("eval pairs " + folder.string() + out, "no two-height pair", 1);
  expect_error("eval depth " + Path("missing") + out, "does not exist", 1);
  fs::copy_file(Path("pano.png"), folder / "a_rgb.png");
  expect_error("eval depth " + folder.string() + out, "no depth map beside it", 1);
  WriteInstances(folder / "a_depth.png", ImageU16(128, 64, 1, 1500));
  expect_error("eval depth " + folder.string() + out, "unknown units", 1);
  fs::rename(folder / "a_depth.png", folder / "a_depth_cm.png");
  expect_error("eval depth " + folder.string() + out, "unknown depth unit suffix", 1);
  fs::rename(folder / "a_depth_cm.png", folder / "a_depth_mm.png");
  WriteInstances(folder / "a_depth_mm.png", ImageU16(64, 64, 1, 1500));
  expect_error("eval depth " + folder.string() + out, "different aspect ratios", 1);
  fs::copy_file(Path("pano.png"), folder / "b_top.png");
  expect_error("eval pairs " + folder.string() + out, "no b_bottom image", 1);
  // Usage errors: the data set of plain eval is still required, and eval DATASET's options do not
  // apply to the subcommands.
  expect_error("eval" + out, "dataset is required", 2);
  expect_error("eval depth " + folder.string() + out + " --methods ldi",
               "--methods is an option of eval DATASET", 2);
  expect_error("eval depth " + folder.string() + out + " --units furlong", "--units", 2);
  expect_error("eval pairs " + folder.string() + out + " --max-row-shift -1", "--max-row-shift", 2);
  EXPECT_FALSE(fs::exists(Path("out")));
}

TEST_F(CliTest, EvalPairsScoresEveryMethod) {
  // The analytic room from 1.4 m (top) and 1.2 m (bottom).
  const fs::path folder = Path("pairs");
  fs::create_directory(folder);
  const AnalyticRoom room;
  for (const auto& [name, height] : {std::pair{"room_top.png", 1.4}, {"room_bottom.png", 1.2}}) {
    ImageF rgb;
    room.Render(Eigen::Vector3d(0.3, height, 0.4), 128, 64, &rgb, nullptr, nullptr);
    WriteColor(folder / name, {rgb, ColorEncoding::kSrgb});
  }
  const RunResult r =
      RunEyelevel("eval pairs " + folder.string() + " -o " + Path("report") + " --max-row-shift 8");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| room | row-shift |"), std::string::npos) << r.output;
  const nlohmann::json j = ReadJson(Path("report") + "/report.json");
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["mode"], "pairs");
  EXPECT_DOUBLE_EQ(j["shift_m"].get<double>(), -0.2);
  ASSERT_EQ(j["pairs"].size(), 1u);
  const auto& pair = j["pairs"][0];
  const int shift = pair["row_shift"].get<int>();
  EXPECT_LE(std::abs(shift), 8);
  for (const char* method : {"identity", "row-shift", "parallax", "ldi"}) {
    for (const char* metric : {"psnr_db", "ssim", "ws_psnr_db"}) {
      EXPECT_TRUE(pair["scores"][method][metric].is_number()) << method << "." << metric;
    }
    EXPECT_TRUE(j["mean"][method].is_object()) << method;
  }
  // The oracle shift is chosen by PSNR, and shift 0 is the identity.
  EXPECT_GE(pair["scores"]["row-shift"]["psnr_db"].get<double>(),
            pair["scores"]["identity"]["psnr_db"].get<double>());
  for (const char* f : {"room_ldi.png", "room_parallax.png", "report.md"}) {
    EXPECT_TRUE(fs::exists(Path("report") + "/" + f)) << f;
  }
  std::ifstream md(Path("report") + "/report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  EXPECT_NE(text.find("ldi − parallax"), std::string::npos) << text;
  EXPECT_NE(text.find("ldi − row-shift"), std::string::npos) << text;
}

TEST_F(CliTest, EvalSubcommandHelpDocumentsEveryOption) {
  const RunResult depth = RunEyelevel("eval depth --help");
  EXPECT_EQ(depth.exit_code, 0);
  for (const char* text : {"--output", "--weights", "--units", "--max-depth", "--capture-height-m",
                           "matterport", "stanford", "relative", "NAME=H", "median"}) {
    EXPECT_NE(depth.output.find(text), std::string::npos) << text << " in " << depth.output;
  }
  const RunResult pairs = RunEyelevel("eval pairs --help");
  EXPECT_EQ(pairs.exit_code, 0);
  for (const char* text : {"--output", "--shift-m", "--weights", "--max-row-shift",
                           "--capture-height-m", "row-shift", "oracle", "edge row"}) {
    EXPECT_NE(pairs.output.find(text), std::string::npos) << text << " in " << pairs.output;
  }
  const RunResult eval = RunEyelevel("eval --help");
  for (const char* text : {"depth", "pairs", "./depth"}) {
    EXPECT_NE(eval.output.find(text), std::string::npos) << text << " in " << eval.output;
  }
}

// The JSON chunk of a glTF binary (the chunk after the 12-byte header and its own 8-byte header).
nlohmann::json GlbJson(const std::string& path) {
  std::ifstream glb(path, std::ios::binary);
  std::array<uint32_t, 5> header{};  // magic, version, length, JSON chunk length, chunk type.
  glb.read(reinterpret_cast<char*>(header.data()), sizeof(header));
  std::string text(header[3], '\0');
  glb.read(text.data(), static_cast<std::streamsize>(text.size()));
  return nlohmann::json::parse(text);
}

TEST_F(CliTest, ExportCapsTexturesAndChecksTheFolderFirst) {
  const RunResult help = RunEyelevel("export --help");
  for (const char* option : {"--max-texture", "--texture-format", "--texture-quality", "jpeg"}) {
    EXPECT_NE(help.output.find(option), std::string::npos) << option << " in " << help.output;
  }
  ASSERT_EQ(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --inpaint diffusion --capture-height-m 1.4 -o " + Path("scene.ldi"))
                .exit_code,
            0);
  // Defaults: mipmapped JPEG textures at the LDI's size (128 x 64, under the cap).
  const RunResult plain = RunEyelevel("export " + Path("scene.ldi") + " -o " + Path("plain.glb"));
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const nlohmann::json model = GlbJson(Path("plain.glb"));
  ASSERT_FALSE(model.at("images").empty());
  for (const auto& image : model.at("images")) EXPECT_EQ(image.at("mimeType"), "image/jpeg");
  for (const auto& sampler : model.at("samplers")) EXPECT_EQ(sampler.at("minFilter"), 9987);
  std::ifstream plain_json(Path("plain.json"));
  const nlohmann::json manifest = nlohmann::json::parse(plain_json);
  EXPECT_EQ(manifest.at("texture_format"), "jpeg");
  EXPECT_EQ(manifest.at("texture_width"), 128);

  // A cap and PNG.
  const RunResult capped = RunEyelevel("export " + Path("scene.ldi") + " -o " + Path("capped.glb") +
                                       " --max-texture 32 --texture-format png");
  ASSERT_EQ(capped.exit_code, 0) << capped.output;
  // A named copy: a range-for over a member of a temporary would read freed memory.
  const nlohmann::json capped_model = GlbJson(Path("capped.glb"));
  for (const auto& image : capped_model.at("images")) {
    EXPECT_EQ(image.at("mimeType"), "image/png");
  }
  std::ifstream capped_json(Path("capped.json"));
  const nlohmann::json capped_manifest = nlohmann::json::parse(capped_json);
  EXPECT_EQ(capped_manifest.at("texture_width"), 32);
  EXPECT_EQ(capped_manifest.at("texture_height"), 16);

  // Bad values: one line naming the option, nothing written.
  for (const auto& [args, option] :
       {std::pair<std::string, std::string>{"--max-texture 8", "--max-texture"},
        {"--texture-format ktx2", "--texture-format"},
        {"--texture-quality 101", "--texture-quality"}}) {
    const RunResult bad =
        RunEyelevel("export " + Path("scene.ldi") + " -o " + Path("bad.glb") + " " + args);
    EXPECT_NE(bad.exit_code, 0) << args;
    EXPECT_NE(bad.output.find(option), std::string::npos) << bad.output;
    EXPECT_FALSE(fs::exists(Path("bad.glb"))) << args;
  }

  // A missing output folder is reported before the LDI is read: the broken LDI goes unnoticed.
  fs::create_directories(Path("broken.ldi"));
  const RunResult missing =
      RunEyelevel("export " + Path("broken.ldi") + " -o " + Path("missing/scene.glb"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_EQ(CountLines(missing.output), 1) << missing.output;
  EXPECT_NE(missing.output.find("does not exist"), std::string::npos) << missing.output;
  EXPECT_EQ(missing.output.find("broken.ldi"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(Path("missing")));
}

}  // namespace
}  // namespace eyelevel
