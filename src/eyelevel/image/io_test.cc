#include "eyelevel/image/io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// A message is one line that names the file.
::testing::Matcher<std::string> OneLineNaming(const fs::path& path) {
  return AllOf(HasSubstr(path.string()), Not(HasSubstr("\n")));
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// An 8-bit-exact sRGB test pattern: every value is k / 255 with k varying per pixel and channel.
ColorImage Pattern8(int width, int height) {
  ColorImage image;
  image.rgb = ImageF(width, height, 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < 3; ++c) {
        const int k = (x * 37 + y * 11 + c * 101) % 256;
        image.rgb.at(x, y, c) = static_cast<float>(k) / 255.0f;
      }
    }
  }
  return image;
}

// A smooth image that JPEG compresses well.
ColorImage SmoothPattern(int width, int height) {
  ColorImage image;
  image.rgb = ImageF(width, height, 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.rgb.at(x, y, 0) = static_cast<float>(x) / static_cast<float>(width - 1);
      image.rgb.at(x, y, 1) = static_cast<float>(y) / static_cast<float>(height - 1);
      image.rgb.at(x, y, 2) = 0.5f;
    }
  }
  return image;
}

// Depth options that read integer files in `units`.
DepthReadOptions WithUnits(DepthUnits units) {
  DepthReadOptions options;
  options.units = units;
  return options;
}

// Each test gets its own fresh temporary folder, removed afterwards.
class IoTest : public ::testing::Test {
 protected:
  fs::path Path(const std::string& name) const { return temp_ / name; }
  std::set<std::string> Entries() const { return temp_.Entries(); }

  TempDir temp_{"eyelevel_io_test_"};
  const fs::path& dir_ = temp_.path();
};

// sRGB transfer functions.

TEST(SrgbTest, MatchesPublishedValues) {
  EXPECT_NEAR(LinearToSrgb(0.5f), 0.7353570f, 1e-6f);
  EXPECT_NEAR(SrgbToLinear(0.5f), 0.2140411f, 1e-6f);
  EXPECT_NEAR(SrgbToLinear(128.0f / 255.0f), 0.2158605f, 1e-6f);
  EXPECT_NEAR(LinearToSrgb(0.18f), 0.4613561f, 1e-6f);
  EXPECT_FLOAT_EQ(SrgbToLinear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(LinearToSrgb(0.0f), 0.0f);
  EXPECT_NEAR(SrgbToLinear(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(LinearToSrgb(1.0f), 1.0f, 1e-6f);
}

TEST(SrgbTest, LinearSegmentBelowBreakpoints) {
  // Below 0.04045 (sRGB) / 0.0031308 (linear) the curve is the straight line of slope 12.92.
  EXPECT_FLOAT_EQ(SrgbToLinear(0.02f), 0.02f / 12.92f);
  EXPECT_FLOAT_EQ(LinearToSrgb(0.001f), 0.001f * 12.92f);
  EXPECT_NEAR(SrgbToLinear(0.04045f), 0.0031308f, 1e-7f);
  EXPECT_NEAR(LinearToSrgb(0.0031308f), 0.04045f, 1e-6f);
}

TEST(SrgbTest, ContinuousAtBreakpoints) {
  const float s = 0.04045f;
  EXPECT_NEAR(SrgbToLinear(std::nextafter(s, 1.0f)), SrgbToLinear(s), 1e-6f);
  EXPECT_NEAR(SrgbToLinear(s + 1e-4f), SrgbToLinear(s) + 1e-4f / 12.92f, 1e-6f);
  const float l = 0.0031308f;
  EXPECT_NEAR(LinearToSrgb(std::nextafter(l, 1.0f)), LinearToSrgb(l), 1e-6f);
  EXPECT_NEAR(LinearToSrgb(l + 1e-6f), LinearToSrgb(l) + 12.92f * 1e-6f, 1e-6f);
}

TEST(SrgbTest, RoundTripsAndIsMonotonic) {
  float previous_linear = -1.0f;
  float previous_srgb = -1.0f;
  for (int i = 0; i <= 10000; ++i) {
    const float v = static_cast<float>(i) / 10000.0f;
    EXPECT_NEAR(SrgbToLinear(LinearToSrgb(v)), v, 2e-6f) << "v = " << v;
    EXPECT_NEAR(LinearToSrgb(SrgbToLinear(v)), v, 2e-6f) << "v = " << v;
    EXPECT_GT(SrgbToLinear(v), previous_linear) << "v = " << v;
    EXPECT_GT(LinearToSrgb(v), previous_srgb) << "v = " << v;
    previous_linear = SrgbToLinear(v);
    previous_srgb = LinearToSrgb(v);
  }
}

TEST(ConvertEncodingTest, ConvertsEveryValueAndLeavesInputAlone) {
  const ColorImage srgb = Pattern8(9, 4);
  const ColorImage linear = ConvertEncoding(srgb, ColorEncoding::kLinear);
  EXPECT_EQ(linear.encoding, ColorEncoding::kLinear);
  EXPECT_EQ(srgb.encoding, ColorEncoding::kSrgb);
  ASSERT_TRUE(linear.rgb.SameShape(srgb.rgb));
  for (size_t i = 0; i < srgb.rgb.values().size(); ++i) {
    EXPECT_FLOAT_EQ(linear.rgb.values()[i], SrgbToLinear(srgb.rgb.values()[i])) << "i = " << i;
  }
  const ColorImage back = ConvertEncoding(linear, ColorEncoding::kSrgb);
  EXPECT_EQ(back.encoding, ColorEncoding::kSrgb);
  for (size_t i = 0; i < srgb.rgb.values().size(); ++i) {
    EXPECT_NEAR(back.rgb.values()[i], srgb.rgb.values()[i], 2e-6f) << "i = " << i;
  }
}

TEST(ConvertEncodingTest, SameEncodingIsACopy) {
  const ColorImage srgb = Pattern8(5, 3);
  const ColorImage same = ConvertEncoding(srgb, ColorEncoding::kSrgb);
  EXPECT_EQ(same.encoding, ColorEncoding::kSrgb);
  EXPECT_EQ(same.rgb.values(), srgb.rgb.values());
}

TEST(ParseDepthUnitsTest, ParsesKnownNamesAndRejectsOthers) {
  EXPECT_EQ(ParseDepthUnits("mm"), DepthUnits::kMillimetres);
  EXPECT_EQ(ParseDepthUnits("stanford"), DepthUnits::kStanford);
  EXPECT_EQ(ParseDepthUnits("m"), DepthUnits::kMetres);
  EXPECT_THAT(ErrorMessage([] { ParseDepthUnits("feet"); }), HasSubstr("feet"));
  EXPECT_THAT(ErrorMessage([] { ParseDepthUnits(""); }), HasSubstr("mm"));
}

// Colour images.

TEST_F(IoTest, Png8RoundTripIsExact) {
  const fs::path path = Path("colour.png");
  const ColorImage image = Pattern8(13, 7);
  WriteColor(path, image);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_8UC3);
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kSrgb);
  ASSERT_TRUE(read.rgb.SameShape(image.rgb));
  for (size_t i = 0; i < image.rgb.values().size(); ++i) {
    EXPECT_EQ(read.rgb.values()[i], image.rgb.values()[i]) << "i = " << i;
  }
  EXPECT_EQ(Entries(), std::set<std::string>{"colour.png"});
}

TEST_F(IoTest, ChannelOrderIsRgbInMemory) {
  // Written red must be stored as red (OpenCV's BGR index 2) and read back as red.
  const fs::path path = Path("red.png");
  ColorImage red;
  red.rgb = ImageF(2, 1, 3);
  red.rgb.at(0, 0, 0) = 1.0f;
  red.rgb.at(1, 0, 2) = 1.0f;  // Blue.
  WriteColor(path, red);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(raw.empty());
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 1), cv::Vec3b(255, 0, 0));

  const fs::path green_path = Path("green.png");
  cv::Mat green(1, 1, CV_8UC3, cv::Scalar(10, 200, 30));  // B, G, R.
  ASSERT_TRUE(cv::imwrite(green_path.string(), green));
  const ColorImage read = ReadColor(green_path);
  EXPECT_EQ(read.rgb.at(0, 0, 0), 30.0f / 255.0f);
  EXPECT_EQ(read.rgb.at(0, 0, 1), 200.0f / 255.0f);
  EXPECT_EQ(read.rgb.at(0, 0, 2), 10.0f / 255.0f);
}

