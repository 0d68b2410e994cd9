// End-to-end tests of `eyelevel adapt` on many panoramas (pipeline/batch.h): exit codes, the
// summary, the JSON report and what is left on disk.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/tools/cli_test_support.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

TEST_F(CliTest, BatchOfFiveWithOneBadFileWritesFourAndExitsOne) {
  fs::create_directories(Path("in"));
  fs::create_directories(Path("out"));
  for (int i = 0; i < 5; ++i) {
    const std::string name = "in/p" + std::to_string(i) + ".png";
    if (i == 3) {
      WriteColor(Path(name), {ImageF(90, 64, 3, 0.4f), ColorEncoding::kSrgb});  // Not 2:1.
    } else {
      fs::copy_file(Path("pano.png"), Path(name));
    }
  }
  const std::string args = "adapt " + Path("in") +
                           " --capture-height-m 1.4 --eye-height-m 1.6 --method parallax "
                           "--output-dir " +
                           Path("out") + " --json -q";
  const RunResult r = RunEyelevel(args);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  // The bad file's line, the final one-line error, and the JSON report.
  EXPECT_NE(r.output.find("p3.png: panorama is 90x64, not 2:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eyelevel: error: 1 of 5 panoramas failed"), std::string::npos)
      << r.output;
  const size_t brace = r.output.find('{');
  ASSERT_NE(brace, std::string::npos) << r.output;
  const nlohmann::json report =
      nlohmann::json::parse(r.output.substr(brace, r.output.rfind('}') - brace + 1));
  EXPECT_EQ(report["done"], 4);
  EXPECT_EQ(report["failed"], 1);
  EXPECT_EQ(report["items"][3]["status"], "failed");
  int outputs = 0;
  for (const auto& entry : fs::directory_iterator(Path("out"))) {
    ++outputs;
    EXPECT_EQ(entry.path().filename().string().find("_eye1600mm.png"), 2u)
        << entry.path().filename();
  }
  EXPECT_EQ(outputs, 4);
  // Run again: nothing to do but the bad file.
  const RunResult again = RunEyelevel(args);
  EXPECT_EQ(again.exit_code, 1);
  const size_t b2 = again.output.find('{');
  ASSERT_NE(b2, std::string::npos) << again.output;
  EXPECT_EQ(
      nlohmann::json::parse(again.output.substr(b2, again.output.rfind('}') - b2 + 1))["skipped"],
      4);
}

TEST_F(CliTest, BatchOptionsNeedABatchAndABatchNeedsAFolder) {
  ExpectAdaptError(Path("pano.png") + " " + Path("pano.png") + " --shift-m 0.1 -o " + Path("x.png"),
                   "-o names one output");
  ExpectAdaptError(Path("pano.png") + " --shift-m 0.1 -o " + Path("x.png") + " --force",
                   "belong to a batch");
  ExpectAdaptError(Path("pano.png") + " --shift-m 0.1 --output-dir " + Path("missing"),
                   "missing: output folder does not exist");
  ExpectAdaptError(Path("pano.png") + " --shift-m 0.1 --output-dir " + Path("") + " --depth " +
                       Path("depth.exr"),
                   "a batch estimates depth");
}

// The JSON report at the end of a batch's output.
nlohmann::json JsonReport(const RunResult& r) {
  const size_t brace = r.output.find("{\n");
  EXPECT_NE(brace, std::string::npos) << r.output;
  if (brace == std::string::npos) return {};
  return nlohmann::json::parse(r.output.substr(brace, r.output.rfind('}') - brace + 1));
}

