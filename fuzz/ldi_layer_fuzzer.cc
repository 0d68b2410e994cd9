// Fuzzes eyelevel::LoadLdi (ldi/ldi_io.h) through one layer file: the fixture LDI's folder
// (ldi_fixture.h) with its valid manifest, where the first byte picks which of the ten layer
// files (layer 0 or 1; colour, depth, labels, links, matte) the remaining bytes replace. The file
// is put back after the run.
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_util.h"
#include "ldi_fixture.h"

#include "eyelevel/ldi/ldi_io.h"

namespace {

namespace fs = std::filesystem;

// The layer files in the order of the selector byte (SaveLdi's names).
constexpr const char* kLayerFiles[] = {"layer0_color.exr", "layer0_depth.exr",  "layer0_labels.png",
                                       "layer0_links.png", "layer0_matte.png",  "layer1_color.exr",
                                       "layer1_depth.exr", "layer1_labels.png", "layer1_links.png",
                                       "layer1_matte.png"};
constexpr size_t kNumLayerFiles = std::size(kLayerFiles);

struct Fixture {
  fs::path folder;
  std::vector<std::string> original;  // Bytes of each layer file, to put back.
};

const Fixture& GetFixture() {
  static const Fixture fixture = [] {
    Fixture f;
    f.folder = eyelevel::fuzz::ScratchDir("ldi_layer") / "scene.ldi";
    eyelevel::fuzz::SaveFixtureLdi(f.folder);
    for (const char* name : kLayerFiles) {
      std::ifstream in(f.folder / name, std::ios::binary);
      f.original.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      if (f.original.back().empty()) {
        std::fprintf(stderr, "fuzz: the fixture LDI has no %s\n", name);
        std::abort();
      }
    }
    return f;
  }();
  return fixture;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  eyelevel::fuzz::InitialiseTarget();
  GetFixture();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace eyelevel;
  if (size < 1) return 0;
  const Fixture& fixture = GetFixture();
  const size_t slot = data[0] % kNumLayerFiles;
  const fs::path path = fixture.folder / kLayerFiles[slot];
  fuzz::WriteBytes(path, data + 1, size - 1);
  fuzz::ExpectOnlyError([&] {
    const Ldi ldi = LoadLdi(fixture.folder);
    EL_CHECK_EQ(ldi.width(), fuzz::kFixtureWidth);
    EL_CHECK_EQ(ldi.height(), fuzz::kFixtureHeight);
  });
  const std::string& original = fixture.original[slot];
  fuzz::WriteBytes(path, reinterpret_cast<const uint8_t*>(original.data()), original.size());
  return 0;
}
