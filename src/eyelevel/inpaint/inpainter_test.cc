#include "eyelevel/inpaint/inpainter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

using ::testing::HasSubstr;

InpaintRegion ValidRegion(int width, int height) {
  InpaintRegion region;
  region.color = ImageF(width, height, 3, 0.5f);
  region.depth = DepthMap(width, height, 1, 2.0f);
  region.context = ImageU8(width, height, 1, 0);
  region.hole = ImageU8(width, height, 1, 0);
  region.edges = ImageU8(width, height, 1, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      if (x < width / 2) {
        region.context.at(x, y) = 1;
      } else {
        region.hole.at(x, y) = 1;
      }
    }
  }
  return region;
}

TEST(InpainterTest, CheckAcceptsAConsistentRegion) {
  const InpaintRegion region = ValidRegion(16, 12);
  EXPECT_NO_THROW(region.Check());
  EXPECT_EQ(region.width(), 16);
  EXPECT_EQ(region.height(), 12);
}

TEST(InpainterTest, CheckNamesTheFieldWithWrongChannels) {
  InpaintRegion region = ValidRegion(16, 12);
  region.color = ImageF(16, 12, 1);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("color has 1 channels"));

  region = ValidRegion(16, 12);
  region.depth = DepthMap(16, 12, 3);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("depth has 3 channels"));

  region = ValidRegion(16, 12);
  region.hole = ImageU8(16, 12, 2);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("hole has 2 channels"));

  region = ValidRegion(16, 12);
  region.context = ImageU8();
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("context has 0 channels"));
}

TEST(InpainterTest, CheckNamesTheFieldWithWrongSize) {
  InpaintRegion region = ValidRegion(16, 12);
  region.depth = DepthMap(16, 11, 1);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("depth is 16x11, expected 16x12"));

  region = ValidRegion(16, 12);
  region.edges = ImageU8(15, 12, 1);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("edges is 15x12, expected 16x12"));

  region = ValidRegion(16, 12);
  region.color = ImageF(8, 8, 3);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("color is 8x8"));

  region = ValidRegion(16, 12);
  region.hole = ImageU8(16, 13, 1);
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }), HasSubstr("hole is 16x13"));
}

TEST(InpainterTest, CheckRejectsOverlappingHoleAndContext) {
  InpaintRegion region = ValidRegion(16, 12);
  region.hole.at(3, 5) = 1;  // A context pixel.
  EXPECT_THAT(ErrorMessage([&] { region.Check(); }),
              HasSubstr("hole and context overlap at pixel (3, 5)"));
}

TEST(InpainterTest, ParsesEveryKindAndRoundTripsItsName) {
  for (InpainterKind kind :
       {InpainterKind::kLearned, InpainterKind::kExemplar, InpainterKind::kDiffusion}) {
    EXPECT_EQ(ParseInpainterKind(std::string(InpainterKindName(kind))), kind);
  }
  EXPECT_EQ(ParseInpainterKind("learned"), InpainterKind::kLearned);
  EXPECT_EQ(ParseInpainterKind("exemplar"), InpainterKind::kExemplar);
  EXPECT_EQ(ParseInpainterKind("diffusion"), InpainterKind::kDiffusion);
}

TEST(InpainterTest, ParseErrorListsTheValidChoices) {
  const std::string message = ErrorMessage([] { ParseInpainterKind("telea"); });
  EXPECT_THAT(message, HasSubstr("'telea'"));
  EXPECT_THAT(message, HasSubstr("learned, exemplar, diffusion"));
  EXPECT_THAT(ErrorMessage([] { ParseInpainterKind("Exemplar"); }), HasSubstr("valid choices"));
  EXPECT_THAT(ErrorMessage([] { ParseInpainterKind(""); }), HasSubstr("valid choices"));
}

