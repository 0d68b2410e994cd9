#include "eyelevel/image/io.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "eyelevel/image/decode.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

constexpr int64_t kRowGrain = 16;  // Rows per ParallelFor chunk in the pixel loops.

// Human-readable name of an OpenCV element type, for error messages.
std::string ElementTypeName(int depth) {
  switch (depth) {
    case CV_8U:
      return "8-bit";
    case CV_8S:
      return "signed 8-bit";
    case CV_16U:
      return "16-bit";
    case CV_16S:
      return "signed 16-bit";
    case CV_32S:
      return "signed 32-bit";
    case CV_32F:
      return "32-bit float";
    case CV_64F:
      return "64-bit float";
    case CV_16F:
      return "16-bit float";
    default:
      return "unknown";
  }
}

// Calls f(T{}) with T the element type of an OpenCV depth code (8/16-bit unsigned, float,
// double); returns false, without calling f, for any other element type.
template <typename F>
bool VisitElementType(int depth, F&& f) {
  switch (depth) {
    case CV_8U:
      f(uint8_t{});
      return true;
    case CV_16U:
      f(uint16_t{});
      return true;
    case CV_32F:
      f(float{});
      return true;
    case CV_64F:
      f(double{});
      return true;
    default:
      return false;
  }
}

// Index of the first colour channel in a decoded pixel: red for BGR(A), grey otherwise.
int FirstChannel(const cv::Mat& mat) { return mat.channels() >= 3 ? 2 : 0; }

// Decodes `path` with all channels and bit depth kept; `what` names the file's role in errors.
cv::Mat ReadMat(const fs::path& path, const std::string& what) {
  return DecodeImageFile(path, what);
}

// Encodes `mat` to `path` atomically; the format follows the extension of `path`.
void WriteMat(const fs::path& path, const cv::Mat& mat, const std::vector<int>& params,
              const std::string& what) {
  WriteAtomically(path, [&](const fs::path& tmp_path) {
    bool ok = false;
    try {
      ok = cv::imwrite(tmp_path.string(), mat, params);
    } catch (const cv::Exception& e) {
      throw Error(path.string() + ": cannot write " + what + " (" + OneLine(e.err) + ")");
    }
    if (!ok) throw Error(path.string() + ": cannot write " + what + " (the encoder failed)");
  });
}

// Throws Error unless `path` ends in `extension` (lower-case, with the dot).
void RequireExtension(const fs::path& path, const std::string& extension, const std::string& what) {
  const std::string ext = LowerExtension(path);
  if (ext != extension) {
    throw Error(path.string() + ": cannot write " + what + " with extension \"" + ext + "\" (use " +
                extension + ")");
  }
}

// Quantises a [0,1] value to an integer in [0, max_code], clamping and rounding to nearest; NaN
// maps to 0.
template <typename T>
T Quantise(float v, double max_code) {
  if (!(v > 0.0f)) return T{0};
  if (v >= 1.0f) return static_cast<T>(max_code);
  return static_cast<T>(std::floor(static_cast<double>(v) * max_code + 0.5));
}

// Maps a value from one colour encoding to another.
float Reencode(float v, ColorEncoding from, ColorEncoding to) {
  if (from == to) return v;
  return to == ColorEncoding::kLinear ? SrgbToLinear(v) : LinearToSrgb(v);
}

// Packs an RGB float image into a BGR cv::Mat of element type T, re-encoded to `target`. Integer
// types are clamped to [0,1] and quantised to [0, max_code]; float is copied unclamped.
template <typename T>
cv::Mat PackBgr(const ColorImage& image, ColorEncoding target, int cv_type, double max_code) {
  const ImageF& rgb = image.rgb;
  cv::Mat mat(rgb.height(), rgb.width(), cv_type);
  ParallelFor(
      0, rgb.height(),
      [&](int64_t y64) {
        const int y = static_cast<int>(y64);
        T* out = mat.ptr<T>(y);
        for (int x = 0; x < rgb.width(); ++x) {
          const float* in = rgb.pixel(x, y);
          for (int c = 0; c < 3; ++c) {
            const float v = Reencode(in[c], image.encoding, target);
            if constexpr (std::is_floating_point_v<T>) {
              out[3 * x + (2 - c)] = v;
            } else {
              out[3 * x + (2 - c)] = Quantise<T>(v, max_code);
            }
          }
        }
      },
      kRowGrain);
  return mat;
}

