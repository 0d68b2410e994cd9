#include "eyelevel/depth/vr_photo.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kXmpSignature{"http://ns.adobe.com/xap/1.0/\0", 29};
constexpr std::string_view kExtensionSignature{"http://ns.adobe.com/xmp/extension/\0", 35};
constexpr size_t kExtensionHeader = 35 + 32 + 4 + 4;

// A smooth 2:1 test image; `variant` 0 and 1 differ everywhere by far more than JPEG error.
ImageF SmoothImage(int width, int variant) {
  ImageF image(width, width / 2, 3);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const float u = static_cast<float>(x) / static_cast<float>(width);
      const float v = static_cast<float>(y) / static_cast<float>(image.height());
      float* p = image.pixel(x, y);
      if (variant == 0) {
        p[0] = 0.1f + 0.8f * u;
        p[1] = 0.1f + 0.8f * v;
        p[2] = 0.5f + 0.3f * std::sin(6.2831853f * 2.0f * u);
      } else {
        p[0] = 0.9f - 0.8f * v;
        p[1] = 0.5f + 0.35f * std::cos(6.2831853f * 3.0f * v);
        p[2] = 0.9f - 0.8f * u;
      }
    }
  }
  return image;
}

// Uniform noise in [0,1] (seeded): compresses badly, so its JPEG is far over 64 KB.
ImageF NoisyImage(int width) {
  ImageF image(width, width / 2, 3);
  std::mt19937 rng(18);
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  for (float& v : image.values()) v = value(rng);
  return image;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

uint32_t BigEndian(const std::string& bytes, size_t at, int n) {
  uint32_t value = 0;
  for (int i = 0; i < n; ++i) {
    value = (value << 8) | static_cast<unsigned char>(bytes[at + static_cast<size_t>(i)]);
  }
  return value;
}

// The test's own reading of a JPEG's marker segments up to SOS (no fill bytes or standalone
// markers: OpenCV and exiv2 write none).
struct Segment {
  unsigned char marker = 0;
  size_t start = 0;   // Offset of the 0xFF.
  size_t length = 0;  // The length field (payload + 2).
  std::string payload;
};
std::vector<Segment> Segments(const std::string& jpeg) {
  std::vector<Segment> segments;
  EXPECT_EQ(BigEndian(jpeg, 0, 2), 0xFFD8u);
  size_t pos = 2;
  while (pos + 4 <= jpeg.size()) {
    EXPECT_EQ(static_cast<unsigned char>(jpeg[pos]), 0xFF) << "at byte " << pos;
    Segment s;
    s.marker = static_cast<unsigned char>(jpeg[pos + 1]);
    s.start = pos;
    s.length = BigEndian(jpeg, pos + 2, 2);
    s.payload = jpeg.substr(pos + 4, s.length - 2);
    segments.push_back(s);
    if (s.marker == 0xDA) break;
    pos += 2 + s.length;
  }
  EXPECT_FALSE(segments.empty() || segments.back().marker != 0xDA) << "no SOS found";
  return segments;
}

bool Opens(const Segment& s, std::string_view signature) {
  return s.marker == 0xE1 && std::string_view(s.payload).substr(0, signature.size()) == signature;
}

std::string Md5Hex(const std::string& data) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int size = 0;
  EXPECT_EQ(EVP_Digest(data.data(), data.size(), digest.data(), &size, EVP_md5(), nullptr), 1);
  static const char* kHex = "0123456789ABCDEF";
  std::string hex;
  for (unsigned int i = 0; i < size; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

// The extended XMP of a VR photo as the test reads it.
struct Extended {
  std::string guid;    // Of the first chunk.
  std::string packet;  // Reassembled in file order.
  std::vector<size_t> segment_lengths;
  size_t first_index = 0;  // Index of its first segment among all segments.
  size_t main_xmp_index = 0;
};
Extended ReadExtended(const std::string& jpeg) {
  Extended e;
  const std::vector<Segment> segments = Segments(jpeg);
  for (size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    if (Opens(s, kXmpSignature)) e.main_xmp_index = i;
    if (!Opens(s, kExtensionSignature)) continue;
    if (e.segment_lengths.empty()) {
      e.first_index = i;
      e.guid = s.payload.substr(35, 32);
    }
    EXPECT_EQ(s.payload.substr(35, 32), e.guid);
    EXPECT_EQ(BigEndian(s.payload, 35 + 32 + 4, 4), e.packet.size()) << "chunk offset";
    e.packet += s.payload.substr(kExtensionHeader);
    e.segment_lengths.push_back(s.length);
  }
  for (size_t i = e.first_index; i < e.first_index + e.segment_lengths.size(); ++i) {
    EXPECT_EQ(BigEndian(segments[i].payload, 35 + 32, 4), e.packet.size()) << "full length";
  }
  return e;
}

// What exiv2 reads of the main XMP of `path`.
Exiv2::XmpData XmpOf(const fs::path& path) {
  std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open(path.string()).release());
  file->readMetadata();
  return file->xmpData();
}

std::string XmpValue(const Exiv2::XmpData& xmp, const std::string& key) {
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  return it == xmp.end() ? "(absent)" : it->toString();
}

PanoOutputMetadata StereoMeta() {
  PanoOutputMetadata meta;
  meta.stereo_layout = kVrPhotoStereoLayout;
  meta.ipd_m = 0.064;
  meta.shift_m = 0.25;
  meta.method = "ldi (learned)";
  meta.pose = PanoPose{"equirectangular", 90.5, 2.0, -1.0};
  return meta;
}

// `image` through a plain JPEG file at `quality`: what the VR photo's eyes must decode to.
ImageF ThroughJpeg(const TempDir& dir, const ImageF& image, int quality) {
  const fs::path path = dir / "plain_reference.jpg";
  WriteColor(path, {image, ColorEncoding::kSrgb}, false, quality);
  ImageF decoded = ReadColor(path).rgb;
  fs::remove(path);
  return decoded;
}

TEST(VrPhotoTest, RoundTripsTwoDistinctEyes) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const ImageF left = SmoothImage(512, 0);
  const ImageF right = SmoothImage(512, 1);
  const fs::path path = dir / "stereo.jpg";
  WriteVrPhotoJpeg(path, left, right, 95, StereoMeta());
  EXPECT_EQ(dir.Entries(), std::set<std::string>{"stereo.jpg"});  // No temporaries left.

  const VrPhoto photo = ReadVrPhotoJpeg(path);
  EXPECT_EQ(photo.gimage_mime, "image/jpeg");
  ASSERT_TRUE(photo.left.SameShape(left));
  ASSERT_TRUE(photo.right.SameShape(right));
  EXPECT_GT(Psnr(photo.left, left), 35.0);
  EXPECT_GT(Psnr(photo.right, right), 35.0);
  EXPECT_LT(Psnr(photo.left, right), 15.0);  // A swapped read fails.
  EXPECT_LT(Psnr(photo.right, left), 15.0);
  // Each eye is exactly the plain JPEG of its image: the same encoder, nothing lost on the way.
  EXPECT_EQ(Psnr(photo.left, ThroughJpeg(dir, left, 95)), INFINITY);
  EXPECT_EQ(Psnr(photo.right, ThroughJpeg(dir, right, 95)), INFINITY);
  EXPECT_EQ(photo.extended_xmp_segments, 1);  // A smooth 512x256 JPEG fits one segment.
}

