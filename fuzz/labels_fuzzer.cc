// Fuzzes the integer map readers of image/io.h on one file: ReadLabels (8-bit semantic labels),
// ReadMask (any non-zero colour channel is set) and ReadInstances (16-bit instance ids).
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
  const fuzz::InputFile file(fuzz::ScratchDir("labels") / "input.png", data, size);
  fuzz::ExpectOnlyError([&] {
    const LabelMap labels = ReadLabels(file.path());
    EL_CHECK_EQ(labels.channels(), 1);
  });
  fuzz::ExpectOnlyError([&] {
    const ImageU8 mask = ReadMask(file.path());
    EL_CHECK_EQ(mask.channels(), 1);
    for (const uint8_t v : mask.values()) EL_CHECK(v == 0 || v == 1);
  });
  fuzz::ExpectOnlyError([&] {
    const ImageU16 instances = ReadInstances(file.path());
    EL_CHECK_EQ(instances.channels(), 1);
  });
  return 0;
}
