#include "eyelevel/export/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include <opencv2/imgcodecs.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

// A photograph-like RGB test image: gradients and a slow sine with a little sensor noise.
ImageU8 PhotoLikeImage(int w, int h) {
  ImageU8 image(w, h, 3);
  uint32_t state = 12345;
  auto noise = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<int>(state >> 29) - 4;  // -4..3
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int v[3] = {200 * x / (w - 1) + 20, 200 * y / (h - 1) + 20,
                        static_cast<int>(128 + 90 * std::sin(0.1 * x + 0.07 * y))};
      for (int c = 0; c < 3; ++c) image.at(x, y, c) = static_cast<uint8_t>(v[c] + noise());
    }
  }
  return image;
}

// The RGB image `bytes` decode to (OpenCV reads BGR).
ImageU8 Decode(const std::vector<unsigned char>& bytes) {
  const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8UC1,
                        const_cast<unsigned char*>(bytes.data()));
  const cv::Mat bgr = cv::imdecode(encoded, cv::IMREAD_COLOR);
  EXPECT_FALSE(bgr.empty());
  ImageU8 rgb(bgr.cols, bgr.rows, 3);
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      rgb.at(x, y, 0) = p[2], rgb.at(x, y, 1) = p[1], rgb.at(x, y, 2) = p[0];
    }
  }
  return rgb;
}

double PsnrDb(const ImageU8& a, const ImageU8& b) {
  double sum = 0.0;
  for (size_t i = 0; i < a.values().size(); ++i) {
    const double d = static_cast<double>(a.values()[i]) - b.values()[i];
    sum += d * d;
  }
  const double mse = sum / static_cast<double>(a.values().size());
  return mse == 0.0 ? std::numeric_limits<double>::infinity()
                    : 10.0 * std::log10(255.0 * 255.0 / mse);
}

TEST(TextureTest, FillingKeepsKnownTexelsAndSpreadsTheNearestColoursIntoTheRest) {
  const int w = 64, h = 32;
  ImageU8 texture(w, h, 3, 0);
  ImageU8 known(w, h, 1, 0);
  // A red island at the left border and a blue one in the middle.
  for (int y = 12; y < 20; ++y) {
    for (int x = 0; x < 3; ++x) {
      known.at(x, y) = 1;
      texture.at(x, y, 0) = 200;
    }
    for (int x = 30; x < 34; ++x) {
      known.at(x, y) = 1;
      texture.at(x, y, 2) = 200;
    }
  }
  const ImageU8 before = texture;
  FillEmptyTexels(texture, known);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t* p = texture.pixel(x, y);
      if (known.at(x, y)) {
        EXPECT_EQ(p[0], before.at(x, y, 0));
        EXPECT_EQ(p[2], before.at(x, y, 2));
        continue;
      }
      // Every filled texel mixes the two islands' colours: red + blue about 200, no green.
      EXPECT_NEAR(p[0] + p[2], 200, 2) << x << "," << y;
      EXPECT_EQ(p[1], 0);
    }
  }
  // Next to an island its own colour wins, also across the seam at x = 0.
  EXPECT_GT(texture.at(w - 1, 16, 0), texture.at(w - 1, 16, 2));
  EXPECT_GT(texture.at(1, 21, 0), texture.at(1, 21, 2));
  EXPECT_GT(texture.at(29, 16, 2), texture.at(29, 16, 0));
  EXPECT_GT(texture.at(35, 16, 2), texture.at(35, 16, 0));
  // Nothing known, or nothing missing: unchanged.
  ImageU8 empty(8, 4, 3, 7);
  FillEmptyTexels(empty, ImageU8(8, 4, 1, 0));
  for (uint8_t v : empty.values()) EXPECT_EQ(v, 7);
}

TEST(TextureTest, TheSizeCapKeepsTheAspectAndLeavesSmallTexturesAlone) {
  EXPECT_EQ(CappedTextureSize(8192, 4096, 4096), std::make_pair(4096, 2048));
  EXPECT_EQ(CappedTextureSize(6000, 3000, 4096), std::make_pair(4096, 2048));
  EXPECT_EQ(CappedTextureSize(5000, 2500, 3000), std::make_pair(3000, 1500));
  EXPECT_EQ(CappedTextureSize(1024, 512, 4096), std::make_pair(1024, 512));
  EXPECT_EQ(CappedTextureSize(4096, 2048, 4096), std::make_pair(4096, 2048));
  EXPECT_EQ(CappedTextureSize(4000, 1, 100), std::make_pair(100, 1));

  // Halving averages 2 x 2 blocks: a one-texel checkerboard of 0 and 200 becomes flat 100.
  ImageU8 checker(64, 32, 3);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      for (int c = 0; c < 3; ++c) checker.at(x, y, c) = (x + y) % 2 ? 200 : 0;
    }
  }
  const ImageU8 half = CapTextureSize(checker, 32);
  ASSERT_EQ(half.width(), 32);
  ASSERT_EQ(half.height(), 16);
  ASSERT_EQ(half.channels(), 3);
  for (uint8_t v : half.values()) EXPECT_EQ(v, 100);
  const ImageU8 same = CapTextureSize(checker, 64);
  EXPECT_EQ(same.values(), checker.values());
}

TEST(TextureTest, PngIsLosslessAndJpegDecodesCloseToTheOriginalAndSmaller) {
  const ImageU8 image = PhotoLikeImage(256, 128);
  TextureOptions options;
  options.format = TextureFormat::kPng;
  const EncodedTexture png = EncodeTexture(image, options);
  EXPECT_EQ(png.mime_type, "image/png");
  EXPECT_EQ(Decode(png.bytes).values(), image.values());

  options = TextureOptions{};
  EXPECT_EQ(options.format, TextureFormat::kJpeg);  // The default.
  const EncodedTexture jpeg = EncodeTexture(image, options);
  EXPECT_EQ(jpeg.mime_type, "image/jpeg");
  ASSERT_GE(jpeg.bytes.size(), 2u);
  EXPECT_EQ(jpeg.bytes[0], 0xFF);  // SOI marker.
  EXPECT_EQ(jpeg.bytes[1], 0xD8);
  const ImageU8 decoded = Decode(jpeg.bytes);
  ASSERT_EQ(decoded.width(), 256);
  ASSERT_EQ(decoded.height(), 128);
  EXPECT_GT(PsnrDb(decoded, image), 38.0);
  EXPECT_LT(jpeg.bytes.size(), png.bytes.size());
  // Lower quality, fewer bytes.
  options.jpeg_quality = 40;
  EXPECT_LT(EncodeTexture(image, options).bytes.size(), jpeg.bytes.size());
}

TEST(TextureTest, FormatsAndBadOptionsAreNamed) {
  EXPECT_EQ(ParseTextureFormat("png"), TextureFormat::kPng);
  EXPECT_EQ(ParseTextureFormat("jpeg"), TextureFormat::kJpeg);
  EXPECT_EQ(ParseTextureFormat("jpg"), TextureFormat::kJpeg);
  EXPECT_EQ(TextureFormatName(TextureFormat::kJpeg), "jpeg");
  EXPECT_NE(ErrorMessage([] { ParseTextureFormat("ktx2"); }).find("--texture-format"),
            std::string::npos);
  TextureOptions options;
  options.Check();
  options.max_size = 8;
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("--max-texture"), std::string::npos);
  options = TextureOptions{};
  options.jpeg_quality = 0;
  EXPECT_NE(ErrorMessage([&] { options.Check(); }).find("--texture-quality"), std::string::npos);
}

}  // namespace
}  // namespace eyelevel
