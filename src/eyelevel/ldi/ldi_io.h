// The on-disk LDI ("SCENE.ldi"): a folder with a versioned manifest.json and per layer k
// four lossless images of the panorama's size:
//   layer<k>_color.exr   float RGB in the manifest's colour encoding,
//   layer<k>_depth.exr   float radial depth in metres (+inf = sky, NaN = no sample at the pixel),
//   layer<k>_labels.png  uint8 DESIGN.md classes,
//   layer<k>_links.png   uint8 RGBA = the layer index + 1 of the linked neighbour to the right,
//                        left, up and down (0 = no link; up/down over a pole as in ldi.h),
//   layer<k>_matte.png   uint8 RGB: R / G = the sample's matte toward its up / down
//                        neighbour (0..254; 255 = none), B unused.
// Written atomically (a temporary folder renamed into place); build once, render many.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "eyelevel/ldi/ldi.h"

namespace eyelevel {

inline constexpr int kLdiFormatVersion = 1;

// Provenance stored in the manifest.
struct LdiMetadata {
  std::string source;                      // Input panorama the LDI was built from.
  std::optional<double> capture_height_m;  // Camera height above the floor, when known.
  std::string inpainter;                   // Inpainter used for the hidden layers.
  double max_shift_m = 0.0;                // Largest |dy| the layers were synthesized for.
};

// Writes `ldi` to the folder `path` (replacing an existing LDI folder there; refusing to
// replace anything else). Throws Error on I/O failure, leaving no partial output.
void SaveLdi(const std::filesystem::path& path, const Ldi& ldi, const LdiMetadata& metadata);

// Throws Error, before any work, when SaveLdi(path, ...) would fail for want of a parent folder or
// refuse to replace what is at `path` (not an LDI, or holding files that are not the LDI's).
void CheckLdiOutput(const std::filesystem::path& path);

// Reads an LDI folder written by SaveLdi; throws Error naming the file and the problem (missing
// files, unknown format version, sizes that disagree, broken links).
Ldi LoadLdi(const std::filesystem::path& path, LdiMetadata* metadata = nullptr);

}  // namespace eyelevel