// Copies a single-channel 8-bit image into a cv::Mat, mapping each value through `map`.
template <typename F>
cv::Mat PackU8(const ImageU8& image, F&& map) {
  cv::Mat mat(image.height(), image.width(), CV_8UC1);
  for (int y = 0; y < image.height(); ++y) {
    uint8_t* out = mat.ptr<uint8_t>(y);
    for (int x = 0; x < image.width(); ++x) out[x] = map(image.at(x, y));
  }
  return mat;
}

// Checks what every 8-bit single-channel PNG writer needs: a .png name and a non-empty image.
void CheckSingleChannelPng(const fs::path& path, const ImageU8& image, const std::string& what) {
  RequireExtension(path, ".png", what);
  if (image.empty()) throw Error(path.string() + ": cannot write an empty " + what);
  EL_CHECK_EQ(image.channels(), 1);
}

}  // namespace

float SrgbToLinear(float v) {
  if (v <= 0.04045f) return v / 12.92f;
  return static_cast<float>(std::pow((static_cast<double>(v) + 0.055) / 1.055, 2.4));
}

float LinearToSrgb(float v) {
  if (v <= 0.0031308f) return v * 12.92f;
  return static_cast<float>(1.055 * std::pow(static_cast<double>(v), 1.0 / 2.4) - 0.055);
}

ColorImage ConvertEncoding(const ColorImage& image, ColorEncoding encoding) {
  ColorImage out = image;
  out.encoding = encoding;
  if (image.encoding == encoding) return out;
  float (*transfer)(float) = encoding == ColorEncoding::kLinear ? &SrgbToLinear : &LinearToSrgb;
  const int64_t row_values = static_cast<int64_t>(out.rgb.width()) * out.rgb.channels();
  float* values = out.rgb.data();
  ParallelFor(
      0, out.rgb.height(),
      [&](int64_t y) {
        float* row = values + y * row_values;
        for (int64_t i = 0; i < row_values; ++i) row[i] = transfer(row[i]);
      },
      kRowGrain);
  return out;
}

ColorImage ReadColor(const fs::path& path) {
  const cv::Mat mat = ReadMat(path, "image");
  ColorImage image;
  image.encoding =
      mat.depth() == CV_8U || mat.depth() == CV_16U ? ColorEncoding::kSrgb : ColorEncoding::kLinear;
  image.rgb = ImageF(mat.cols, mat.rows, 3);
  const int n = mat.channels();
  const bool ok = VisitElementType(mat.depth(), [&](auto tag) {
    using T = decltype(tag);
    // Integer codes map to [0,1]; float files are taken as they are.
    float divisor = 1.0f;
    if constexpr (std::is_same_v<T, uint8_t>) divisor = 255.0f;
    if constexpr (std::is_same_v<T, uint16_t>) divisor = 65535.0f;
    ParallelFor(
        0, mat.rows,
        [&](int64_t y64) {
          const int y = static_cast<int>(y64);
          const T* in = mat.ptr<T>(y);
          for (int x = 0; x < mat.cols; ++x) {
            const T* px = in + static_cast<ptrdiff_t>(x) * n;
            float* out = image.rgb.pixel(x, y);
            if (n >= 3) {
              out[0] = static_cast<float>(px[2]) / divisor;
              out[1] = static_cast<float>(px[1]) / divisor;
              out[2] = static_cast<float>(px[0]) / divisor;
            } else {
              out[0] = out[1] = out[2] = static_cast<float>(px[0]) / divisor;
            }
          }
        },
        kRowGrain);
  });
  if (!ok) {
    throw Error(path.string() + ": cannot read image (unsupported " + ElementTypeName(mat.depth()) +
                " pixels; use 8/16-bit PNG, JPEG, WebP, TIFF, EXR or HDR)");
  }
  return image;
}