TEST_F(IoTest, Png16RoundTripIsExactTo65535) {
  const fs::path path = Path("deep.png");
  ColorImage image;
  image.rgb = ImageF(32, 8, 3);
  for (size_t i = 0; i < image.rgb.values().size(); ++i) {
    const uint32_t k = static_cast<uint32_t>((i * 7919 + 13) % 65536);
    image.rgb.values()[i] = static_cast<float>(k) / 65535.0f;
  }
  image.rgb.values()[0] = 0.0f;
  image.rgb.values()[1] = 1.0f;
  image.rgb.values()[2] = 1.0f / 65535.0f;
  WriteColor(path, image, /*sixteen_bit=*/true);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_16UC3);
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kSrgb);
  ASSERT_TRUE(read.rgb.SameShape(image.rgb));
  for (size_t i = 0; i < image.rgb.values().size(); ++i) {
    EXPECT_NEAR(read.rgb.values()[i], image.rgb.values()[i], 0.25f / 65535.0f) << "i = " << i;
  }
}

TEST_F(IoTest, IntegerWritesRoundToNearestAndClamp) {
  const fs::path path = Path("clamp.png");
  ColorImage image;
  image.rgb = ImageF(2, 1, 3);
  const float values[6] = {10.4f / 255.0f, 10.6f / 255.0f, -0.3f,
                           1.5f,           kNan,           0.5f / 255.0f - 1e-4f};
  for (int i = 0; i < 6; ++i) image.rgb.values()[i] = values[i];
  WriteColor(path, image);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_8UC3);
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 11, 10));  // B = -0.3, G, R.
  EXPECT_EQ(raw.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 255));  // B = tiny, G = NaN, R = 1.5.
}

