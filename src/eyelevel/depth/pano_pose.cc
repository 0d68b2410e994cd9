#include "eyelevel/depth/pano_pose.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/level.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"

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
  });
}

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
    // exiv2 0.27 returns a std::auto_ptr; hold the image in a unique_ptr instead.
    std::unique_ptr<Exiv2::Image> image(Exiv2::ImageFactory::open(path.string()).release());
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

}  // namespace eyelevel
