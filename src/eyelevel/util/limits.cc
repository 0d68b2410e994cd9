#include "eyelevel/util/limits.h"

#include <atomic>

#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {
std::atomic<int64_t> max_image_pixels{kDefaultMaxImagePixels};
}  // namespace

int64_t MaxImagePixels() { return max_image_pixels.load(std::memory_order_relaxed); }

void SetMaxImagePixels(int64_t pixels) {
  EL_CHECK_GT(pixels, 0);
  max_image_pixels.store(pixels, std::memory_order_relaxed);
}

void CheckImageSize(int64_t width, int64_t height, const std::string& what) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width <= 0 || height <= 0) throw Error(what + ": " + size + " is not a valid size");
  // Compared without overflow: width * height > limit  <=>  width > limit / height.
  if (width > MaxImagePixels() / height) {
    throw Error(what + ": " + size + " is larger than the limit of " +
                std::to_string(MaxImagePixels()) + " pixels (--max-pixels raises it)");
  }
}

}  // namespace eyelevel
