#include "eyelevel/depth/pano_pose.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/level.h"
#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/test_support.h"

namespace eyelevel {
namespace {

// Writes a small 2:1 colour image (format by extension) and, when `xmp` is not empty, sets those
// XMP properties ("Xmp.GPano.PosePitchDegrees" -> "5.5") with exiv2.
std::filesystem::path WriteImage(const TempDir& dir, const std::string& name,
                                 const std::map<std::string, std::string>& xmp) {
  const std::filesystem::path path = dir / name;
  ColorImage image{ImageF(64, 32, 3, 0.5f), ColorEncoding::kSrgb};
  WriteColor(path, image);
  if (!xmp.empty()) {
    std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open(path.string()).release());
    file->readMetadata();
    Exiv2::XmpData data = file->xmpData();
    for (const auto& [key, value] : xmp) data[key] = value;
    file->setXmpData(data);
    file->writeMetadata();
  }
  return path;
}

const std::map<std::string, std::string> kTilted = {
    {"Xmp.GPano.ProjectionType", "equirectangular"},
    {"Xmp.GPano.UsePanoramaViewer", "True"},
    {"Xmp.GPano.PoseHeadingDegrees", "270.5"},
    {"Xmp.GPano.PosePitchDegrees", "5.25"},
    {"Xmp.GPano.PoseRollDegrees", "-3"},
};

TEST(PanoPoseTest, ReadsGPanoTagsFromJpegAndPng) {
  const TempDir dir;
  for (const std::string name : {"tilted.jpg", "tilted.png"}) {
    SCOPED_TRACE(name);
    const auto pose = ReadPanoPose(WriteImage(dir, name, kTilted));
    ASSERT_TRUE(pose.has_value());
    EXPECT_EQ(pose->projection_type, "equirectangular");
    ASSERT_TRUE(pose->heading_deg && pose->pitch_deg && pose->roll_deg);
    EXPECT_DOUBLE_EQ(*pose->heading_deg, 270.5);
    EXPECT_DOUBLE_EQ(*pose->pitch_deg, 5.25);
    EXPECT_DOUBLE_EQ(*pose->roll_deg, -3.0);
    EXPECT_TRUE(pose->HasTilt());
    EXPECT_TRUE(pose->LevelingRotation().isApprox(LevelFromCamera(5.25, -3.0), 1e-12));
  }
}

TEST(PanoPoseTest, ProjectionWithoutPoseHasNoTilt) {
  const TempDir dir;
  const auto pose =
      ReadPanoPose(WriteImage(dir, "level.jpg", {{"Xmp.GPano.ProjectionType", "equirectangular"}}));
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->projection_type, "equirectangular");
  EXPECT_FALSE(pose->HasTilt());
  EXPECT_FALSE(pose->heading_deg.has_value());
  EXPECT_TRUE(pose->LevelingRotation().isIdentity(1e-15));
}

TEST(PanoPoseTest, FilesWithoutGPanoGiveNullopt) {
  const TempDir dir;
  EXPECT_FALSE(ReadPanoPose(WriteImage(dir, "plain.jpg", {})).has_value());
  EXPECT_FALSE(ReadPanoPose(WriteImage(dir, "plain.png", {})).has_value());
  EXPECT_FALSE(
      ReadPanoPose(WriteImage(dir, "titled.jpg", {{"Xmp.dc.title", "lang=x-default a room"}}))
          .has_value());
}

TEST(PanoPoseTest, MissingOrUnreadableFilesThrowNamingThem) {
  const TempDir dir;
  const std::filesystem::path missing = dir / "missing.jpg";
  EXPECT_NE(ErrorMessage([&] { ReadPanoPose(missing); }).find(missing.string() + ": panorama"),
            std::string::npos);
  const std::filesystem::path text = dir / "notes.jpg";
  std::ofstream(text) << "not an image\n";
  const std::string message = ErrorMessage([&] { ReadPanoPose(text); });
  EXPECT_NE(message.find(text.string() + ": cannot read the image metadata"), std::string::npos)
      << message;
}