void WriteColor(const fs::path& path, const ColorImage& image, bool sixteen_bit, int jpeg_quality) {
  const std::string ext = LowerExtension(path);
  const bool png = ext == ".png";
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  const bool exr = ext == ".exr";
  const bool webp = ext == ".webp";
  const bool tiff = ext == ".tif" || ext == ".tiff";
  if (!png && !jpeg && !exr && !webp && !tiff) {
    throw Error(path.string() + ": cannot write image with extension \"" + ext +
                "\" (use .png, .jpg, .jpeg, .webp, .tif, .tiff or .exr)");
  }
  if ((jpeg || webp) && sixteen_bit) {
    throw Error(path.string() + ": " + (jpeg ? "JPEG" : "WebP") +
                " is 8-bit only (use .png or .tif for 16-bit output)");
  }
  if ((jpeg || webp) && (jpeg_quality < 1 || jpeg_quality > 100)) {
    throw Error(path.string() + ": JPEG/WebP quality must be in [1, 100] (got " +
                std::to_string(jpeg_quality) + ")");
  }
  if (image.rgb.empty()) throw Error(path.string() + ": cannot write an empty image");
  EL_CHECK_EQ(image.rgb.channels(), 3);

  cv::Mat mat;
  std::vector<int> params;
  if (exr) {
    mat = PackBgr<float>(image, ColorEncoding::kLinear, CV_32FC3, 1.0);
    params = {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT};
  } else if (sixteen_bit) {
    mat = PackBgr<uint16_t>(image, ColorEncoding::kSrgb, CV_16UC3, 65535.0);
  } else {
    mat = PackBgr<uint8_t>(image, ColorEncoding::kSrgb, CV_8UC3, 255.0);
    if (jpeg) params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
    if (webp) params = {cv::IMWRITE_WEBP_QUALITY, jpeg_quality};
  }
  WriteMat(path, mat, params, "image");
}

DepthUnits ParseDepthUnits(const std::string& text) {
  if (text == "mm") return DepthUnits::kMillimetres;
  if (text == "stanford") return DepthUnits::kStanford;
  if (text == "m") return DepthUnits::kMetres;
  throw Error("unknown depth units \"" + text + "\" (use mm, stanford or m)");
}

DepthMap ReadDepth(const fs::path& path, const DepthReadOptions& options) {
  if (options.scale && !(std::isfinite(*options.scale) && *options.scale > 0.0)) {
    std::ostringstream message;
    message << path.string() << ": depth scale must be a positive number of metres per unit (got "
            << *options.scale << ")";
    throw Error(message.str());
  }
  const cv::Mat mat = ReadMat(path, "depth map");

  // Choose metres per unit and the invalid marker from the element type and the options.
  const int depth_type = mat.depth();
  const bool is_float = depth_type == CV_32F || depth_type == CV_64F;
  double metres_per_unit = 1.0;
  bool stanford_invalid = false;
  if (options.scale) {
    metres_per_unit = *options.scale;
  } else if (depth_type == CV_8U) {
    throw Error(path.string() +
                ": 8-bit depth maps have no standard unit; pass --depth-scale (metres per unit)");
  } else if (depth_type == CV_16U) {
    switch (options.units) {
      case DepthUnits::kMillimetres:
        metres_per_unit = 0.001;
        break;
      case DepthUnits::kStanford:
        metres_per_unit = 1.0 / 512.0;
        stanford_invalid = true;
        break;
      case DepthUnits::kMetres:
        metres_per_unit = 1.0;
        break;
    }
  } else if (!is_float) {
    throw Error(path.string() + ": cannot read depth map (unsupported " +
                ElementTypeName(depth_type) + " pixels; use float EXR/TIFF or 16-bit PNG)");
  }

  // Convert the first channel to metres; zero, negative and invalid codes become NaN.
  DepthMap depth(mat.cols, mat.rows, 1);
  const int n = mat.channels();
  const int channel = FirstChannel(mat);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const bool ok = VisitElementType(depth_type, [&](auto tag) {
    using T = decltype(tag);
    ParallelFor(
        0, mat.rows,
        [&](int64_t y64) {
          const int y = static_cast<int>(y64);
          const T* in = mat.ptr<T>(y);
          for (int x = 0; x < mat.cols; ++x) {
            const T code = in[static_cast<ptrdiff_t>(x) * n + channel];
            const bool invalid = stanford_invalid && static_cast<double>(code) == 65535.0;
            const float metres = static_cast<float>(static_cast<double>(code) * metres_per_unit);
            depth.at(x, y) = invalid || !(metres > 0.0f) ? nan : metres;
          }
        },
        kRowGrain);
  });
  if (!ok) {
    throw Error(path.string() + ": cannot read depth map (unsupported " +
                ElementTypeName(depth_type) + " pixels; use float EXR/TIFF or 16-bit PNG)");
  }
  return depth;
}