TEST_F(CliTest, EstimateBatchLoadsTheNetworkOnceAndNamesEveryOutput) {
  fs::create_directories(Path("in"));
  fs::create_directories(Path("out"));
  fs::copy_file(Path("pano.png"), Path("in/a.png"));
  fs::copy_file(Path("pano.png"), Path("in/b.png"));
  WriteColor(Path("in/c.png"), {ImageF(90, 64, 3, 0.4f), ColorEncoding::kSrgb});  // Not 2:1.
  const std::string args = "estimate " + Path("in") + " --output-dir " + Path("out") +
                           " --labels-out '{stem}_labels.png' --json -q";
  const RunResult r = RunEyelevel(args);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("c.png: panorama is 90x64, not 2:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("eyelevel: error: 1 of 3 panoramas failed"), std::string::npos)
      << r.output;
  const nlohmann::json report = JsonReport(r);
  EXPECT_EQ(report["done"], 2);
  EXPECT_EQ(report["failed"], 1);
  for (const std::string stem : {"a", "b"}) {
    const DepthMap depth = ReadDepth(Path("out/" + stem + "_depth.exr"));
    EXPECT_EQ(depth.width(), 128);
    EXPECT_EQ(ReadMask(Path("out/" + stem + "_labels.png")).width(), 128);
  }
  EXPECT_FALSE(fs::exists(Path("out/c_depth.exr")));
  // Again: the two done are skipped; with --force they are redone.
  EXPECT_EQ(JsonReport(RunEyelevel(args))["skipped"], 2);
  EXPECT_EQ(JsonReport(RunEyelevel(args + " --force"))["done"], 2);
  // Side outputs of a batch are name templates; one naming the same file for all is refused.
  const RunResult same = RunEyelevel("estimate " + Path("in/a.png") + " " + Path("in/b.png") +
                                     " --output-dir " + Path("out") + " --name d.exr -q");
  EXPECT_EQ(same.exit_code, 1);
  EXPECT_NE(same.output.find("also the output of"), std::string::npos) << same.output;
}

TEST_F(CliTest, LdiBuildAndExportBatchesChain) {
  fs::create_directories(Path("in"));
  fs::create_directories(Path("ldis"));
  fs::create_directories(Path("scenes"));
  for (const std::string stem : {"a", "b", "c"}) {
    fs::copy_file(Path("pano.png"), Path("in/" + stem + ".png"));
    if (stem != "b") fs::copy_file(Path("depth.exr"), Path("in/" + stem + "_depth.exr"));
  }
  // b has no depth file: it fails, the others are built.
  const std::string build = "ldi build " + Path("in") + " --depth '" + Path("in") +
                            "/{stem}_depth.exr' --inpaint diffusion --capture-height-m 1.4 "
                            "--output-dir " +
                            Path("ldis") + " --json -q";
  const RunResult built = RunEyelevel(build);
  EXPECT_EQ(built.exit_code, 1) << built.output;
  EXPECT_NE(built.output.find("b_depth.exr"), std::string::npos) << built.output;
  EXPECT_EQ(JsonReport(built)["done"], 2);
  EXPECT_TRUE(fs::exists(Path("ldis/a.ldi/manifest.json")));
  EXPECT_TRUE(fs::exists(Path("ldis/c.ldi/manifest.json")));
  EXPECT_FALSE(fs::exists(Path("ldis/b.ldi")));
  // The depth maps beside the panoramas are their inputs, not panoramas of the batch.
  EXPECT_EQ(JsonReport(built)["items"].size(), 3u);
  EXPECT_EQ(JsonReport(RunEyelevel(build))["skipped"], 2);

  // Export every LDI folder in ldis/ into scenes/.
  const std::string exported =
      "export " + Path("ldis") + " --output-dir " + Path("scenes") + " --json -q";
  const RunResult e = RunEyelevel(exported);
  EXPECT_EQ(e.exit_code, 0) << e.output;
  EXPECT_EQ(JsonReport(e)["done"], 2);
  for (const std::string stem : {"a", "c"}) {
    EXPECT_GT(fs::file_size(Path("scenes/" + stem + ".glb")), 1000u);
    EXPECT_TRUE(fs::exists(Path("scenes/" + stem + ".json")));
  }
  EXPECT_EQ(JsonReport(RunEyelevel(exported))["skipped"], 2);
  // A depth template without {stem} would read one file for every panorama: refused at once.
  const RunResult one =
      RunEyelevel("ldi build " + Path("in/a.png") + " " + Path("in/c.png") + " --depth " +
                  Path("depth.exr") + " --output-dir " + Path("ldis") + " --force -q");
  EXPECT_EQ(one.exit_code, 1);
  EXPECT_NE(one.output.find("give a path with {stem}"), std::string::npos) << one.output;
  EXPECT_EQ(CountLines(one.output), 1) << one.output;
  // An export of a folder with no LDI says so.
  const RunResult none = RunEyelevel("export " + Path("in") + " --output-dir " + Path("scenes"));
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.output.find("no LDI folder"), std::string::npos) << none.output;
}

}  // namespace
}  // namespace eyelevel
