// Tests of strict decoding: formats recognised from their bytes, sizes checked from the header
// before decoding, truncated files refused in one Error, and the codec libraries silent.
#include "eyelevel/image/decode.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "eyelevel/util/limits.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

std::vector<uint8_t> ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void WriteAll(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// A smooth test pattern that JPEG keeps close to, 8-bit BGR.
cv::Mat Pattern(int width, int height, int type = CV_8UC3) {
  cv::Mat mat(height, width, type);
  const double max = CV_MAT_DEPTH(type) == CV_16U ? 65535.0 : 255.0;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < mat.channels(); ++c) {
        const double v = (0.5 + 0.4 * std::sin(0.07 * x * (c + 1) + 0.05 * y)) * max;
        if (CV_MAT_DEPTH(type) == CV_16U) {
          mat.ptr<uint16_t>(y)[x * mat.channels() + c] = static_cast<uint16_t>(v);
        } else {
          mat.ptr<uint8_t>(y)[x * mat.channels() + c] = static_cast<uint8_t>(v);
        }
      }
    }
  }
  return mat;
}

class DecodeTest : public ::testing::Test {
 protected:
  void TearDown() override { SetMaxImagePixels(kDefaultMaxImagePixels); }
  fs::path Path(const std::string& name) const { return temp_ / name; }

  // Decodes `path`, expecting an Error, and checks that no library printed anything.
  std::string DecodeError(const fs::path& path) {
    testing::internal::CaptureStderr();
    const std::string message = ErrorMessage([&] { DecodeImageFile(path, "test image"); });
    const std::string printed = testing::internal::GetCapturedStderr();
    EXPECT_EQ(printed, "") << "a codec library printed on its own";
    return message;
  }

  TempDir temp_{"eyelevel_decode_test_"};
};

TEST_F(DecodeTest, PngMatchesOpenCvForEveryLayout) {
  for (const int type : {CV_8UC1, CV_8UC3, CV_16UC1, CV_16UC3}) {
    const fs::path path = Path("p" + std::to_string(type) + ".png");
    ASSERT_TRUE(cv::imwrite(path.string(), Pattern(40, 20, type)));
    const cv::Mat ours = DecodeImageFile(path, "test image");
    const cv::Mat reference = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ours.type(), reference.type()) << type;
    EXPECT_EQ(cv::norm(ours, reference, cv::NORM_INF), 0.0) << type;
  }
}

TEST_F(DecodeTest, PngAlphaIsKeptAsBgra) {
  for (const int type : {CV_8UC4, CV_16UC4}) {
    const cv::Mat bgra = Pattern(16, 8, type);
    ASSERT_TRUE(cv::imwrite(Path("a.png").string(), bgra));
    const cv::Mat ours = DecodeImageFile(Path("a.png"), "test image");
    ASSERT_EQ(ours.type(), type);
    EXPECT_EQ(cv::norm(ours, bgra, cv::NORM_INF), 0.0);
  }
}

TEST_F(DecodeTest, JpegMatchesOpenCv) {
  ASSERT_TRUE(cv::imwrite(Path("c.jpg").string(), Pattern(64, 32)));
  ASSERT_TRUE(cv::imwrite(Path("g.jpg").string(), Pattern(64, 32, CV_8UC1)));
  for (const char* name : {"c.jpg", "g.jpg"}) {
    const cv::Mat ours = DecodeImageFile(Path(name), "test image");
    const cv::Mat reference = cv::imread(Path(name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ours.type(), reference.type()) << name;
    EXPECT_LE(cv::norm(ours, reference, cv::NORM_INF), 1.0) << name;
  }
}

TEST_F(DecodeTest, TruncatedJpegIsOneErrorAndSilent) {
  ASSERT_TRUE(cv::imwrite(Path("full.jpg").string(), Pattern(256, 128)));
  std::vector<uint8_t> bytes = ReadAll(Path("full.jpg"));
  bytes.resize(bytes.size() / 2);
  WriteAll(Path("half.jpg"), bytes);
  EXPECT_THAT(DecodeError(Path("half.jpg")),
              AllOf(HasSubstr("half.jpg"), HasSubstr("truncated JPEG")));
}

TEST_F(DecodeTest, TruncatedPngIsOneErrorAndSilent) {
  ASSERT_TRUE(cv::imwrite(Path("full.png").string(), Pattern(256, 128)));
  std::vector<uint8_t> bytes = ReadAll(Path("full.png"));
  for (const size_t keep : {bytes.size() / 2, bytes.size() - 6}) {  // In the data; before IEND.
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<ptrdiff_t>(keep));
    WriteAll(Path("cut.png"), cut);
    EXPECT_THAT(DecodeError(Path("cut.png")), AllOf(HasSubstr("cut.png"), HasSubstr("PNG")));
  }
}

TEST_F(DecodeTest, TruncatedExrIsOneErrorAndSilent) {
  cv::Mat depth(32, 64, CV_32FC1, cv::Scalar(2.5));
  ASSERT_TRUE(cv::imwrite(Path("d.exr").string(), depth));
  std::vector<uint8_t> bytes = ReadAll(Path("d.exr"));
  bytes.resize(bytes.size() * 2 / 3);
  WriteAll(Path("cut.exr"), bytes);
  EXPECT_THAT(DecodeError(Path("cut.exr")), HasSubstr("cut.exr"));
}

