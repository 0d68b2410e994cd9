// Layer textures of the glTF export as headsets want them: the texels no triangle samples are
// filled from their surroundings (so mipmaps and bilinear filtering never pull black into a
// layer's sparse islands), the size is capped, and the encoding is PNG (lossless) or JPEG in
// memory. Sizes are not forced to powers of two: the export's sampler uses trilinear mipmapping,
// which WebGL2 (three.js has been WebGL2-only since r163), OpenGL ES 3 and Vulkan support for any
// size; only WebGL1 needed power-of-two mipmaps.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "eyelevel/image/image.h"

namespace eyelevel {

enum class TextureFormat { kPng, kJpeg };

// Largest texture side by default, sized for Quest-class standalone headsets: viewers upload
// decoded textures as uncompressed RGBA, so a 4096 x 2048 layer takes about 43 MiB of GPU memory
// with its mipmaps (an 8192 x 4096 one four times that), per layer.
inline constexpr int kDefaultMaxTextureSize = 4096;
inline constexpr int kMinTextureCap = 16;
inline constexpr int kMaxTextureCap = 16384;
inline constexpr int kDefaultTextureJpegQuality = 95;  // As adapt's --jpeg-quality.

// "png" or "jpeg" ("jpg" too), case-sensitive; throws Error naming --texture-format otherwise.
TextureFormat ParseTextureFormat(const std::string& text);
// "png" / "jpeg", as ParseTextureFormat reads them.
std::string TextureFormatName(TextureFormat format);
// The glTF image mimeType: "image/png" / "image/jpeg".
std::string TextureMimeType(TextureFormat format);

struct TextureOptions {
  // Largest width or height of a layer texture; larger ones are downscaled to fit (aspect kept).
  int max_size = kDefaultMaxTextureSize;
  // JPEG (the default) is lossy but about a quarter of PNG's size on a photograph; PNG keeps
  // every texel as the LDI has it.
  TextureFormat format = TextureFormat::kJpeg;
  int jpeg_quality = kDefaultTextureJpegQuality;  // 1..100; JPEG only.

  // Throws Error naming --max-texture or --texture-quality when out of range.
  void Check() const;
};

// Fills every texel of `texture` (any channel count) whose `known` value (one channel, same size)
// is 0 by pull-push: known texels are averaged down a pyramid of 2 x 2 blocks (wrapping in x, as
// the panorama does) until every coarse texel has a value, and each unknown texel then takes the
// bilinear interpolation of the filled level above it. Known texels are unchanged; with no known
// texel at all the texture is left as it is.
void FillEmptyTexels(ImageU8& texture, const ImageU8& known);

// The size of a width x height texture with neither side above max_size: both sides scaled by
// the same factor (each rounded, at least 1), or unchanged when they already fit.
std::pair<int, int> CappedTextureSize(int width, int height, int max_size);

// `texture` resized to CappedTextureSize by area averaging (OpenCV INTER_AREA: each texel is the
// mean of the source texels it covers, so the usual power-of-two ratios never mix texels across
// the seam); a copy when it already fits.
ImageU8 CapTextureSize(const ImageU8& texture, int max_size);

// A texture encoded for the glTF binary chunk.
struct EncodedTexture {
  std::vector<unsigned char> bytes;
  std::string mime_type;  // TextureMimeType(format).
};

// Encodes an RGB (3-channel, sRGB) texture as options.format (PNG: zlib level 6; JPEG:
// options.jpeg_quality, 4:2:0, optimised Huffman tables). Throws Error if encoding fails.
EncodedTexture EncodeTexture(const ImageU8& rgb, const TextureOptions& options);

}  // namespace eyelevel
