// `eyelevel export`: an LDI as a glTF 2.0 binary (.glb) and a manifest JSON for the web / VR
// viewer (web/). The scene is right-handed, +Y up, in metres, with its origin on the floor below
// the capture position (so WebXR `local-floor` coordinates line up): the capture eye is at
// (0, capture height, 0) and the panorama's centre looks along -Z. One node and mesh per LDI
// layer ("layer_0", ...), each with its own texture, KHR_materials_unlit, double-sided; built by
// BuildLdiMesh (export/ldi_mesh.h). The textures are JPEG or PNG (export/texture.h), capped in
// size and sampled with trilinear mipmapping (minFilter LINEAR_MIPMAP_LINEAR).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/export/ldi_mesh.h"
#include "eyelevel/ldi/ldi.h"
#include "eyelevel/ldi/ldi_io.h"

namespace eyelevel {

inline constexpr char kSceneManifestFormat[] = "eyelevel-scene";
inline constexpr int kSceneManifestVersion = 1;

struct GltfExportOptions {
  std::filesystem::path output;  // NAME.glb; the manifest NAME.json is written beside it.
  // Camera height in metres; default: the one stored in the LDI (an error when neither).
  std::optional<double> capture_height_m;
  LdiMeshOptions mesh;  // capture_height_m is filled from the above.
  std::string source;   // Provenance for the manifest (the LDI folder or the panorama).

  // Throws Error on bad values (naming the option).
  void Check() const;
};

struct GltfExportReport {
  std::filesystem::path glb, manifest;
  std::vector<int64_t> triangles_per_layer;
  int64_t triangles = 0, vertices = 0;
  int64_t full_resolution_triangles = 0;      // Without the planar simplification.
  int64_t lifted_floor_samples = 0;           // LdiMesh::lifted_floor_samples.
  int texture_width = 0, texture_height = 0;  // Of every layer texture (after the size cap).
  int64_t glb_bytes = 0;
  double seconds = 0.0;
};

// Exports `ldi` (with its stored metadata) as options.output and its manifest. Both files are
// written atomically. Throws Error on bad options or I/O failure.
GltfExportReport ExportLdiGltf(const Ldi& ldi, const LdiMetadata& metadata,
                               const GltfExportOptions& options);

// Loads the LDI folder `ldi_dir` (ldi/ldi_io.h) and exports it; options.source defaults to the
// folder's path.
GltfExportReport ExportLdiFolderGltf(const std::filesystem::path& ldi_dir,
                                     const GltfExportOptions& options);

// The manifest's path for a .glb path (same stem, .json).
std::filesystem::path SceneManifestPath(const std::filesystem::path& glb);

}  // namespace eyelevel
