// Fuzzes eyelevel::LoadLdi (ldi/ldi_io.h) through its manifest: the bytes are manifest.json of a
// folder that also holds the valid layer files of the fixture LDI (ldi_fixture.h), so the JSON's
// sizes, version, encoding and layer list reach the layer reading and the link restoring.
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "ldi_fixture.h"

#include "eyelevel/ldi/ldi_io.h"

namespace {

const std::filesystem::path& LdiFolder() {
  static const std::filesystem::path folder = [] {
    const std::filesystem::path path = eyelevel::fuzz::ScratchDir("ldi_manifest") / "scene.ldi";
    eyelevel::fuzz::SaveFixtureLdi(path);
    return path;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  eyelevel::fuzz::InitialiseTarget();
  LdiFolder();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eyelevel;
  // The manifest stays after the run (the next input replaces it): LoadLdi needs none other.
  fuzz::WriteBytes(LdiFolder() / "manifest.json", data, size);
  fuzz::ExpectOnlyError([&] {
    LdiMetadata metadata;
    const Ldi ldi = LoadLdi(LdiFolder(), &metadata);
    EL_CHECK_GE(ldi.num_samples(), static_cast<size_t>(ldi.width()) * ldi.height());
  });
  return 0;
}