TEST_F(IoTest, LinearImageIsEncodedToSrgbForPng) {
  const fs::path path = Path("linear.png");
  ColorImage image;
  image.encoding = ColorEncoding::kLinear;
  image.rgb = ImageF(1, 1, 3);
  image.rgb.at(0, 0, 0) = 0.18f;  // sRGB 0.461356 -> code 117.65 -> 118.
  image.rgb.at(0, 0, 1) = 1.0f;
  image.rgb.at(0, 0, 2) = 4.0f;  // Over-range light clamps to white.
  WriteColor(path, image);
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kSrgb);
  EXPECT_EQ(read.rgb.at(0, 0, 0), 118.0f / 255.0f);
  EXPECT_EQ(read.rgb.at(0, 0, 1), 1.0f);
  EXPECT_EQ(read.rgb.at(0, 0, 2), 1.0f);
}

TEST_F(IoTest, JpegRoundTripIsClose) {
  for (const std::string name : {"photo.jpg", "photo.jpeg", "PHOTO.JPG"}) {
    const fs::path path = Path(name);
    const ColorImage image = SmoothPattern(64, 32);
    WriteColor(path, image, false, 95);
    EXPECT_EQ(ReadBytes(path).substr(0, 3), std::string("\xFF\xD8\xFF")) << name;
    const ColorImage read = ReadColor(path);
    EXPECT_EQ(read.encoding, ColorEncoding::kSrgb);
    ASSERT_TRUE(read.rgb.SameShape(image.rgb));
    double sum = 0.0;
    float max_error = 0.0f;
    for (size_t i = 0; i < image.rgb.values().size(); ++i) {
      const float error = std::abs(read.rgb.values()[i] - image.rgb.values()[i]);
      sum += error;
      max_error = std::max(max_error, error);
    }
    EXPECT_LT(sum / static_cast<double>(image.rgb.values().size()), 0.01) << name;
    EXPECT_LT(max_error, 0.08f) << name;
  }
}

TEST_F(IoTest, JpegQualityIsPassedToTheEncoder) {
  ColorImage image = Pattern8(64, 64);  // Noisy: size depends strongly on quality.
  WriteColor(Path("low.jpg"), image, false, 10);
  WriteColor(Path("high.jpg"), image, false, 98);
  EXPECT_LT(fs::file_size(Path("low.jpg")) * 2, fs::file_size(Path("high.jpg")));
}

TEST_F(IoTest, JpegRejectsSixteenBitAndBadQuality) {
  const ColorImage image = Pattern8(4, 4);
  const fs::path path = Path("bad.jpg");
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, image, true); }), OneLineNaming(path));
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, image, false, 0); }), OneLineNaming(path));
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, image, false, 101); }), OneLineNaming(path));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(IoTest, ExrColourRoundTripIsExactAndLinear) {
  const fs::path path = Path("light.exr");
  ColorImage image;
  image.encoding = ColorEncoding::kLinear;
  image.rgb = ImageF(3, 2, 3);
  const float values[18] = {0.0f, 1e-3f, 0.5f,  1.0f,   2.5f,  100.0f, -0.25f, 0.123456f, 7.0f,
                            3e4f, 1e-6f, 0.75f, 0.333f, 12.0f, 0.01f,  0.2f,   0.4f,      0.6f};
  for (int i = 0; i < 18; ++i) image.rgb.values()[i] = values[i];
  WriteColor(path, image);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_32FC3);
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kLinear);
  ASSERT_TRUE(read.rgb.SameShape(image.rgb));
  for (int i = 0; i < 18; ++i) EXPECT_EQ(read.rgb.values()[i], values[i]) << "i = " << i;
}

TEST_F(IoTest, SrgbImageIsLinearisedForExr) {
  const fs::path path = Path("from_srgb.exr");
  ColorImage image;
  image.rgb = ImageF(1, 1, 3, 0.5f);
  WriteColor(path, image);
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kLinear);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(read.rgb.at(0, 0, c), 0.2140411f, 1e-6f);
}

TEST_F(IoTest, ReadsGreyAsRgbAndDropsAlpha) {
  const fs::path grey_path = Path("grey.png");
  cv::Mat grey(2, 3, CV_8UC1);
  for (int i = 0; i < 6; ++i) grey.data[i] = static_cast<uint8_t>(40 * i);
  ASSERT_TRUE(cv::imwrite(grey_path.string(), grey));
  const ColorImage g = ReadColor(grey_path);
  ASSERT_EQ(g.rgb.channels(), 3);
  ASSERT_EQ(g.rgb.width(), 3);
  ASSERT_EQ(g.rgb.height(), 2);
  for (int i = 0; i < 6; ++i) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(g.rgb.at(i % 3, i / 3, c), static_cast<float>(40 * i) / 255.0f) << i;
    }
  }

  const fs::path alpha_path = Path("alpha.png");
  cv::Mat bgra(1, 2, CV_8UC4);
  bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(1, 2, 3, 0);
  bgra.at<cv::Vec4b>(0, 1) = cv::Vec4b(250, 128, 7, 255);
  ASSERT_TRUE(cv::imwrite(alpha_path.string(), bgra));
  const ColorImage a = ReadColor(alpha_path);
  ASSERT_EQ(a.rgb.channels(), 3);
  EXPECT_EQ(a.rgb.at(0, 0, 0), 3.0f / 255.0f);
  EXPECT_EQ(a.rgb.at(0, 0, 2), 1.0f / 255.0f);
  EXPECT_EQ(a.rgb.at(1, 0, 0), 7.0f / 255.0f);
  EXPECT_EQ(a.rgb.at(1, 0, 1), 128.0f / 255.0f);
  EXPECT_EQ(a.rgb.at(1, 0, 2), 250.0f / 255.0f);
}