TEST(VrPhotoTest, MainXmpHasGPanoForTheLeftEyeAndTheStereoProperties) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const fs::path path = dir / "stereo.jpg";
  PanoOutputMetadata meta = StereoMeta();
  meta.width = 7;  // Overridden by the left eye's size.
  WriteVrPhotoJpeg(path, SmoothImage(512, 0), SmoothImage(512, 1), 90, meta);
  const Exiv2::XmpData xmp = XmpOf(path);
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.ProjectionType"), "equirectangular");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.UsePanoramaViewer"), "True");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.FullPanoWidthPixels"), "512");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.FullPanoHeightPixels"), "256");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.CroppedAreaImageWidthPixels"), "512");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.CroppedAreaImageHeightPixels"), "256");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.CroppedAreaLeftPixels"), "0");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.CroppedAreaTopPixels"), "0");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.PoseHeadingDegrees"), "90.5");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GPano.PosePitchDegrees"), "2");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GImage.Mime"), "image/jpeg");
  EXPECT_EQ(XmpValue(xmp, "Xmp.eyelevel.StereoLayout"), "vr-photo");
  EXPECT_EQ(XmpValue(xmp, "Xmp.eyelevel.InterpupillaryDistanceMillimeters"), "64");
  EXPECT_EQ(XmpValue(xmp, "Xmp.eyelevel.EyeShiftMeters"), "0.25");
  EXPECT_EQ(XmpValue(xmp, "Xmp.GImage.Data"), "(absent)");  // It is in the extended XMP only.
  // The project's own readers agree.
  const std::optional<EyeLevelRecord> record = ReadEyeLevelRecord(path);
  ASSERT_TRUE(record.has_value());
  EXPECT_EQ(record->stereo_layout, "vr-photo");
  ASSERT_TRUE(record->ipd_m.has_value());
  EXPECT_NEAR(*record->ipd_m, 0.064, 1e-12);
  const std::optional<PanoPose> pose = ReadPanoPose(path);
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->projection_type, "equirectangular");
}

