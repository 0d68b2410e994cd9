#include "eyelevel/depth/pano_pose.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <vector>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/level.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

// exiv2 0.27's XMP toolkit must be initialised once, before any thread uses it, and its namespace
// registry is shared: every read is serialised by this mutex (metadata reads are short).
std::mutex& Exiv2Mutex() {
  static std::mutex mutex;
  return mutex;
}

void InitialiseExiv2() {
  static std::once_flag once;
  std::call_once(once, [] {
    // exiv2 prints its warnings (e.g. about unusual JPEG segments) to stderr by default.
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
    Exiv2::XmpParser::initialize();
    Exiv2::XmpProperties::registerNs(kEyeLevelXmpNamespace, "eyelevel");
    Exiv2::XmpProperties::registerNs(kGImageXmpNamespace, "GImage");
    // Extended XMP's xmpNote (XMP Specification Part 3): known to the XMP toolkit, not to exiv2.
    Exiv2::XmpProperties::registerNs("http://ns.adobe.com/xmp/note/", "xmpNote");
  });
}

// exiv2 0.27 returns a std::auto_ptr; hold the image in a unique_ptr instead.
std::unique_ptr<Exiv2::Image> OpenImage(const std::filesystem::path& path) {
  return std::unique_ptr<Exiv2::Image>(Exiv2::ImageFactory::open(path.string()).release());
}

// `value` as XMP text, to 9 significant digits (so that 1.2 - 1.4 is written -0.2).
std::string NumberText(double value) { return fmt::format("{:.9g}", value); }

// Trimmed text of an XMP property, or nullopt when the file lacks it.
std::optional<std::string> XmpText(const Exiv2::XmpData& xmp, const char* key) {
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  if (it == xmp.end()) return std::nullopt;
  std::string text = it->toString();
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return std::string();
  const size_t last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

// The angle stored under `key`, checked to lie in [lo, hi] (or [lo, hi) when !include_hi).
std::optional<double> XmpAngle(const Exiv2::XmpData& xmp, const char* key, double lo, double hi,
                               bool include_hi, const std::filesystem::path& path) {
  const std::optional<std::string> text = XmpText(xmp, key);
  if (!text) return std::nullopt;
  const char* name = key + 4;  // "GPano.PosePitchDegrees" without "Xmp.".
  double value = 0.0;
  const char* end = text->data() + text->size();
  const auto [ptr, ec] = std::from_chars(text->data(), end, value);
  if (text->empty() || ec != std::errc() || ptr != end || !std::isfinite(value)) {
    throw Error(path.string() + ": XMP " + name + " is '" + *text + "', not a number");
  }
  if (value < lo || value > hi || (!include_hi && value == hi)) {
    throw Error(fmt::format("{}: XMP {} is {}, outside [{}, {}{}", path.string(), name, *text, lo,
                            hi, include_hi ? "]" : ")"));
  }
  return value;
}

}  // namespace

Eigen::Matrix3d PanoPose::LevelingRotation() const {
  return LevelFromCamera(pitch_deg.value_or(0.0), roll_deg.value_or(0.0));
}

std::optional<PanoPose> ReadPanoPose(const std::filesystem::path& path) {
  CheckInputFile(path, "panorama");
  InitialiseExiv2();
  const std::lock_guard<std::mutex> lock(Exiv2Mutex());
  PanoPose pose;
  try {
    const std::unique_ptr<Exiv2::Image> image = OpenImage(path);
    image->readMetadata();
    const Exiv2::XmpData& xmp = image->xmpData();
    if (xmp.empty()) return std::nullopt;
    pose.projection_type = XmpText(xmp, "Xmp.GPano.ProjectionType").value_or("");
    pose.heading_deg = XmpAngle(xmp, "Xmp.GPano.PoseHeadingDegrees", 0.0, 360.0, false, path);
    pose.pitch_deg = XmpAngle(xmp, "Xmp.GPano.PosePitchDegrees", -90.0, 90.0, true, path);
    pose.roll_deg = XmpAngle(xmp, "Xmp.GPano.PoseRollDegrees", -180.0, 180.0, true, path);
  } catch (const Exiv2::AnyError& e) {
    throw Error(path.string() + ": cannot read the image metadata: " + e.what());
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // exiv2 0.27 also throws standard exceptions on corrupt files (std::overflow_error from its
    // WebP reader on a RIFF size of 0xffffffff: found by fuzz/xmp_fuzzer.cc).
    throw Error(path.string() + ": cannot read the image metadata: " + e.what());
  }
  if (pose.projection_type.empty() && !pose.heading_deg && !pose.HasTilt()) return std::nullopt;
  return pose;
}