TEST_F(IoTest, ReadsLosslessWebp) {
  const fs::path path = Path("image.webp");
  cv::Mat bgr(4, 5, CV_8UC3);
  for (int i = 0; i < 60; ++i) bgr.data[i] = static_cast<uint8_t>(i * 4);
  ASSERT_TRUE(cv::imwrite(path.string(), bgr, {cv::IMWRITE_WEBP_QUALITY, 101}));
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kSrgb);
  ASSERT_EQ(read.rgb.width(), 5);
  ASSERT_EQ(read.rgb.height(), 4);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 5; ++x) {
      const cv::Vec3b px = bgr.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(read.rgb.at(x, y, c), static_cast<float>(px[2 - c]) / 255.0f) << x << "," << y;
      }
    }
  }
}

TEST_F(IoTest, ReadsTiff8And16BitAndFloat) {
  cv::Mat u8(2, 2, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat u16(2, 2, CV_16UC3, cv::Scalar(1000, 20000, 65535));
  cv::Mat f32(2, 2, CV_32FC3, cv::Scalar(0.25, 1.5, 8.0));
  ASSERT_TRUE(cv::imwrite(Path("u8.tif").string(), u8));
  ASSERT_TRUE(cv::imwrite(Path("u16.tiff").string(), u16));
  // Uncompressed: OpenCV's default for float RGB TIFF is the lossy SGILOG encoding.
  ASSERT_TRUE(cv::imwrite(Path("f32.tif").string(), f32, {cv::IMWRITE_TIFF_COMPRESSION, 1}));

  const ColorImage a = ReadColor(Path("u8.tif"));
  EXPECT_EQ(a.encoding, ColorEncoding::kSrgb);
  EXPECT_EQ(a.rgb.at(1, 1, 0), 30.0f / 255.0f);
  EXPECT_EQ(a.rgb.at(1, 1, 2), 10.0f / 255.0f);

  const ColorImage b = ReadColor(Path("u16.tiff"));
  EXPECT_EQ(b.encoding, ColorEncoding::kSrgb);
  EXPECT_EQ(b.rgb.at(0, 1, 0), 1.0f);
  EXPECT_EQ(b.rgb.at(0, 1, 1), 20000.0f / 65535.0f);
  EXPECT_EQ(b.rgb.at(0, 1, 2), 1000.0f / 65535.0f);

  const ColorImage c = ReadColor(Path("f32.tif"));
  EXPECT_EQ(c.encoding, ColorEncoding::kLinear);
  EXPECT_EQ(c.rgb.at(1, 0, 0), 8.0f);
  EXPECT_EQ(c.rgb.at(1, 0, 1), 1.5f);
  EXPECT_EQ(c.rgb.at(1, 0, 2), 0.25f);
}

TEST_F(IoTest, ReadsRadianceHdrAsLinear) {
  const fs::path path = Path("sky.hdr");
  cv::Mat bgr(2, 3, CV_32FC3);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      const float base = 0.1f + static_cast<float>(10 * y + x);
      bgr.at<cv::Vec3f>(y, x) = cv::Vec3f(base, 2.0f * base, 3.0f * base);  // B, G, R.
    }
  }
  ASSERT_TRUE(cv::imwrite(path.string(), bgr));
  const ColorImage read = ReadColor(path);
  EXPECT_EQ(read.encoding, ColorEncoding::kLinear);
  ASSERT_EQ(read.rgb.width(), 3);
  ASSERT_EQ(read.rgb.height(), 2);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      const cv::Vec3f px = bgr.at<cv::Vec3f>(y, x);
      const float tolerance = 0.01f * px[2];  // RGBE keeps 8 bits below the shared exponent.
      EXPECT_NEAR(read.rgb.at(x, y, 0), px[2], tolerance) << x << "," << y;
      EXPECT_NEAR(read.rgb.at(x, y, 1), px[1], tolerance) << x << "," << y;
      EXPECT_NEAR(read.rgb.at(x, y, 2), px[0], tolerance) << x << "," << y;
    }
  }
}