TEST(VrPhotoTest, OtherStereoLayoutsStillGetNoGPano) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const fs::path path = dir / "packed.jpg";
  WriteColor(path, {SmoothImage(64, 0), ColorEncoding::kSrgb});
  PanoOutputMetadata meta = StereoMeta();
  meta.stereo_layout = "top-bottom";
  meta.width = 64;
  meta.height = 32;
  WritePanoMetadata(path, meta);
  EXPECT_EQ(XmpValue(XmpOf(path), "Xmp.GPano.ProjectionType"), "(absent)");
  EXPECT_EQ(XmpValue(XmpOf(path), "Xmp.eyelevel.StereoLayout"), "top-bottom");
}

TEST(VrPhotoTest, GuidIsTheMd5OfTheExtendedPacketThatFollowsTheMainXmp) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const fs::path path = dir / "stereo.jpg";
  WriteVrPhotoJpeg(path, SmoothImage(512, 0), SmoothImage(512, 1), 95, StereoMeta());
  const Extended e = ReadExtended(ReadBytes(path));
  ASSERT_EQ(e.segment_lengths.size(), 1u);
  EXPECT_EQ(e.first_index, e.main_xmp_index + 1);
  EXPECT_EQ(e.guid, Md5Hex(e.packet));
  EXPECT_EQ(XmpValue(XmpOf(path), "Xmp.xmpNote.HasExtendedXMP"), e.guid);
  EXPECT_NE(e.packet.find("GImage:Data=\""), std::string::npos);
  EXPECT_EQ(e.packet.find("<?xpacket"), std::string::npos);  // No packet wrapper.
  const VrPhoto photo = ReadVrPhotoJpeg(path);
  EXPECT_EQ(photo.extended_xmp_guid, e.guid);
  EXPECT_EQ(photo.extended_xmp_bytes, e.packet.size());
}

TEST(VrPhotoTest, LargeRightEyeIsSplitIntoSegmentsUnder64K) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const fs::path path = dir / "noisy.jpg";
  const ImageF right = NoisyImage(1024);
  WriteVrPhotoJpeg(path, SmoothImage(1024, 0), right, 95, StereoMeta());
  const std::string bytes = ReadBytes(path);
  const Extended e = ReadExtended(bytes);
  EXPECT_GT(e.segment_lengths.size(), 3u) << "a noisy 1024x512 JPEG is over 200 KB";
  for (const size_t length : e.segment_lengths) EXPECT_LE(length, 65535u);
  EXPECT_EQ(e.first_index, e.main_xmp_index + 1);
  EXPECT_EQ(e.guid, Md5Hex(e.packet));
  EXPECT_EQ(XmpValue(XmpOf(path), "Xmp.xmpNote.HasExtendedXMP"), e.guid);

  const VrPhoto photo = ReadVrPhotoJpeg(path);
  EXPECT_EQ(photo.extended_xmp_segments, static_cast<int>(e.segment_lengths.size()));
  EXPECT_EQ(Psnr(photo.right, ThroughJpeg(dir, right, 95)), INFINITY);

  // The overhead over the two plain JPEGs: base64 (4/3), the packet's XML, 79 bytes a segment.
  const auto plain_size = [&](const ImageF& image) {
    const fs::path plain = dir / "plain.jpg";
    WriteColor(plain, {image, ColorEncoding::kSrgb}, false, 95);
    const size_t size = fs::file_size(plain);
    fs::remove(plain);
    return size;
  };
  const size_t left_size = plain_size(SmoothImage(1024, 0));
  const size_t right_size = plain_size(right);
  const size_t base64_size = (right_size + 2) / 3 * 4;
  EXPECT_GT(bytes.size(), left_size + base64_size);
  EXPECT_LT(bytes.size(), left_size + base64_size + 79 * e.segment_lengths.size() + 4096)
      << "left " << left_size << ", right " << right_size;
}