TEST_F(DecodeTest, HugePngHeaderIsRefusedBeforeDecoding) {
  // A valid 64x32 PNG whose IHDR is rewritten to 32768x16384 (the CRC no longer matters: the size
  // check comes first).
  ASSERT_TRUE(cv::imwrite(Path("small.png").string(), Pattern(64, 32)));
  std::vector<uint8_t> bytes = ReadAll(Path("small.png"));
  const uint8_t huge[8] = {0, 0, 0x80, 0, 0, 0, 0x40, 0};
  std::copy(huge, huge + 8, bytes.begin() + 16);
  WriteAll(Path("huge.png"), bytes);
  EXPECT_THAT(ErrorMessage([&] { ReadImageHeader(Path("huge.png"), "test image"); }),
              AllOf(HasSubstr("huge.png"), HasSubstr("32768x16384"), HasSubstr("--max-pixels")));
  EXPECT_THAT(DecodeError(Path("huge.png")), HasSubstr("larger than the limit"));
}

TEST_F(DecodeTest, PixelLimitAppliesToEveryFormat) {
  const cv::Mat image = Pattern(64, 32);
  const cv::Mat depth(32, 64, CV_32FC1, cv::Scalar(1.0));
  ASSERT_TRUE(cv::imwrite(Path("i.png").string(), image));
  ASSERT_TRUE(cv::imwrite(Path("i.jpg").string(), image));
  ASSERT_TRUE(cv::imwrite(Path("i.webp").string(), image));
  ASSERT_TRUE(cv::imwrite(Path("i.tif").string(), image));
  ASSERT_TRUE(cv::imwrite(Path("i.exr").string(), depth));
  cv::Mat hdr_image;
  image.convertTo(hdr_image, CV_32FC3, 1.0 / 255);
  ASSERT_TRUE(cv::imwrite(Path("i.hdr").string(), hdr_image));
  cv::Mat image16;
  image.convertTo(image16, CV_16UC3, 257.0);
  ASSERT_TRUE(cv::imwrite(Path("i16.png").string(), image16));
  ASSERT_TRUE(cv::imwrite(Path("i16.tif").string(), image16));
  for (const auto& [name, bits] : std::vector<std::pair<const char*, int>>{{"i.png", 8},
                                                                           {"i.jpg", 8},
                                                                           {"i.webp", 8},
                                                                           {"i.tif", 8},
                                                                           {"i.exr", 32},
                                                                           {"i.hdr", 32},
                                                                           {"i16.png", 16},
                                                                           {"i16.tif", 16}}) {
    const ImageHeader header = ReadImageHeader(Path(name), "test image");
    EXPECT_EQ(header.width, 64) << name;
    EXPECT_EQ(header.height, 32) << name;
    EXPECT_EQ(header.bits, bits) << name;
    EXPECT_EQ(DecodeImageFile(Path(name), "test image").cols, 64) << name;
  }
  SetMaxImagePixels(64 * 32 - 1);
  for (const char* name : {"i.png", "i.jpg", "i.webp", "i.tif", "i.exr", "i.hdr"}) {
    EXPECT_THAT(ErrorMessage([&] { DecodeImageFile(Path(name), "test image"); }),
                AllOf(HasSubstr(name), HasSubstr("64x32"), HasSubstr("larger than the limit")));
  }
}

TEST_F(DecodeTest, UnknownAndEmptyFilesAreRefused) {
  WriteAll(Path("text.png"), {'h', 'e', 'l', 'l', 'o'});
  WriteAll(Path("empty.png"), {});
  EXPECT_THAT(ErrorMessage([&] { DecodeImageFile(Path("text.png"), "test image"); }),
              AllOf(HasSubstr("text.png"), HasSubstr("not a PNG, JPEG")));
  EXPECT_THAT(ErrorMessage([&] { DecodeImageFile(Path("empty.png"), "test image"); }),
              HasSubstr("empty"));
}

TEST_F(DecodeTest, CutHeadersAreRefused) {
  const std::vector<std::vector<uint8_t>> heads = {
      {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0},
      {0xff, 0xd8, 0xff, 0xe0, 0, 0x10},
      {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'E', 'B', 'P'},
      {'I', 'I', '*', 0, 8, 0, 0, 0},
      {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0, 'd', 'a'},
      {'#', '?', 'R', 'A', 'D', 'I', 'A', 'N', 'C', 'E', '\n'},
  };
  for (size_t i = 0; i < heads.size(); ++i) {
    const fs::path path = Path("head" + std::to_string(i));
    WriteAll(path, heads[i]);
    testing::internal::CaptureStderr();
    EXPECT_THAT(ErrorMessage([&] { ReadImageHeader(path, "test image"); }),
                AllOf(HasSubstr(path.string()), HasSubstr("header")))
        << i;
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << i;
  }
}

TEST_F(DecodeTest, ExrAttributeLargerThanTheFileIsRefusedFromTheHeader) {
  // Found by the fuzzer: a valid dataWindow, then an attribute claiming 2 GB, which OpenEXR tried
  // to allocate.
  std::vector<uint8_t> bytes = {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0};
  const auto append = [&](const std::string& text) {
    bytes.insert(bytes.end(), text.begin(), text.end());
    bytes.push_back(0);
  };
  const auto append32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  append("dataWindow");
  append("box2i");
  append32(16);
  for (const uint32_t v : {0u, 0u, 31u, 15u}) append32(v);
  append("big");
  append("opaque");
  append32(0x7ff00000u);
  bytes.resize(bytes.size() + 16, 0);
  WriteAll(Path("big.exr"), bytes);
  EXPECT_THAT(ErrorMessage([&] { ReadImageHeader(Path("big.exr"), "test image"); }),
              AllOf(HasSubstr("big.exr"), HasSubstr("attribute 'big' is cut short")));
}

}  // namespace
}  // namespace eyelevel