TEST_F(IoTest, UnknownOutputExtensionIsRejected) {
  const ColorImage image = Pattern8(2, 2);
  for (const std::string name : {"out.bmp", "out.gif", "out"}) {
    const fs::path path = Path(name);
    EXPECT_THAT(ErrorMessage([&] { WriteColor(path, image); }), OneLineNaming(path)) << name;
  }
  EXPECT_THAT(ErrorMessage([&] { WriteColor(Path("x.bmp"), image); }), HasSubstr(".bmp"));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(IoTest, WebpAndTiffOutputs) {
  const ColorImage image = Pattern8(16, 8);
  WriteColor(Path("a.tif"), image);
  WriteColor(Path("a16.tiff"), image, true);
  WriteColor(Path("a.webp"), image, false, 100);
  EXPECT_EQ(cv::imread(Path("a.tif").string(), cv::IMREAD_UNCHANGED).type(), CV_8UC3);
  EXPECT_EQ(cv::imread(Path("a16.tiff").string(), cv::IMREAD_UNCHANGED).type(), CV_16UC3);
  for (const char* name : {"a.tif", "a16.tiff"}) {  // Lossless.
    const ColorImage read = ReadColor(Path(name));
    ASSERT_TRUE(read.rgb.SameShape(image.rgb)) << name;
    for (size_t i = 0; i < image.rgb.values().size(); ++i) {
      ASSERT_NEAR(read.rgb.values()[i], image.rgb.values()[i], 1e-6) << name << " " << i;
    }
  }
  const ColorImage webp = ReadColor(Path("a.webp"));
  ASSERT_TRUE(webp.rgb.SameShape(image.rgb));
  EXPECT_THAT(ErrorMessage([&] { WriteColor(Path("b.webp"), image, true); }),
              HasSubstr("8-bit only"));
  EXPECT_THAT(ErrorMessage([&] { WriteColor(Path("b.webp"), image, false, 0); }),
              HasSubstr("quality"));
}

TEST_F(IoTest, EmptyImageIsRejected) {
  const fs::path path = Path("empty.png");
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, ColorImage{}); }), OneLineNaming(path));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(IoTest, MissingInputIsAnError) {
  const fs::path path = Path("nothing_here.png");
  EXPECT_THAT(ErrorMessage([&] { ReadColor(path); }),
              AllOf(OneLineNaming(path), HasSubstr("does not exist")));
  EXPECT_THAT(ErrorMessage([&] { ReadDepth(path); }), OneLineNaming(path));
  EXPECT_THAT(ErrorMessage([&] { ReadLabels(path); }), OneLineNaming(path));
  EXPECT_THAT(ErrorMessage([&] { ReadMask(path); }), OneLineNaming(path));
}

TEST_F(IoTest, FolderAsInputIsAnError) {
  EXPECT_THAT(ErrorMessage([&] { ReadColor(dir_); }), OneLineNaming(dir_));
}

TEST_F(IoTest, CorruptInputIsAnError) {
  const fs::path garbage = Path("foo.png");
  WriteBytes(garbage, "this is not a PNG file, just some garbage bytes\x01\x02\x03");
  EXPECT_THAT(ErrorMessage([&] { ReadColor(garbage); }),
              AllOf(OneLineNaming(garbage), HasSubstr("cannot read image")));
  EXPECT_THAT(ErrorMessage([&] { ReadDepth(garbage); }),
              AllOf(OneLineNaming(garbage), HasSubstr("cannot read depth map")));
  EXPECT_THAT(ErrorMessage([&] { ReadLabels(garbage); }), OneLineNaming(garbage));
  EXPECT_THAT(ErrorMessage([&] { ReadMask(garbage); }), OneLineNaming(garbage));

  const fs::path empty = Path("empty.exr");
  WriteBytes(empty, "");
  EXPECT_THAT(ErrorMessage([&] { ReadColor(empty); }), OneLineNaming(empty));
  EXPECT_THAT(ErrorMessage([&] { ReadDepth(empty); }), OneLineNaming(empty));
}

TEST_F(IoTest, TruncatedInputIsAnError) {
  const fs::path path = Path("truncated.png");
  WriteColor(path, Pattern8(64, 64));
  const std::string bytes = ReadBytes(path);
  WriteBytes(path, bytes.substr(0, bytes.size() / 2));
  EXPECT_THAT(ErrorMessage([&] { ReadColor(path); }), OneLineNaming(path));
}

TEST_F(IoTest, GarbageBehindValidSignaturesNeverCrashes) {
  // Each reader must either decode something or throw eyelevel::Error; nothing else.
  std::string noise;
  for (int i = 0; i < 4096; ++i) noise += static_cast<char>((i * 2654435761u) >> 13);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"sig.png", std::string("\x89PNG\r\n\x1a\n", 8)},
      {"sig.jpg", std::string("\xFF\xD8\xFF\xE0", 4)},
      {"sig.exr", std::string("\x76\x2f\x31\x01\x02\x00\x00\x00", 8)},
      {"sig.tif", std::string("II*\0", 4)},
      {"sig.webp", std::string("RIFF\x10\0\0\0WEBPVP8 ", 16)},
      {"sig.hdr", std::string("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8 +X 8\n")},
  };
  for (const auto& [name, header] : files) {
    const fs::path path = Path(name);
    WriteBytes(path, header + noise);
    auto expect_no_crash = [&](auto&& read) {
      try {
        read();
      } catch (const Error& e) {
        EXPECT_THAT(std::string(e.what()), OneLineNaming(path));
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << ": unexpected exception " << e.what();
      }
    };
    expect_no_crash([&] { ReadColor(path); });
    expect_no_crash([&] { ReadDepth(path, DepthReadOptions{.scale = 1.0}); });
    expect_no_crash([&] { ReadLabels(path); });
    expect_no_crash([&] { ReadMask(path); });
  }
}

TEST_F(IoTest, MissingOutputFolderIsAnError) {
  const fs::path path = Path("no_such_folder") / "out.png";
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, Pattern8(2, 2)); }),
              AllOf(OneLineNaming(path), HasSubstr("does not exist")));
  const fs::path depth_path = Path("no_such_folder") / "depth.exr";
  EXPECT_THAT(ErrorMessage([&] { WriteDepth(depth_path, DepthMap(2, 2, 1, 1.0f)); }),
              OneLineNaming(depth_path));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(IoTest, SuccessfulWriteReplacesExistingFile) {
  const fs::path path = Path("out.png");
  WriteBytes(path, "old contents");
  WriteColor(path, Pattern8(3, 3));
  EXPECT_EQ(ReadColor(path).rgb.values(), Pattern8(3, 3).rgb.values());
  EXPECT_EQ(Entries(), std::set<std::string>{"out.png"});
}