void WriteDepth(const fs::path& path, const DepthMap& depth) {
  RequireExtension(path, ".exr", "depth map");
  if (depth.empty()) throw Error(path.string() + ": cannot write an empty depth map");
  EL_CHECK_EQ(depth.channels(), 1);
  cv::Mat mat(depth.height(), depth.width(), CV_32FC1);
  for (int y = 0; y < depth.height(); ++y) {
    std::copy_n(depth.pixel(0, y), depth.width(), mat.ptr<float>(y));
  }
  WriteMat(path, mat, {cv::IMWRITE_EXR_TYPE, cv::IMWRITE_EXR_TYPE_FLOAT}, "depth map");
}

LabelMap ReadLabels(const fs::path& path) {
  const cv::Mat mat = ReadMat(path, "label map");
  if (mat.depth() != CV_8U) {
    throw Error(path.string() + ": label map must be 8-bit (got " + ElementTypeName(mat.depth()) +
                " pixels)");
  }
  // Grey files are taken as they are; colour files only when every pixel is grey.
  const int n = mat.channels();
  LabelMap labels(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    const uint8_t* in = mat.ptr<uint8_t>(y);
    for (int x = 0; x < mat.cols; ++x) {
      const uint8_t* px = in + static_cast<ptrdiff_t>(x) * n;
      if (n >= 3 && (px[0] != px[1] || px[1] != px[2])) {
        throw Error(path.string() + ": label map must be single-channel (pixel " +
                    std::to_string(x) + "," + std::to_string(y) +
                    " has different colour channels)");
      }
      if (px[0] >= kNumSemanticClasses) {
        throw Error(path.string() + ": label map has value " + std::to_string(px[0]) +
                    " at pixel " + std::to_string(x) + "," + std::to_string(y) +
                    "; DESIGN.md classes are 0 to " + std::to_string(kNumSemanticClasses - 1));
      }
      labels.at(x, y) = px[0];
    }
  }
  return labels;
}

void WriteLabels(const fs::path& path, const LabelMap& labels) {
  CheckSingleChannelPng(path, labels, "label map");
  WriteMat(path, PackU8(labels, [](uint8_t v) { return v; }), {}, "label map");
}

void WriteMask(const fs::path& path, const ImageU8& mask) {
  CheckSingleChannelPng(path, mask, "mask");
  WriteMat(path, PackU8(mask, [](uint8_t v) { return static_cast<uint8_t>(v != 0 ? 255 : 0); }), {},
           "mask");
}

void WriteInstances(const fs::path& path, const ImageU16& instances) {
  RequireExtension(path, ".png", "instance map");
  if (instances.empty()) throw Error(path.string() + ": cannot write an empty instance map");
  EL_CHECK_EQ(instances.channels(), 1);
  cv::Mat mat(instances.height(), instances.width(), CV_16UC1);
  std::memcpy(mat.data, instances.data(), instances.num_pixels() * sizeof(uint16_t));
  WriteMat(path, mat, {}, "instance map");
}

ImageU16 ReadInstances(const fs::path& path) {
  const cv::Mat mat = ReadMat(path, "instance map");
  if (mat.depth() != CV_16U || mat.channels() != 1) {
    throw Error(path.string() + ": instance map must be a single-channel 16-bit PNG");
  }
  ImageU16 instances(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(instances.pixel(0, y), mat.ptr<uint16_t>(y), sizeof(uint16_t) * mat.cols);
  }
  return instances;
}

ImageU8 ReadMask(const fs::path& path) {
  const cv::Mat mat = ReadMat(path, "mask");
  // A pixel is set when any colour channel (alpha excluded) is non-zero.
  const int n = mat.channels();
  const int colour_channels = n >= 3 ? 3 : 1;
  ImageU8 mask(mat.cols, mat.rows, 1);
  const bool ok = VisitElementType(mat.depth(), [&](auto tag) {
    using T = decltype(tag);
    for (int y = 0; y < mat.rows; ++y) {
      const T* in = mat.ptr<T>(y);
      for (int x = 0; x < mat.cols; ++x) {
        const T* px = in + static_cast<ptrdiff_t>(x) * n;
        bool set = false;
        for (int c = 0; c < colour_channels; ++c) set = set || px[c] != T{0};
        mask.at(x, y) = set ? 1 : 0;
      }
    }
  });
  if (!ok) {
    throw Error(path.string() + ": cannot read mask (unsupported " + ElementTypeName(mat.depth()) +
                " pixels)");
  }
  return mask;
}

}  // namespace eyelevel