std::optional<EyeLevelRecord> ReadEyeLevelRecord(const std::filesystem::path& path) {
  InitialiseExiv2();
  const std::lock_guard<std::mutex> lock(Exiv2Mutex());
  try {
    const std::unique_ptr<Exiv2::Image> image = OpenImage(path);
    image->readMetadata();
    const Exiv2::XmpData& xmp = image->xmpData();
    auto number = [&](const char* key) -> std::optional<double> {
      const std::optional<std::string> text = XmpText(xmp, key);
      double value = 0.0;
      if (!text || text->empty()) return std::nullopt;
      const char* end = text->data() + text->size();
      const auto [ptr, ec] = std::from_chars(text->data(), end, value);
      if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
      return value;
    };
    EyeLevelRecord record;
    record.shift_m = number("Xmp.eyelevel.EyeShiftMeters");
    if (!record.shift_m) return std::nullopt;
    record.method = XmpText(xmp, "Xmp.eyelevel.Method").value_or("");
    record.stereo_layout = XmpText(xmp, "Xmp.eyelevel.StereoLayout").value_or("");
    record.cubemap_layout = XmpText(xmp, "Xmp.eyelevel.CubemapLayout").value_or("");
    if (const auto ipd_mm = number("Xmp.eyelevel.InterpupillaryDistanceMillimeters")) {
      record.ipd_m = *ipd_mm / 1000.0;
    }
    return record;
  } catch (const std::exception& e) {
    spdlog::debug("{}: no EyeLevel record read: {}", path.string(), e.what());
    return std::nullopt;
  }
}

