#include "eyelevel/image/visualize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

float Luma(const Rgb& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; }

Rgb PixelOf(const ImageF& image, int x, int y) {
  const float* p = image.pixel(x, y);
  return {p[0], p[1], p[2]};
}

TEST(VisualizeTest, DepthRampDarkensFromNearToFarAndClamps) {
  float previous = 2.0f;
  for (int i = 0; i <= 100; ++i) {
    const float luma = Luma(DepthRamp(i / 100.0));
    EXPECT_LT(luma, previous) << "t = " << i / 100.0;
    previous = luma;
  }
  EXPECT_EQ(DepthRamp(-3.0), DepthRamp(0.0));
  EXPECT_EQ(DepthRamp(7.0), DepthRamp(1.0));
  EXPECT_EQ(DepthRamp(std::nan("")), DepthRamp(0.0));
}

TEST(VisualizeTest, ColorizeDepthOrdersByDistanceAndMarksSkyAndInvalid) {
  // A row of 200 depths from 1 m to 20.9 m, then sky and two invalid pixels.
  constexpr int kFinite = 200;
  DepthMap depth(kFinite + 3, 1, 1);
  for (int x = 0; x < kFinite; ++x) depth.at(x, 0) = 1.0f + 0.1f * static_cast<float>(x);
  depth.at(kFinite, 0) = std::numeric_limits<float>::infinity();
  depth.at(kFinite + 1, 0) = std::numeric_limits<float>::quiet_NaN();
  depth.at(kFinite + 2, 0) = 0.0f;
  const ImageF vis = ColorizeDepth(depth);
  ASSERT_EQ(vis.width(), kFinite + 3);
  ASSERT_EQ(vis.channels(), 3);
  // Darker with distance; strictly between the 2nd and 98th percentiles (clamped outside).
  for (int x = 1; x < kFinite; ++x) {
    const float here = Luma(PixelOf(vis, x, 0)), before = Luma(PixelOf(vis, x - 1, 0));
    EXPECT_LE(here, before) << "x = " << x;
    if (x > 5 && x < kFinite - 5) {
      EXPECT_LT(here, before) << "x = " << x;
    }
  }
  EXPECT_EQ(PixelOf(vis, 0, 0), DepthRamp(0.0));            // The nearest is at the near end.
  EXPECT_EQ(PixelOf(vis, kFinite - 1, 0), DepthRamp(1.0));  // The farthest at the far end.
  EXPECT_EQ(PixelOf(vis, kFinite, 0), (Rgb{0.0f, 0.0f, 0.0f}));
  EXPECT_EQ(PixelOf(vis, kFinite + 1, 0), PixelOf(vis, kFinite + 2, 0));
  EXPECT_GT(Luma(PixelOf(vis, kFinite + 1, 0)), 0.0f);
}

TEST(VisualizeTest, ColorizeDepthOfAnAllSkyMapIsBlack) {
  const DepthMap sky(4, 2, 1, std::numeric_limits<float>::infinity());
  const ImageF vis = ColorizeDepth(sky);
  for (float v : vis.values()) EXPECT_EQ(v, 0.0f);
}

TEST(VisualizeTest, EveryClassHasItsOwnColour) {
  std::set<Rgb> colours;
  LabelMap labels(kNumSemanticClasses + 1, 1, 1);
  for (int c = 0; c <= kNumSemanticClasses; ++c) labels.at(c, 0) = static_cast<uint8_t>(c);
  const ImageF vis = ColorizeLabels(labels);
  for (int c = 0; c <= kNumSemanticClasses; ++c) {
    EXPECT_EQ(PixelOf(vis, c, 0), LabelColor(static_cast<uint8_t>(c)));
    colours.insert(PixelOf(vis, c, 0));
  }
  EXPECT_EQ(colours.size(), static_cast<size_t>(kNumSemanticClasses) + 1);
}