TEST_F(IoTest, FailingEncoderKeepsExistingFileAndLeavesNoTemporary) {
  // JPEG cannot store images wider than 65500 pixels, so the encoder fails mid-write.
  const fs::path path = Path("wide.jpg");
  WriteBytes(path, "precious");
  ColorImage wide;
  wide.rgb = ImageF(70000, 1, 3, 0.5f);
  EXPECT_THAT(ErrorMessage([&] { WriteColor(path, wide); }), OneLineNaming(path));
  EXPECT_EQ(ReadBytes(path), "precious");
  EXPECT_EQ(Entries(), std::set<std::string>{"wide.jpg"});
}

// Depth maps.

TEST_F(IoTest, DepthExrRoundTripKeepsNanAndInf) {
  const fs::path path = Path("depth.exr");
  DepthMap depth(4, 2, 1);
  const float values[8] = {0.5f, 1234.5678f, 1e-3f, kNan, kInf, 3.0f, 0.1f, 42.25f};
  for (int i = 0; i < 8; ++i) depth.values()[i] = values[i];
  WriteDepth(path, depth);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_32FC1);
  const DepthMap read = ReadDepth(path);
  ASSERT_TRUE(read.SameShape(depth));
  for (int i = 0; i < 8; ++i) {
    if (std::isnan(values[i])) {
      EXPECT_TRUE(std::isnan(read.values()[i])) << "i = " << i;
    } else {
      EXPECT_EQ(read.values()[i], values[i]) << "i = " << i;
    }
  }
  EXPECT_EQ(Entries(), std::set<std::string>{"depth.exr"});
}

TEST_F(IoTest, DepthZeroNegativeAndMinusInfBecomeNan) {
  const fs::path path = Path("raw.exr");
  cv::Mat raw(1, 5, CV_32FC1);
  raw.at<float>(0, 0) = 0.0f;
  raw.at<float>(0, 1) = -1.0f;
  raw.at<float>(0, 2) = -kInf;
  raw.at<float>(0, 3) = 2.0f;
  raw.at<float>(0, 4) = kInf;
  ASSERT_TRUE(cv::imwrite(path.string(), raw));
  const DepthMap read = ReadDepth(path);
  EXPECT_TRUE(std::isnan(read.at(0, 0)));
  EXPECT_TRUE(std::isnan(read.at(1, 0)));
  EXPECT_TRUE(std::isnan(read.at(2, 0)));
  EXPECT_EQ(read.at(3, 0), 2.0f);
  EXPECT_EQ(read.at(4, 0), kInf);
}

TEST_F(IoTest, FloatDepthIsMetresTimesScale) {
  const fs::path path = Path("scaled.exr");
  DepthMap depth(2, 1, 1);
  depth.at(0, 0) = 2.0f;
  depth.at(1, 0) = kInf;
  WriteDepth(path, depth);
  // Units only apply to integer files; scale applies to every file.
  EXPECT_EQ(ReadDepth(path, WithUnits(DepthUnits::kStanford)).at(0, 0), 2.0f);
  const DepthMap scaled = ReadDepth(path, {.scale = 0.5});
  EXPECT_EQ(scaled.at(0, 0), 1.0f);
  EXPECT_EQ(scaled.at(1, 0), kInf);
}

TEST_F(IoTest, FloatTiffDepthIsMetres) {
  const fs::path path = Path("depth.tif");
  cv::Mat raw(1, 3, CV_32FC1);
  raw.at<float>(0, 0) = 1.25f;
  raw.at<float>(0, 1) = 0.0f;
  raw.at<float>(0, 2) = 77.5f;
  ASSERT_TRUE(cv::imwrite(path.string(), raw));
  const DepthMap read = ReadDepth(path);
  EXPECT_EQ(read.at(0, 0), 1.25f);
  EXPECT_TRUE(std::isnan(read.at(1, 0)));
  EXPECT_EQ(read.at(2, 0), 77.5f);
}

// Writes one row of 16-bit codes as a grey PNG (or TIFF, from the extension).
void WriteCodes16(const fs::path& path, const std::vector<uint16_t>& codes) {
  cv::Mat raw(1, static_cast<int>(codes.size()), CV_16UC1);
  for (size_t i = 0; i < codes.size(); ++i) raw.at<uint16_t>(0, static_cast<int>(i)) = codes[i];
  ASSERT_TRUE(cv::imwrite(path.string(), raw));
}

TEST_F(IoTest, Depth16BitDefaultsToMillimetres) {
  const fs::path path = Path("mm.png");
  WriteCodes16(path, {0, 1, 1500, 65535});
  const DepthMap read = ReadDepth(path);
  ASSERT_EQ(read.width(), 4);
  ASSERT_EQ(read.channels(), 1);
  EXPECT_TRUE(std::isnan(read.at(0, 0)));
  EXPECT_FLOAT_EQ(read.at(1, 0), 0.001f);
  EXPECT_FLOAT_EQ(read.at(2, 0), 1.5f);
  EXPECT_FLOAT_EQ(read.at(3, 0), 65.535f);
  EXPECT_FLOAT_EQ(ReadDepth(path, WithUnits(DepthUnits::kMillimetres)).at(2, 0), 1.5f);
}