// Writes a VR photo with a noisy right eye (several extended XMP segments) and returns its bytes.
std::string NoisyVrPhoto(const TempDir& dir) {
  const fs::path path = dir / "source_photo.jpg";
  WriteVrPhotoJpeg(path, SmoothImage(512, 0), NoisyImage(512), 90, StereoMeta());
  std::string bytes = ReadBytes(path);
  fs::remove(path);
  return bytes;
}

// ReadVrPhotoJpeg's error message for a file holding `bytes`.
std::string ReadError(const TempDir& dir, const std::string& bytes) {
  const fs::path path = dir / "bad.jpg";
  WriteBytes(path, bytes);
  std::string message = ErrorMessage([&] { ReadVrPhotoJpeg(path); });
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << "names the file: " << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

// The offset in `bytes` of the payload of the extended XMP segment number `k`.
size_t ExtensionPayload(const std::string& bytes, size_t k) {
  size_t found = 0;
  for (const Segment& s : Segments(bytes)) {
    if (Opens(s, kExtensionSignature) && found++ == k) return s.start + 4;
  }
  ADD_FAILURE() << "no extended XMP segment " << k;
  return 0;
}

TEST(VrPhotoTest, TruncatedFilesAreErrors) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const std::string bytes = NoisyVrPhoto(dir);
  const size_t in_extension = ExtensionPayload(bytes, 1) + 1000;
  const size_t scan = Segments(bytes).back().start;  // SOS.
  for (const size_t size : {size_t{0}, size_t{1}, size_t{3}, size_t{40}, in_extension, scan,
                            scan + 20, bytes.size() / 2 + scan / 2, bytes.size() - 10}) {
    SCOPED_TRACE(size);
    const std::string message = ReadError(dir, bytes.substr(0, size));
    EXPECT_FALSE(message.empty());
  }
  EXPECT_NE(ReadError(dir, bytes.substr(0, in_extension)).find("cut short"), std::string::npos);
}

TEST(VrPhotoTest, CorruptChunksAreErrors) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const std::string good = NoisyVrPhoto(dir);
  ASSERT_GE(ReadExtended(good).segment_lengths.size(), 3u);
  const size_t second = ExtensionPayload(good, 1);
  {  // Another GUID in the second chunk: it is ignored, so a part is missing.
    std::string bytes = good;
    bytes[second + 35 + 3] = bytes[second + 35 + 3] == 'A' ? 'B' : 'A';
    EXPECT_NE(ReadError(dir, bytes).find("leave a gap"), std::string::npos);
  }
  {  // Another GUID in every chunk.
    std::string bytes = good;
    for (size_t k = 0; k < ReadExtended(good).segment_lengths.size(); ++k) {
      bytes[ExtensionPayload(good, k) + 35] = 'Z';
    }
    EXPECT_NE(ReadError(dir, bytes).find("no extended XMP segment has the GUID"),
              std::string::npos);
  }
  {  // A changed byte of the data (still base64): the MD5 differs.
    std::string bytes = good;
    char& c = bytes[second + kExtensionHeader + 100];
    c = c == 'A' ? 'B' : 'A';
    EXPECT_NE(ReadError(dir, bytes).find("MD5"), std::string::npos);
  }
  {  // A wrong offset: the chunks overlap.
    std::string bytes = good;
    bytes[second + 35 + 32 + 4 + 3] = static_cast<char>(bytes[second + 35 + 32 + 4 + 3] ^ 1);
    EXPECT_FALSE(ReadError(dir, bytes).empty());
  }
  {  // A wrong full length in one chunk.
    std::string bytes = good;
    bytes[second + 35 + 32 + 3] = static_cast<char>(bytes[second + 35 + 32 + 3] ^ 1);
    EXPECT_NE(ReadError(dir, bytes).find("disagree on its length"), std::string::npos);
  }
  {  // A segment length under 2.
    std::string bytes = good;
    bytes[second - 2] = 0;
    bytes[second - 1] = 1;
    EXPECT_NE(ReadError(dir, bytes).find("segment length 1"), std::string::npos);
  }
  {  // The last (short) chunk's segment length made 65535: the marker structure breaks.
    std::string bytes = good;
    const size_t last = ExtensionPayload(good, ReadExtended(good).segment_lengths.size() - 1);
    bytes[last - 2] = static_cast<char>(0xFF);
    bytes[last - 1] = static_cast<char>(0xFF);
    EXPECT_FALSE(ReadError(dir, bytes).empty());
  }
}