TEST(VisualizeTest, GreyImageClampsAndZeroesNan) {
  ImageF p(4, 1, 1);
  p.at(0, 0) = -1.0f;
  p.at(1, 0) = 0.25f;
  p.at(2, 0) = 3.0f;
  p.at(3, 0) = std::nanf("");
  const ImageF g = GreyImage(p);
  EXPECT_EQ(PixelOf(g, 0, 0), (Rgb{0.0f, 0.0f, 0.0f}));
  EXPECT_EQ(PixelOf(g, 1, 0), (Rgb{0.25f, 0.25f, 0.25f}));
  EXPECT_EQ(PixelOf(g, 2, 0), (Rgb{1.0f, 1.0f, 1.0f}));
  EXPECT_EQ(PixelOf(g, 3, 0), (Rgb{0.0f, 0.0f, 0.0f}));
}

TEST(VisualizeTest, PaintMaskPaintsMaskedPixelsAndDimsTheRest) {
  const ImageF base(3, 2, 3, 0.8f);
  ImageU8 mask(3, 2, 1, 0);
  mask.at(1, 1) = 255;
  const ImageF out = PaintMask(base, mask, {1.0f, 0.0f, 0.5f}, 0.5f);
  EXPECT_EQ(PixelOf(out, 1, 1), (Rgb{1.0f, 0.0f, 0.5f}));
  EXPECT_EQ(PixelOf(out, 0, 0), (Rgb{0.4f, 0.4f, 0.4f}));
  EXPECT_EQ(PixelOf(out, 2, 1), (Rgb{0.4f, 0.4f, 0.4f}));
}

TEST(VisualizeTest, DilateMaskGrowsASquareAndWrapsTheSeam) {
  ImageU8 mask(8, 6, 1, 0);
  mask.at(0, 2) = 1;  // On the seam: the dilation reaches the last column.
  const ImageU8 grown = DilateMask(mask, 1);
  int count = 0;
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      const bool inside = (x == 7 || x <= 1) && y >= 1 && y <= 3;
      EXPECT_EQ(grown.at(x, y), inside ? 255 : 0) << x << "," << y;
      count += grown.at(x, y) != 0;
    }
  }
  EXPECT_EQ(count, 9);
  EXPECT_EQ(DilateMask(mask, 0).values(), mask.values());
  EXPECT_THROW(DilateMask(mask, -1), Error);
}

TEST(VisualizeTest, ContactSheetPlacesTilesRowMajorInsideTheGutter) {
  // Three flat tiles of different sizes and colours, two columns of 8 x 4 tiles.
  const std::vector<ImageF> tiles{ImageF(16, 8, 3, 0.1f), ImageF(4, 2, 3, 0.5f),
                                  ImageF(32, 16, 3, 0.9f)};
  const ImageF sheet = ContactSheet(tiles, 2, 8, 4);
  const int g = kSheetGutterPx;
  ASSERT_EQ(sheet.width(), g + 2 * (8 + g));
  ASSERT_EQ(sheet.height(), g + 2 * (4 + g));
  const auto at = [&](int x, int y) { return sheet.at(x, y); };
  EXPECT_NEAR(at(g, g), 0.1f, 1e-6);                            // Tile 1, top left.
  EXPECT_NEAR(at(g + 7, g + 3), 0.1f, 1e-6);                    // Tile 1, bottom right.
  EXPECT_NEAR(at(2 * g + 8, g), 0.5f, 1e-6);                    // Tile 2 (upsampled), right of it.
  EXPECT_NEAR(at(g, 2 * g + 4), 0.9f, 1e-6);                    // Tile 3, second row.
  EXPECT_NEAR(at(0, 0), 32.0f / 255.0f, 1e-6);                  // Outer gutter.
  EXPECT_NEAR(at(g + 8, g), 32.0f / 255.0f, 1e-6);              // Gutter between tiles 1 and 2.
  EXPECT_NEAR(at(2 * g + 8, 2 * g + 4), 32.0f / 255.0f, 1e-6);  // The empty fourth slot.
}

TEST(VisualizeTest, ContactSheetRejectsNothingToShow) {
  EXPECT_THROW(ContactSheet({}, 2, 8, 4), Error);
  EXPECT_THROW(ContactSheet({ImageF(4, 2, 3)}, 0, 8, 4), Error);
  EXPECT_THROW(ContactSheet({ImageF(4, 2, 3)}, 1, 0, 4), Error);
}

}  // namespace
}  // namespace eyelevel
