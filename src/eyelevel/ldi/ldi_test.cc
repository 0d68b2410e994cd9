#include "eyelevel/ldi/ldi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

Ldi SmallLdi(int w, int h) {
  ImageF rgb(w, h, 3, 0.5f);
  DepthMap depth(w, h, 1, 2.0f);
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, LabelMap());
}

TEST(LdiTest, OneLayerIsFullyConnectedAcrossTheSeamAndThePoles) {
  const int w = 16, h = 8;
  const Ldi ldi = SmallLdi(w, h);
  ASSERT_EQ(ldi.num_samples(), static_cast<size_t>(w * h));
  EXPECT_EQ(ldi.num_layers(), 1);
  ldi.Validate();
  // Seam: the last column links right to the first.
  EXPECT_EQ(ldi.sample(3 * w + (w - 1)).link[kLinkRight], 3 * w + 0);
  EXPECT_EQ(ldi.sample(3 * w + 0).link[kLinkLeft], 3 * w + (w - 1));
  // Poles: up from row 0 lands on column x + W/2 of row 0, and up again leads back.
  EXPECT_EQ(ldi.sample(2).link[kLinkUp], 2 + w / 2);
  EXPECT_EQ(ldi.sample(2 + w / 2).link[kLinkUp], 2);
  EXPECT_EQ(ldi.sample((h - 1) * w + 5).link[kLinkDown], (h - 1) * w + 5 + w / 2);
  for (size_t i = 0; i < ldi.num_samples(); ++i) {
    for (int d = 0; d < kNumLinkDirs; ++d) EXPECT_NE(ldi.sample(i).link[d], kNoSample);
  }
}

TEST(LdiTest, SkyLinksOnlyToSky) {
  const int w = 8, h = 4;
  ImageF rgb(w, h, 3, 0.5f);
  DepthMap depth(w, h, 1, 3.0f);
  for (int x = 0; x < w; ++x) depth.at(x, 0) = std::numeric_limits<float>::quiet_NaN();
  const Ldi ldi = Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, LabelMap());
  ldi.Validate();
  EXPECT_EQ(ldi.sample(3).depth_m, kInf);  // NaN is stored as sky.
  EXPECT_EQ(ldi.sample(3).link[kLinkDown], kNoSample);
  EXPECT_EQ(ldi.sample(w + 3).link[kLinkUp], kNoSample);
  EXPECT_EQ(ldi.sample(3).link[kLinkRight], 4);
  EXPECT_EQ(ldi.sample(w + 3).link[kLinkRight], w + 4);
}

TEST(LdiTest, CutsAndLinksStaySymmetric) {
  const int w = 16, h = 8;
  Ldi ldi = SmallLdi(w, h);
  ImageU8 cuts(w, h, 1, 0);
  cuts.at(w - 1, 2) |= LinkBit(kLinkRight);  // Across the seam.
  cuts.at(0, 2) |= LinkBit(kLinkLeft);
  cuts.at(4, 3) |= LinkBit(kLinkDown);
  cuts.at(4, 4) |= LinkBit(kLinkUp);
  ldi.CutLinks(cuts);
  ldi.Validate();
  EXPECT_EQ(ldi.sample(2 * w + w - 1).link[kLinkRight], kNoSample);
  EXPECT_EQ(ldi.sample(2 * w).link[kLinkLeft], kNoSample);
  EXPECT_EQ(ldi.sample(3 * w + 4).link[kLinkDown], kNoSample);
  EXPECT_EQ(ldi.sample(4 * w + 4).link[kLinkUp], kNoSample);

  // A second layer behind pixel (4, 4), linked up to (4, 3) and right to a sample at (5, 4).
  LdiSample s;
  s.x = 4;
  s.y = 4;
  s.layer = 1;
  s.depth_m = 5.0f;
  const int32_t a = ldi.AddSample(s);
  s.x = 5;
  const int32_t b = ldi.AddSample(s);
  ldi.Link(3 * w + 4, kLinkDown, a);
  ldi.Link(a, kLinkRight, b);
  ldi.Validate();
  EXPECT_EQ(ldi.num_layers(), 2);
  EXPECT_EQ(ldi.sample(a).link[kLinkUp], 3 * w + 4);
  EXPECT_EQ(ldi.sample(b).link[kLinkLeft], a);
  ldi.Unlink(b, kLinkLeft);
  EXPECT_EQ(ldi.sample(a).link[kLinkRight], kNoSample);
  ldi.Validate();
}

TEST(LdiTest, ValidateReportsAOneSidedLink) {
  Ldi ldi = SmallLdi(8, 4);
  ldi.sample(9).link[kLinkRight] = kNoSample;  // 10 still links left to 9.
  EXPECT_NE(ErrorMessage([&] { ldi.Validate(); }).find("does not link back"), std::string::npos);
}

TEST(LdiTest, CanonicalizeOrdersInpaintedSamplesAndKeepsLinks) {
  const int w = 8, h = 4;
  Ldi ldi = SmallLdi(w, h);
  LdiSample s;
  s.layer = 1;
  s.depth_m = 4.0f;
  s.x = 3;
  s.y = 2;
  const int32_t late = ldi.AddSample(s);
  s.y = 1;
  const int32_t early = ldi.AddSample(s);
  ldi.Link(early, kLinkDown, late);
  ldi.Canonicalize();
  ldi.Validate();
  const size_t base = static_cast<size_t>(w) * h;
  EXPECT_EQ(ldi.sample(base).y, 1);
  EXPECT_EQ(ldi.sample(base + 1).y, 2);
  EXPECT_EQ(ldi.sample(base).link[kLinkDown], static_cast<int32_t>(base + 1));
}

TEST(LdiTest, RejectsOddWidths) {
  EXPECT_NE(ErrorMessage([] { Ldi(7, 4, ColorEncoding::kSrgb); }).find("even width"),
            std::string::npos);
}

}  // namespace
}  // namespace eyelevel
