// Strict image decoding: the format is recognised from the file's first bytes, the size is read
// from its header and checked against MaxImagePixels() (util/limits.h) before any pixel is
// decoded, and a truncated or corrupt file is an Error naming it. The codec libraries never print
// on their own: PNG and JPEG are decoded here with libpng and libjpeg and their own error
// handlers; WebP, TIFF, OpenEXR and Radiance HDR go through OpenCV (silent, see eyelevel.cc) after
// the header check.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

namespace eyelevel {

// The image formats the readers accept.
enum class ImageFormat { kPng, kJpeg, kWebp, kTiff, kExr, kHdr };

// What a file's header says.
struct ImageHeader {
  ImageFormat format = ImageFormat::kPng;
  int64_t width = 0;
  int64_t height = 0;
  // Bits per channel: 8 (JPEG, WebP, 8-bit PNG/TIFF), 16 (16-bit PNG/TIFF), 1-4 for low-depth
  // PNG, 32 for float EXR, TIFF and Radiance HDR (16 for half-float EXR is reported as 32).
  int bits = 8;
};

// Human-readable format name ("PNG", "JPEG", ...).
const char* ImageFormatName(ImageFormat format);

// Reads only the header of `path`. Throws Error naming the file and its role `what` when it is not
// a readable regular file, not one of the formats above, its header is cut short or corrupt, or
// its size is over the pixel limit.
ImageHeader ReadImageHeader(const std::filesystem::path& path, const std::string& what);

// Decodes `path` with all channels and the bit depth kept, in OpenCV's layout (1 = grey, 3 = BGR,
// 4 = BGRA; 8/16-bit or float). Throws Error as ReadImageHeader, and when the pixel data is cut
// short or corrupt.
cv::Mat DecodeImageFile(const std::filesystem::path& path, const std::string& what);

}  // namespace eyelevel
