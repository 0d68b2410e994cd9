#include "eyelevel/pipeline/eval.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "eyelevel/synth/dataset.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

class EvalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new TempDir("eyelevel_eval_");
    dir_ = &temp_->path();
    SynthOptions options;
    options.generator = 2;
    options.families = {SceneFamily::kRoom, SceneFamily::kStreet};
    options.count = 2;
    options.seed = 7;
    options.width = 256;
    options.height = 128;
    options.shifts_m = {-0.25, 0.25};
    options.output = *dir_ / "data";
    options.texture_folders = {*dir_ / "none"};
    RunSynth(options);
  }
  static void TearDownTestSuite() { delete temp_; }
  static TempDir* temp_;
  static const fs::path* dir_;
};
TempDir* EvalTest::temp_ = nullptr;
const fs::path* EvalTest::dir_ = nullptr;

TEST_F(EvalTest, ParallaxBeatsIdentityAndTheReportIsComplete) {
  EvalOptions options;
  options.dataset = *dir_ / "data";
  options.output = *dir_ / "report";
  const EvalResult result = RunEval(options);
  EXPECT_EQ(result.scenes, 2);
  for (const char* shift : {"+0.25 m", "-0.25 m"}) {
    const auto& all = result.cells.at(shift).at("all");
    const MetricSums& identity = all.at("identity").full;
    const MetricSums& parallax = all.at("parallax").full;
    ASSERT_EQ(identity.views, 2);
    ASSERT_EQ(parallax.views, 2);
    EXPECT_GT(parallax.psnr / 2, identity.psnr / 2 + 1.0) << shift;
    EXPECT_LT(parallax.flip, identity.flip) << shift;
    EXPECT_GT(parallax.ssim, identity.ssim) << shift;
    EXPECT_TRUE(result.cells.at(shift).count("room"));
    EXPECT_TRUE(result.cells.at(shift).count("street"));
  }
  std::ifstream json_file(*dir_ / "report" / "report.json");
  const auto json = nlohmann::json::parse(json_file);
  EXPECT_EQ(json["scenes"], 2);
  EXPECT_TRUE(json["results"]["+0.25 m"]["all"]["parallax"]["full"]["psnr_db"].is_number());
  std::ifstream md_file(*dir_ / "report" / "report.md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), {});
  EXPECT_NE(md.find("| **all** | parallax |"), std::string::npos) << md;
  EXPECT_NE(md.find("FLIP"), std::string::npos);
  EXPECT_NE(md.find("LPIPS"), std::string::npos);
}

TEST_F(EvalTest, BadOptionsAreErrors) {
  EvalOptions options;
  options.dataset = *dir_ / "data";
  options.output = *dir_ / "report2";
  options.methods = {"identity", "magic"};
  EXPECT_THROW(RunEval(options), Error);
  options.methods = {"identity"};
  options.depth_source = "network";  // Only gt and estimated exist.
  EXPECT_THROW(RunEval(options), Error);
  options.depth_source = "gt";
  options.floor_scale = true;  // Needs estimated depth.
  EXPECT_THROW(RunEval(options), Error);
  options.floor_scale = false;
  options.shifts_m = {0.5};  // Not generated.
  EXPECT_THROW(RunEval(options), Error);
  options.shifts_m = {0.25};
  options.dataset = *dir_ / "missing";
  EXPECT_THROW(RunEval(options), Error);
}

}  // namespace
}  // namespace eyelevel