TEST(PanoPoseTest, CorruptWebpIsAnErrorNotAnotherException) {
  // Found by fuzz/xmp_fuzzer.cc: a RIFF size of 0xffffffff makes exiv2 0.27 throw
  // std::overflow_error.
  const TempDir dir;
  const std::filesystem::path webp = dir / "bad.webp";
  const char bytes[16] = {'R', 'I', 'F', 'F', '\xff', '\xff', '\xff', '\xff',
                          'W', 'E', 'B', 'P', 0,      0,      0,      0x15};
  std::ofstream(webp, std::ios::binary).write(bytes, sizeof(bytes));
  const std::string message = ErrorMessage([&] { ReadPanoPose(webp); });
  EXPECT_NE(message.find(webp.string() + ": cannot read the image metadata"), std::string::npos)
      << message;
}

TEST(PanoPoseTest, BadAnglesThrowNamingFileAndProperty) {
  const TempDir dir;
  const auto not_a_number =
      WriteImage(dir, "nan.jpg", {{"Xmp.GPano.PosePitchDegrees", "five degrees"}});
  std::string message = ErrorMessage([&] { ReadPanoPose(not_a_number); });
  EXPECT_NE(message.find(not_a_number.string() + ": XMP GPano.PosePitchDegrees is 'five degrees'"),
            std::string::npos)
      << message;
  const auto too_steep = WriteImage(dir, "steep.jpg", {{"Xmp.GPano.PosePitchDegrees", "95"}});
  message = ErrorMessage([&] { ReadPanoPose(too_steep); });
  EXPECT_NE(message.find("GPano.PosePitchDegrees is 95, outside [-90, 90]"), std::string::npos)
      << message;
  const auto heading = WriteImage(dir, "heading.jpg", {{"Xmp.GPano.PoseHeadingDegrees", "360"}});
  message = ErrorMessage([&] { ReadPanoPose(heading); });
  EXPECT_NE(message.find("outside [0, 360)"), std::string::npos) << message;
}

// A plausible ICC profile as far as exiv2's check goes: its first 4 bytes hold its size.
std::vector<Exiv2::byte> FakeIccProfile() {
  std::vector<Exiv2::byte> icc(132, 0);
  icc[3] = 132;  // Big-endian size.
  const char* signature = "acsp";
  std::copy(signature, signature + 4, icc.begin() + 36);
  return icc;
}

// The XMP, EXIF and ICC profile of `path`, read with exiv2.
struct Metadata {
  Exiv2::XmpData xmp;
  Exiv2::ExifData exif;
  std::vector<Exiv2::byte> icc;
};
Metadata ReadMetadata(const std::filesystem::path& path) {
  std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open(path.string()).release());
  file->readMetadata();
  Metadata m{file->xmpData(), file->exifData(), {}};
  if (file->iccProfileDefined()) {
    const Exiv2::DataBuf* icc = file->iccProfile();
    m.icc.assign(icc->pData_, icc->pData_ + icc->size_);
  }
  return m;
}

std::string XmpValue(const Exiv2::XmpData& xmp, const std::string& key) {
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  return it == xmp.end() ? "(absent)" : it->toString();
}