TEST_F(IoTest, Depth16BitStanfordUnits) {
  const fs::path path = Path("stanford.png");
  WriteCodes16(path, {0, 512, 1024, 65534, 65535});
  const DepthMap read = ReadDepth(path, WithUnits(DepthUnits::kStanford));
  EXPECT_TRUE(std::isnan(read.at(0, 0)));
  EXPECT_EQ(read.at(1, 0), 1.0f);
  EXPECT_EQ(read.at(2, 0), 2.0f);
  EXPECT_FLOAT_EQ(read.at(3, 0), 65534.0f / 512.0f);
  EXPECT_TRUE(std::isnan(read.at(4, 0)));
}

TEST_F(IoTest, Depth16BitScaleOverridesUnits) {
  const fs::path path = Path("scale.png");
  WriteCodes16(path, {0, 1000, 65535});
  const DepthMap read = ReadDepth(path, {.units = DepthUnits::kStanford, .scale = 0.0025});
  EXPECT_TRUE(std::isnan(read.at(0, 0)));
  EXPECT_FLOAT_EQ(read.at(1, 0), 2.5f);
  EXPECT_FLOAT_EQ(read.at(2, 0), 65535.0f * 0.0025f);  // 65535 is only invalid for stanford.
  EXPECT_FLOAT_EQ(ReadDepth(path, WithUnits(DepthUnits::kMetres)).at(1, 0), 1000.0f);
}

TEST_F(IoTest, Depth16BitTiffUsesUnits) {
  const fs::path path = Path("depth16.tif");
  WriteCodes16(path, {2500, 0});
  const DepthMap read = ReadDepth(path);
  EXPECT_FLOAT_EQ(read.at(0, 0), 2.5f);
  EXPECT_TRUE(std::isnan(read.at(1, 0)));
}

