// Fuzzes eyelevel::ReadDepth (image/io.h). The first byte picks the DepthReadOptions (units mm /
// stanford / m, and a --depth-scale among valid and invalid values); the rest is the depth file
// (float EXR / TIFF, 16-bit PNG, or anything else, which must be refused with an Error).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "fuzz_util.h"

#include "eyelevel/image/io.h"

namespace {

// Scales (metres per unit) the option byte can choose; 0, negative, NaN and inf must be refused.
constexpr double kScales[] = {0.001,
                              1.0 / 512.0,
                              1.0,
                              0.0,
                              -1.0,
                              1e300,
                              std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::infinity()};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  eyelevel::fuzz::InitialiseTarget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eyelevel;
  if (size < 1) return 0;
  // Option byte: bits 0-1 units (3 = mm again), bit 2 "scale set", bits 3-5 the scale.
  const uint8_t option = data[0];
  DepthReadOptions options;
  constexpr DepthUnits kUnits[] = {DepthUnits::kMillimetres, DepthUnits::kStanford,
                                   DepthUnits::kMetres, DepthUnits::kMillimetres};
  options.units = kUnits[option & 3];
  if (option & 4) options.scale = kScales[(option >> 3) & 7];
  const fuzz::InputFile file(fuzz::ScratchDir("depth") / "input.img", data + 1, size - 1);
  fuzz::ExpectOnlyError([&] {
    const DepthMap depth = ReadDepth(file.path(), options);
    EL_CHECK_EQ(depth.channels(), 1);
    // DESIGN.md: invalid is NaN, sky +inf, everything else a positive number of metres.
    for (const float d : depth.values()) EL_CHECK(std::isnan(d) || d > 0.0f);
  });
  return 0;
}