TEST(InpainterTest, OptionsCheckRejectsANegativeSeed) {
  InpainterOptions options;
  EXPECT_NO_THROW(options.Check());
  options.seed = -2;
  EXPECT_THAT(ErrorMessage([&] { options.Check(); }), HasSubstr("seed must be >= 0 (got -2)"));
  EXPECT_THAT(ErrorMessage([&] { MakeInpainter(InpainterKind::kExemplar, options); }),
              HasSubstr("seed"));
}

TEST(InpainterTest, MakeInpainterDispatchesOnTheKind) {
  const InpainterOptions options;
  EXPECT_EQ(MakeInpainter(InpainterKind::kExemplar, options)->name(), "exemplar");
  EXPECT_EQ(MakeInpainter(InpainterKind::kDiffusion, options)->name(), "diffusion");
}

int CountMarked(const ImageU8& edges) {
  int n = 0;
  for (uint8_t v : edges.values()) n += v;
  return n;
}

// Depth 2 m left of column 8 and `right_m` from there on, every pixel context.
DepthMap Step(float right_m) {
  DepthMap depth(16, 6, 1, 2.0f);
  for (int y = 0; y < 6; ++y) {
    for (int x = 8; x < 16; ++x) depth.at(x, y) = right_m;
  }
  return depth;
}

TEST(InpainterTest, ContextDepthEdgesMarksTheNearerSideOfAStep) {
  const ImageU8 context(16, 6, 1, 1);
  const ImageU8 edges = ContextDepthEdges(Step(4.0f), context);
  ASSERT_EQ(edges.width(), 16);
  ASSERT_EQ(edges.height(), 6);
  ASSERT_EQ(edges.channels(), 1);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 16; ++x) {
      EXPECT_EQ(edges.at(x, y), x == 7 ? 1 : 0) << "pixel (" << x << ", " << y << ")";
    }
  }
  // A step towards the camera marks the right side instead.
  const ImageU8 reversed = ContextDepthEdges(Step(1.0f), context);
  for (int x = 0; x < 16; ++x) EXPECT_EQ(reversed.at(x, 2), x == 8 ? 1 : 0) << "column " << x;
}

TEST(InpainterTest, ContextDepthEdgesHonoursTheRatioAndTheContext) {
  ImageU8 context(16, 6, 1, 1);
  // Ratio 1.05 stays below the default 1.08, above 1.04.
  const DepthMap gentle = Step(2.1f);
  int marked = CountMarked(ContextDepthEdges(gentle, context));
  EXPECT_EQ(marked, 0);
  marked = CountMarked(ContextDepthEdges(gentle, context, 1.04));
  EXPECT_EQ(marked, 6);
  // A step whose far side is not context is no context edge.
  for (int y = 0; y < 6; ++y) context.at(8, y) = 0;
  marked = CountMarked(ContextDepthEdges(Step(4.0f), context));
  EXPECT_EQ(marked, 0);
}

TEST(InpainterTest, ContextDepthEdgesTreatsSkyAsFarAndNanAsInvalid) {
  const ImageU8 context(16, 6, 1, 1);
  DepthMap depth = Step(std::numeric_limits<float>::infinity());
  const ImageU8 sky = ContextDepthEdges(depth, context);
  EXPECT_EQ(sky.at(7, 0), 1);
  EXPECT_EQ(sky.at(8, 0), 0);
  depth = Step(std::numeric_limits<float>::quiet_NaN());
  int marked = CountMarked(ContextDepthEdges(depth, context));
  EXPECT_EQ(marked, 0);
}

TEST(InpainterTest, ContextDepthEdgesRejectsMismatchedInputs) {
  EXPECT_THAT(ErrorMessage([] { ContextDepthEdges(DepthMap(8, 8, 1), ImageU8(8, 7, 1)); }),
              HasSubstr("same size"));
  EXPECT_THAT(ErrorMessage([] { ContextDepthEdges(DepthMap(8, 8, 1), ImageU8(8, 8, 1), 0.5); }),
              HasSubstr("max_ratio"));
}

}  // namespace
}  // namespace eyelevel