TEST(VrPhotoTest, JpegsWithoutExtendedXmpAreErrors) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const fs::path plain = dir / "plain.jpg";
  WriteColor(plain, {SmoothImage(64, 0), ColorEncoding::kSrgb});
  EXPECT_NE(ReadError(dir, ReadBytes(plain)).find("no XMP"), std::string::npos);
  // A Photo Sphere with XMP but no extended XMP.
  PanoOutputMetadata meta;
  meta.width = 64;
  meta.height = 32;
  WritePanoMetadata(plain, meta);
  EXPECT_NE(ReadError(dir, ReadBytes(plain)).find("no xmpNote:HasExtendedXMP"), std::string::npos);
  // A VR photo whose extended XMP segments were stripped.
  std::string bytes = NoisyVrPhoto(dir);
  std::string stripped = bytes.substr(0, 2);
  size_t copied = 2;
  for (const Segment& s : Segments(bytes)) {
    if (Opens(s, kExtensionSignature)) {
      stripped += bytes.substr(copied, s.start - copied);
      copied = s.start + 2 + s.length;
    }
  }
  stripped += bytes.substr(copied);
  EXPECT_NE(ReadError(dir, stripped).find("no extended XMP segment"), std::string::npos);
  // Not a JPEG at all.
  const fs::path png = dir / "plain.png";
  WriteColor(png, {SmoothImage(64, 0), ColorEncoding::kSrgb});
  EXPECT_NE(ReadError(dir, ReadBytes(png)).find("not a JPEG"), std::string::npos);
}

TEST(VrPhotoTest, WriterRefusesBadInputsAndLeavesNothing) {
  const TempDir dir("eyelevel_vr_photo_test_");
  const ImageF eye = SmoothImage(64, 0);
  const PanoOutputMetadata meta = StereoMeta();
  EXPECT_NE(ErrorMessage([&] {
              WriteVrPhotoJpeg(dir / "a.png", eye, eye, 95, meta);
            }).find("a VR photo is a JPEG file"),
            std::string::npos);
  EXPECT_NE(
      ErrorMessage([&] { WriteVrPhotoJpeg(dir / "a.jpg", eye, eye, 0, meta); }).find("quality"),
      std::string::npos);
  EXPECT_NE(ErrorMessage([&] {
              WriteVrPhotoJpeg(dir / "a.jpg", eye, SmoothImage(32, 0), 95, meta);
            }).find("two 2:1 equirects of the same size"),
            std::string::npos);
  const ImageF square(32, 32, 3, 0.5f);
  EXPECT_FALSE(
      ErrorMessage([&] { WriteVrPhotoJpeg(dir / "a.jpg", square, square, 95, meta); }).empty());
  EXPECT_FALSE(ErrorMessage([&] {
                 WriteVrPhotoJpeg(dir / "missing" / "a.jpg", eye, eye, 95, meta);
               }).empty());
  EXPECT_TRUE(dir.Entries().empty());
}

}  // namespace
}  // namespace eyelevel
