// Fuzzes eyelevel::ReadPanoPose (depth/pano_pose.h): the bytes are one image file whose Photo
// Sphere XMP (GPano) exiv2 parses (JPEG, PNG, WebP, TIFF and the other formats exiv2 knows, picked
// by content). pano_pose.cc (and level.cc) are compiled into this target instead of linking
// eyelevel_depth, which would pull in LibTorch (fuzz/CMakeLists.txt).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "fuzz_util.h"

#include "eyelevel/depth/pano_pose.h"

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  eyelevel::fuzz::InitialiseTarget();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eyelevel;
  const fuzz::InputFile file(fuzz::ScratchDir("xmp") / "input.img", data, size);
  fuzz::ExpectOnlyError([&] {
    const std::optional<PanoPose> pose = ReadPanoPose(file.path());
    if (!pose) return;
    // The documented ranges hold for every pose returned.
    if (pose->heading_deg) EL_CHECK(*pose->heading_deg >= 0.0 && *pose->heading_deg < 360.0);
    if (pose->pitch_deg) EL_CHECK(std::abs(*pose->pitch_deg) <= 90.0);
    if (pose->roll_deg) EL_CHECK(std::abs(*pose->roll_deg) <= 180.0);
    EL_CHECK(pose->LevelingRotation().allFinite());
  });
  return 0;
}
