#include "eyelevel/pipeline/ldi_pipeline.h"

#include <gtest/gtest.h>

#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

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
