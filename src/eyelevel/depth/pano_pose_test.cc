#include "eyelevel/depth/pano_pose.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/level.h"
#include "eyelevel/image/io.h"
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

}  // namespace
}  // namespace eyelevel