TEST(PanoMetadataTest, WritesGPanoAndOurPropertiesAndCarriesExifAndIccOver) {
  const TempDir dir("eyelevel_pano_meta_");
  // A source with a pose, a camera make in its EXIF and an ICC profile.
  const std::filesystem::path source = WriteImage(dir, "source.jpg", kTilted);
  {
    std::unique_ptr<Exiv2::Image> file(Exiv2::ImageFactory::open(source.string()).release());
    file->readMetadata();
    Exiv2::ExifData exif = file->exifData();
    exif["Exif.Image.Make"] = "RICOH";
    exif["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(64);
    file->setExifData(exif);
    std::vector<Exiv2::byte> icc = FakeIccProfile();
    Exiv2::DataBuf profile(icc.data(), static_cast<long>(icc.size()));
    file->setIccProfile(profile, true);
    file->writeMetadata();
  }
  const std::optional<PanoPose> pose = ReadPanoPose(source);
  ASSERT_TRUE(pose.has_value());
  for (const std::string name : {"out.jpg", "out.png"}) {
    const std::filesystem::path out = dir / name;
    WriteColor(out, {ImageF(128, 64, 3, 0.3f), ColorEncoding::kSrgb});
    PanoOutputMetadata meta;
    meta.width = 128;
    meta.height = 64;
    meta.pose = pose;
    meta.capture_height_m = 1.4;
    meta.eye_height_m = 1.65;
    meta.shift_m = 0.25;
    meta.method = "ldi (learned)";
    meta.source = source;
    WritePanoMetadata(out, meta);
    const Metadata m = ReadMetadata(out);
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.ProjectionType"), "equirectangular") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.UsePanoramaViewer"), "True") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.FullPanoWidthPixels"), "128") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.FullPanoHeightPixels"), "64") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.CroppedAreaImageWidthPixels"), "128") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.CroppedAreaTopPixels"), "0") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.eyelevel.CaptureHeightMeters"), "1.4") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.eyelevel.EyeHeightMeters"), "1.65") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.eyelevel.EyeShiftMeters"), "0.25") << name;
    EXPECT_EQ(XmpValue(m.xmp, "Xmp.eyelevel.Method"), "ldi (learned)") << name;
    // The pose reads back as the source's.
    const std::optional<PanoPose> back = ReadPanoPose(out);
    ASSERT_TRUE(back.has_value()) << name;
    EXPECT_EQ(back->heading_deg, pose->heading_deg) << name;
    EXPECT_EQ(back->pitch_deg, pose->pitch_deg) << name;
    EXPECT_EQ(back->roll_deg, pose->roll_deg) << name;
    // EXIF and ICC carried over; the pixel dimensions are the output's.
    const auto make = m.exif.findKey(Exiv2::ExifKey("Exif.Image.Make"));
    ASSERT_NE(make, m.exif.end()) << name;
    EXPECT_EQ(make->toString(), "RICOH") << name;
    const auto width = m.exif.findKey(Exiv2::ExifKey("Exif.Photo.PixelXDimension"));
    ASSERT_NE(width, m.exif.end()) << name;
    EXPECT_EQ(width->toLong(), 128) << name;
    EXPECT_EQ(m.icc, FakeIccProfile()) << name;
  }
}

TEST(PanoMetadataTest, UnreadableSourcesContributeNothingAndOtherFormatsAreRefused) {
  const TempDir dir("eyelevel_pano_meta_bad_");
  const std::filesystem::path garbage = dir / "garbage.jpg";
  std::ofstream(garbage) << "not an image";
  const std::filesystem::path out = dir / "out.png";
  WriteColor(out, {ImageF(16, 8, 3, 0.3f), ColorEncoding::kSrgb});
  PanoOutputMetadata meta;
  meta.width = 16;
  meta.height = 8;
  meta.source = garbage;
  WritePanoMetadata(out, meta);  // No error: the source's metadata is a courtesy.
  const Metadata m = ReadMetadata(out);
  EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.ProjectionType"), "equirectangular");
  EXPECT_EQ(XmpValue(m.xmp, "Xmp.GPano.PosePitchDegrees"), "(absent)");
  EXPECT_TRUE(m.exif.empty());
  EXPECT_TRUE(m.icc.empty());
  EXPECT_THROW(WritePanoMetadata(dir / "out.exr", meta), Error);
  EXPECT_THROW(WritePanoMetadata(dir / "missing.png", meta), Error);
}

}  // namespace
}  // namespace eyelevel
