// Reading and writing colour images, depth maps and label maps, following DESIGN.md.
// Every function throws eyelevel::Error with a one-line message naming the file on failure.
// Writers are atomic: a temporary file in the same folder is renamed on success.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "eyelevel/image/image.h"

namespace eyelevel {

// Reads PNG (8/16-bit), JPEG, WebP, TIFF, OpenEXR or Radiance HDR as 3-channel RGB floats.
// 8/16-bit files are kSrgb in [0,1]; EXR and HDR are kLinear. Grey images are expanded to RGB,
// alpha is dropped.
ColorImage ReadColor(const std::filesystem::path& path);

// Writes a colour image; the format follows the extension: .png and .tif/.tiff (8-bit, or 16-bit
// when `sixteen_bit`), .jpg/.jpeg and .webp (8-bit, quality `jpeg_quality`), .exr (float,
// linear). Values are converted from image.encoding to the file's encoding (sRGB for the integer
// formats, linear for EXR) and clamped.
void WriteColor(const std::filesystem::path& path, const ColorImage& image,
                bool sixteen_bit = false, int jpeg_quality = 95);

// How integer depth files are converted to metres.
enum class DepthUnits {
  kMillimetres,  // 1 unit = 1 mm, 0 = invalid (Structured3D; default for 16-bit PNG)
  kStanford,     // 1 unit = 1/512 m, 0 and 65535 = invalid (Stanford2D3D)
  kMetres,       // 1 unit = 1 m (only meaningful for float files)
};

// Options for reading depth maps.
struct DepthReadOptions {
  DepthUnits units = DepthUnits::kMillimetres;  // Units of integer files.
  std::optional<double> scale;                  // Metres per unit; overrides `units` if set.
};

// Parses "mm" / "stanford" / "m" (throws Error otherwise).
DepthUnits ParseDepthUnits(const std::string& text);

// Reads a radial depth map in metres: float EXR/TIFF (metres, unless `options.scale` is set) or
// 16-bit PNG/TIFF converted by `options`. Zero, negative and invalid markers become NaN; +inf stays
// +inf (sky). Multi-channel files: the first channel is used.
DepthMap ReadDepth(const std::filesystem::path& path, const DepthReadOptions& options = {});

// Writes a single-channel float EXR in metres (NaN / inf are kept). The extension must be .exr.
void WriteDepth(const std::filesystem::path& path, const DepthMap& depth);

// Reads an 8-bit single-channel label PNG (DESIGN.md class ids); a value outside 0 to
// kNumSemanticClasses - 1 is an Error naming the pixel.
LabelMap ReadLabels(const std::filesystem::path& path);

// Writes an 8-bit single-channel PNG (labels, masks). The extension must be .png.
void WriteLabels(const std::filesystem::path& path, const LabelMap& labels);

// Writes a binary mask as an 8-bit PNG with 255 where mask != 0 and 0 elsewhere.
void WriteMask(const std::filesystem::path& path, const ImageU8& mask);

// Writes / reads a single-channel 16-bit PNG of instance ids.
void WriteInstances(const std::filesystem::path& path, const ImageU16& instances);
ImageU16 ReadInstances(const std::filesystem::path& path);

// Reads a mask PNG: any non-zero value counts as set (returned as 1).
ImageU8 ReadMask(const std::filesystem::path& path);

// sRGB transfer functions on [0,1] values (IEC 61966-2-1).
float SrgbToLinear(float v);
float LinearToSrgb(float v);

// Returns `image` converted to `encoding` (a copy; no-op conversion when already there).
ColorImage ConvertEncoding(const ColorImage& image, ColorEncoding encoding);

}  // namespace eyelevel
