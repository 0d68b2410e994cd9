// Image<T>: a dense, row-major, interleaved image of `channels` values of type T per pixel.
// The type all modules exchange; OpenCV stays inside image/io.cc and the resamplers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <string>
#include <vector>

#include "eyelevel/util/error.h"
#include "eyelevel/util/huge_page_allocator.h"

namespace eyelevel {

// How colour values are encoded. kSrgb: display-referred sRGB in [0,1] (8/16-bit files).
// kLinear: scene-referred linear light (EXR, Radiance HDR), may exceed 1.
enum class ColorEncoding { kSrgb, kLinear };

template <typename T>
class Image {
 public:
  // Pixel storage; large images live on transparent huge pages (see HugePageAllocator).
  using Storage = std::vector<T, HugePageAllocator<T>>;

  Image() = default;
  Image(int width, int height, int channels, T fill = T{})
      : width_(width), height_(height), channels_(channels) {
    EL_CHECK_GE(width, 0);
    EL_CHECK_GE(height, 0);
    EL_CHECK_GT(channels, 0);
    const size_t count = static_cast<size_t>(width) * height * channels;
    try {
      data_.assign(count, fill);
    } catch (const std::bad_alloc&) {
      throw OutOfMemoryError("a " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                             std::to_string(channels) + " image of " + std::to_string(sizeof(T)) +
                             "-byte values, " +
                             ByteSizeText(static_cast<double>(count) * sizeof(T)));
    }
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  bool empty() const { return data_.empty(); }
  size_t num_pixels() const { return static_cast<size_t>(width_) * height_; }

  // Value of channel c at pixel (x, y); x is the column, y the row (row 0 at the top).
  T& at(int x, int y, int c = 0) { return data_[Index(x, y, c)]; }
  const T& at(int x, int y, int c = 0) const { return data_[Index(x, y, c)]; }

  // Pointer to the first channel of pixel (x, y).
  T* pixel(int x, int y) { return data_.data() + Index(x, y, 0); }
  const T* pixel(int x, int y) const { return data_.data() + Index(x, y, 0); }

  T* data() { return data_.data(); }
  const T* data() const { return data_.data(); }
  Storage& values() { return data_; }
  const Storage& values() const { return data_; }

  bool SameShape(const Image& other) const {
    return width_ == other.width_ && height_ == other.height_ && channels_ == other.channels_;
  }

 private:
  size_t Index(int x, int y, int c) const {
    return (static_cast<size_t>(y) * width_ + x) * channels_ + c;
  }

  int width_ = 0;
  int height_ = 0;
  int channels_ = 0;
  Storage data_;
};

using ImageF = Image<float>;
using ImageU8 = Image<uint8_t>;
using ImageU16 = Image<uint16_t>;

// A colour image with float values and the encoding they are in. RGB order, 3 channels.
struct ColorImage {
  ImageF rgb;
  ColorEncoding encoding = ColorEncoding::kSrgb;
};

// Radial depth in metres, one float per pixel; NaN or +inf = invalid / infinitely far (sky).
using DepthMap = ImageF;

// Semantic labels (DESIGN.md class ids), one uint8 per pixel.
using LabelMap = ImageU8;

// Number of DESIGN.md semantic classes: ids 0 (void) to 10 (structure).
inline constexpr int kNumSemanticClasses = 11;

}  // namespace eyelevel