void WritePanoMetadata(const std::filesystem::path& path, const PanoOutputMetadata& meta) {
  const std::string ext = LowerExtension(path);
  if (ext != ".jpg" && ext != ".jpeg" && ext != ".png" && ext != ".webp" && ext != ".tif" &&
      ext != ".tiff") {
    throw Error(path.string() +
                ": panorama metadata is written to JPEG, PNG, WebP and TIFF files only");
  }
  InitialiseExiv2();
  const std::lock_guard<std::mutex> lock(Exiv2Mutex());
  // What the source carries, if exiv2 can read it: its metadata is a courtesy, not an input.
  Exiv2::ExifData exif;
  std::vector<Exiv2::byte> icc;  // Empty: none.
  if (!meta.source.empty()) {
    try {
      const std::unique_ptr<Exiv2::Image> source = OpenImage(meta.source);
      source->readMetadata();
      exif = source->exifData();
      if (source->iccProfileDefined()) {
        const Exiv2::DataBuf* profile = source->iccProfile();
        icc.assign(profile->pData_, profile->pData_ + profile->size_);
      }
    } catch (const std::exception& e) {
      spdlog::debug("{}: its EXIF and ICC profile are not carried over: {}", meta.source.string(),
                    e.what());
      exif.clear();
      icc.clear();
    }
  }
  try {
    const std::unique_ptr<Exiv2::Image> image = OpenImage(path);
    image->readMetadata();
    if (!exif.empty()) {
      Exiv2::ExifThumb(exif).erase();
      for (const char* key : {"Exif.Photo.PixelXDimension", "Exif.Photo.PixelYDimension"}) {
        const auto it = exif.findKey(Exiv2::ExifKey(key));
        if (it != exif.end()) exif.erase(it);
      }
      exif["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(meta.width);
      exif["Exif.Photo.PixelYDimension"] = static_cast<uint32_t>(meta.height);
      image->setExifData(exif);
    }
    if (!icc.empty()) {
      Exiv2::DataBuf profile(icc.data(), static_cast<long>(icc.size()));
      image->setIccProfile(profile, true);
    }
    Exiv2::XmpData xmp = image->xmpData();
    const bool equirect_file =
        meta.stereo_layout.empty() || meta.stereo_layout == kVrPhotoStereoLayout;
    if (equirect_file && meta.cubemap_layout.empty()) {
      xmp["Xmp.GPano.ProjectionType"] = "equirectangular";
      xmp["Xmp.GPano.UsePanoramaViewer"] = "True";
      xmp["Xmp.GPano.FullPanoWidthPixels"] = std::to_string(meta.width);
      xmp["Xmp.GPano.FullPanoHeightPixels"] = std::to_string(meta.height);
      xmp["Xmp.GPano.CroppedAreaImageWidthPixels"] = std::to_string(meta.width);
      xmp["Xmp.GPano.CroppedAreaImageHeightPixels"] = std::to_string(meta.height);
      xmp["Xmp.GPano.CroppedAreaLeftPixels"] = "0";
      xmp["Xmp.GPano.CroppedAreaTopPixels"] = "0";
      if (meta.pose) {
        if (meta.pose->heading_deg) {
          xmp["Xmp.GPano.PoseHeadingDegrees"] = NumberText(*meta.pose->heading_deg);
        }
        if (meta.pose->pitch_deg)
          xmp["Xmp.GPano.PosePitchDegrees"] = NumberText(*meta.pose->pitch_deg);
        if (meta.pose->roll_deg)
          xmp["Xmp.GPano.PoseRollDegrees"] = NumberText(*meta.pose->roll_deg);
      }
    }
    if (!meta.stereo_layout.empty()) {
      xmp["Xmp.eyelevel.StereoLayout"] = meta.stereo_layout;
      xmp["Xmp.eyelevel.InterpupillaryDistanceMillimeters"] = NumberText(1000.0 * meta.ipd_m);
    }
    if (!meta.cubemap_layout.empty()) {
      xmp["Xmp.eyelevel.CubemapLayout"] = meta.cubemap_layout;
      if (!meta.cube_face.empty()) xmp["Xmp.eyelevel.CubeFace"] = meta.cube_face;
    }
    if (meta.capture_height_m) {
      xmp["Xmp.eyelevel.CaptureHeightMeters"] = NumberText(*meta.capture_height_m);
    }
    if (meta.eye_height_m) xmp["Xmp.eyelevel.EyeHeightMeters"] = NumberText(*meta.eye_height_m);
    xmp["Xmp.eyelevel.EyeShiftMeters"] = NumberText(meta.shift_m);
    if (!meta.method.empty()) xmp["Xmp.eyelevel.Method"] = meta.method;
    for (const auto& [key, value] : meta.extra_xmp) xmp[key] = value;
    image->setXmpData(xmp);
    image->writeMetadata();
  } catch (const std::exception& e) {
    throw Error(path.string() + ": cannot write the panorama metadata: " + e.what());
  }
}

std::map<std::string, std::string> DecodeXmpPacket(const std::string& packet,
                                                   const std::string& what) {
  InitialiseExiv2();
  const std::lock_guard<std::mutex> lock(Exiv2Mutex());
  Exiv2::XmpData xmp;
  int status = 0;
  try {
    status = Exiv2::XmpParser::decode(xmp, packet);
  } catch (const std::exception& e) {
    throw Error(what + " is not valid XMP: " + OneLine(e.what()));
  }
  if (status != 0) throw Error(what + " is not valid XMP (exiv2 cannot parse it)");
  std::map<std::string, std::string> properties;
  for (const Exiv2::Xmpdatum& datum : xmp) properties[datum.key()] = datum.toString();
  return properties;
}

}  // namespace eyelevel