TEST_F(IoTest, Depth8BitNeedsScale) {
  const fs::path path = Path("depth8.png");
  cv::Mat raw(1, 3, CV_8UC1);
  raw.at<uint8_t>(0, 0) = 0;
  raw.at<uint8_t>(0, 1) = 10;
  raw.at<uint8_t>(0, 2) = 255;
  ASSERT_TRUE(cv::imwrite(path.string(), raw));
  EXPECT_THAT(ErrorMessage([&] { ReadDepth(path); }),
              AllOf(OneLineNaming(path), HasSubstr("--depth-scale")));
  const DepthMap read = ReadDepth(path, {.scale = 0.1});
  EXPECT_TRUE(std::isnan(read.at(0, 0)));
  EXPECT_FLOAT_EQ(read.at(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(read.at(2, 0), 25.5f);

  const fs::path jpeg = Path("photo.jpg");
  WriteColor(jpeg, Pattern8(8, 8));
  EXPECT_THAT(ErrorMessage([&] { ReadDepth(jpeg); }), HasSubstr("--depth-scale"));
}

TEST_F(IoTest, MultiChannelDepthUsesFirstChannel) {
  const fs::path png = Path("rgb16.png");
  cv::Mat raw16(1, 1, CV_16UC3, cv::Scalar(100, 200, 300));  // B, G, R: R is the first channel.
  ASSERT_TRUE(cv::imwrite(png.string(), raw16));
  const DepthMap a = ReadDepth(png);
  ASSERT_EQ(a.channels(), 1);
  EXPECT_FLOAT_EQ(a.at(0, 0), 0.3f);

  const fs::path exr = Path("rgb.exr");
  cv::Mat raw32(1, 1, CV_32FC3, cv::Scalar(1.0, 2.0, 3.0));
  ASSERT_TRUE(cv::imwrite(exr.string(), raw32));
  const DepthMap b = ReadDepth(exr);
  ASSERT_EQ(b.channels(), 1);
  EXPECT_EQ(b.at(0, 0), 3.0f);
}

TEST_F(IoTest, InvalidDepthScaleIsRejected) {
  const fs::path path = Path("depth.exr");
  WriteDepth(path, DepthMap(1, 1, 1, 1.0f));
  for (const double scale : {0.0, -1.0, static_cast<double>(kNan), static_cast<double>(kInf)}) {
    EXPECT_THAT(ErrorMessage([&] { ReadDepth(path, {.scale = scale}); }), OneLineNaming(path))
        << scale;
  }
}

TEST_F(IoTest, WriteDepthNeedsExrAndData) {
  const fs::path png = Path("depth.png");
  EXPECT_THAT(ErrorMessage([&] { WriteDepth(png, DepthMap(2, 2, 1, 1.0f)); }),
              AllOf(OneLineNaming(png), HasSubstr(".exr")));
  const fs::path empty = Path("empty.exr");
  EXPECT_THAT(ErrorMessage([&] { WriteDepth(empty, DepthMap()); }), OneLineNaming(empty));
  EXPECT_TRUE(Entries().empty());
  // The extension check is case-insensitive.
  WriteDepth(Path("upper.EXR"), DepthMap(1, 1, 1, 4.0f));
  EXPECT_EQ(ReadDepth(Path("upper.EXR")).at(0, 0), 4.0f);
}

// Labels and masks.

TEST_F(IoTest, LabelsRoundTripExactly) {
  const fs::path path = Path("labels.png");
  LabelMap labels(12, 2, 1);
  for (int x = 0; x < 12; ++x) {
    labels.at(x, 0) = static_cast<uint8_t>(std::min(x, 10));
    labels.at(x, 1) = static_cast<uint8_t>(10 - std::min(x, 10));
  }
  WriteLabels(path, labels);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_8UC1);
  const LabelMap read = ReadLabels(path);
  ASSERT_TRUE(read.SameShape(labels));
  EXPECT_EQ(read.values(), labels.values());
  EXPECT_EQ(Entries(), std::set<std::string>{"labels.png"});
}

TEST_F(IoTest, LabelsOutsideTheClassesAreRefused) {
  for (const int value : {11, 200, 255}) {
    LabelMap labels(12, 2, 1, 3);
    labels.at(7, 1) = static_cast<uint8_t>(value);
    WriteLabels(Path("labels.png"), labels);
    EXPECT_THAT(ErrorMessage([&] { ReadLabels(Path("labels.png")); }),
                AllOf(HasSubstr("labels.png"), HasSubstr("value " + std::to_string(value)),
                      HasSubstr("pixel 7,1")));
  }
}

TEST_F(IoTest, LabelsAcceptGreyRgbButNotColour) {
  const fs::path grey = Path("grey_rgb.png");
  cv::Mat equal(1, 2, CV_8UC3);
  equal.at<cv::Vec3b>(0, 0) = cv::Vec3b(3, 3, 3);
  equal.at<cv::Vec3b>(0, 1) = cv::Vec3b(9, 9, 9);
  ASSERT_TRUE(cv::imwrite(grey.string(), equal));
  const LabelMap read = ReadLabels(grey);
  ASSERT_EQ(read.channels(), 1);
  EXPECT_EQ(read.at(0, 0), 3);
  EXPECT_EQ(read.at(1, 0), 9);

  const fs::path colour = Path("colour.png");
  cv::Mat different(1, 2, CV_8UC3, cv::Scalar(1, 1, 1));
  different.at<cv::Vec3b>(0, 1) = cv::Vec3b(1, 2, 1);
  ASSERT_TRUE(cv::imwrite(colour.string(), different));
  EXPECT_THAT(ErrorMessage([&] { ReadLabels(colour); }), OneLineNaming(colour));
}

TEST_F(IoTest, LabelsMustBe8Bit) {
  const fs::path path = Path("labels16.png");
  WriteCodes16(path, {1, 2, 3});
  EXPECT_THAT(ErrorMessage([&] { ReadLabels(path); }),
              AllOf(OneLineNaming(path), HasSubstr("8-bit")));
}

TEST_F(IoTest, LabelAndMaskWritersNeedPng) {
  const fs::path jpg = Path("labels.jpg");
  EXPECT_THAT(ErrorMessage([&] { WriteLabels(jpg, LabelMap(2, 2, 1, 1)); }), OneLineNaming(jpg));
  const fs::path exr = Path("mask.exr");
  EXPECT_THAT(ErrorMessage([&] { WriteMask(exr, ImageU8(2, 2, 1, 1)); }), OneLineNaming(exr));
  EXPECT_TRUE(Entries().empty());
}

TEST_F(IoTest, MaskWritesZeroAnd255AndReadsZeroAndOne) {
  const fs::path path = Path("mask.png");
  ImageU8 mask(4, 1, 1);
  mask.at(0, 0) = 0;
  mask.at(1, 0) = 1;
  mask.at(2, 0) = 7;
  mask.at(3, 0) = 255;
  WriteMask(path, mask);
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_8UC1);
  EXPECT_EQ(raw.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(raw.at<uint8_t>(0, 1), 255);
  EXPECT_EQ(raw.at<uint8_t>(0, 2), 255);
  EXPECT_EQ(raw.at<uint8_t>(0, 3), 255);
  const ImageU8 read = ReadMask(path);
  EXPECT_EQ(read.values(), (ImageU8::Storage{0, 1, 1, 1}));
}

TEST_F(IoTest, MaskReadCountsAnyNonZeroColourValue) {
  const fs::path grey = Path("grey.png");
  cv::Mat g(1, 3, CV_8UC1);
  g.at<uint8_t>(0, 0) = 0;
  g.at<uint8_t>(0, 1) = 3;
  g.at<uint8_t>(0, 2) = 200;
  ASSERT_TRUE(cv::imwrite(grey.string(), g));
  EXPECT_EQ(ReadMask(grey).values(), (ImageU8::Storage{0, 1, 1}));

  const fs::path colour = Path("colour.png");
  cv::Mat c(1, 3, CV_8UC3, cv::Scalar(0, 0, 0));
  c.at<cv::Vec3b>(0, 1) = cv::Vec3b(0, 0, 1);
  c.at<cv::Vec3b>(0, 2) = cv::Vec3b(5, 0, 0);
  ASSERT_TRUE(cv::imwrite(colour.string(), c));
  const ImageU8 read = ReadMask(colour);
  ASSERT_EQ(read.channels(), 1);
  EXPECT_EQ(read.values(), (ImageU8::Storage{0, 1, 1}));
}

}  // namespace
}  // namespace eyelevel
