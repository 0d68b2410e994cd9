#include "eyelevel/metrics/edge_metrics.h"

#include <gtest/gtest.h>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

ImageU8 Column(int w, int h, int x) {
  ImageU8 m(w, h, 1);
  for (int y = 0; y < h; ++y) m.at(x, y) = 1;
  return m;
}

TEST(EdgeMetricsTest, EdgesWithinTheToleranceMatchAndFartherOnesDoNot) {
  const ImageU8 truth = Column(32, 16, 10);
  // Two columns off: matched within 2 px, not within 1 px.
  const EdgeMatchSums near = MatchEdges(Column(32, 16, 12), truth, 2);
  EXPECT_EQ(near.predicted, 16u);
  EXPECT_EQ(near.predicted_matched, 16u);
  EXPECT_DOUBLE_EQ(near.precision(), 1.0);
  EXPECT_DOUBLE_EQ(near.recall(), 1.0);
  const EdgeMatchSums far = MatchEdges(Column(32, 16, 12), truth, 1);
  EXPECT_DOUBLE_EQ(far.precision(), 0.0);
  EXPECT_DOUBLE_EQ(far.recall(), 0.0);
  EXPECT_DOUBLE_EQ(far.f1(), 0.0);
}

TEST(EdgeMetricsTest, PrecisionAndRecallCountDifferentPixels) {
  // Truth: column 10. Prediction: column 10 on the top half and a spurious column 20.
  ImageU8 predicted = Column(32, 16, 20);
  for (int y = 0; y < 8; ++y) predicted.at(10, y) = 1;
  const EdgeMatchSums s = MatchEdges(predicted, Column(32, 16, 10), 0);
  EXPECT_DOUBLE_EQ(s.precision(), 8.0 / 24.0);
  EXPECT_DOUBLE_EQ(s.recall(), 8.0 / 16.0);
  EXPECT_NEAR(s.f1(), 2.0 * (1.0 / 3.0) * 0.5 / (1.0 / 3.0 + 0.5), 1e-12);
  EdgeMatchSums total = s;
  total.Add(s);
  EXPECT_EQ(total.predicted, 48u);
  EXPECT_DOUBLE_EQ(total.precision(), s.precision());
}

TEST(EdgeMetricsTest, TheSeamWrapsAndThePolesClamp) {
  // Column 0 against column 31 (neighbours across the seam).
  EXPECT_DOUBLE_EQ(MatchEdges(Column(32, 16, 0), Column(32, 16, 31), 1).precision(), 1.0);
  // Row 0 against row 15: no wrap over the poles.
  ImageU8 top(32, 16, 1), bottom(32, 16, 1);
  for (int x = 0; x < 32; ++x) {
    top.at(x, 0) = 1;
    bottom.at(x, 15) = 1;
  }
  EXPECT_DOUBLE_EQ(MatchEdges(top, bottom, 2).precision(), 0.0);
  EXPECT_THROW(MatchEdges(top, ImageU8(16, 8, 1), 1), Error);
  EXPECT_THROW(MatchEdges(top, bottom, -1), Error);
}

}  // namespace
}  // namespace eyelevel
