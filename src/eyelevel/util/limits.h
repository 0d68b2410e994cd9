// Process-wide size limits that keep hostile or mistaken input from exhausting memory or time.
#pragma once

#include <cstdint>
#include <string>

namespace eyelevel {

// Default pixel limit of every image read or made: 16384 x 8192 (a 16K panorama, 134 M pixels).
inline constexpr int64_t kDefaultMaxImagePixels = int64_t{16384} * 8192;

// The largest width x height an image may have, read from a file (checked from its header,
// before decoding) or asked for with an option (--size, perspective views). Set once at start-up
// (eyelevel --max-pixels); thread-safe to read.
int64_t MaxImagePixels();

// Sets MaxImagePixels(); `pixels` must be positive (EL_CHECK).
void SetMaxImagePixels(int64_t pixels);

// Throws Error("<what>: WxH is larger than the N-pixel limit (--max-pixels raises it)") when
// width * height exceeds MaxImagePixels(), or "<what>: WxH is not a valid size" when a side is not
// positive.
void CheckImageSize(int64_t width, int64_t height, const std::string& what);

}  // namespace eyelevel
