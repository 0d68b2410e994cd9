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

}  // namespace
}  // namespace eyelevel
