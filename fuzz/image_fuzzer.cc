// Fuzzes eyelevel::ReadColor (image/io.h): the bytes are one image file. OpenCV picks the decoder
// from the content (PNG, JPEG, WebP, TIFF, OpenEXR, Radiance HDR, and the other formats it was
// built with), not from the name, so the file needs no particular extension.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"

#include "eyelevel/image/io.h"

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  eyelevel::fuzz::InitialiseTarget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eyelevel;
  const fuzz::InputFile file(fuzz::ScratchDir("image") / "input.img", data, size);
  fuzz::ExpectOnlyError([&] {
    const ColorImage image = ReadColor(file.path());
    EL_CHECK_EQ(image.rgb.channels(), 3);
    EL_CHECK(!image.rgb.empty());
  });
  return 0;
}
