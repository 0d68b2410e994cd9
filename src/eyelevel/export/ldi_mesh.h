// The LDI as a triangle mesh for real-time viewers (DESIGN.md export/): one mesh per LDI layer,
// vertices at the samples' 3-D positions in the floor-origin world frame (metres, +Y up, image
// centre along -Z; the capture eye at (0, capture height, 0)), texture coordinates at the
// samples' pixel centres. A triangle exists only where the LDI's links connect its corners, so
// no triangle spans a cut depth edge: the same connectivity the renderer (render/ldi_render.h)
// draws. Planar parts of layer 0 are merged into fans of larger blocks whose deviation from the
// full-resolution mesh stays below an angular tolerance, with no T-junctions (every block keeps
// all of its border vertices, so neighbours of any size share their edges exactly). When the
// capture shows a floor (labels), inpainted samples below the floor plane are lifted onto it
// unless the captured surface their hidden region continues lies lower
// (LdiMesh::lifted_floor_samples), so no vertex is below the floor where the capture is not.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eyelevel/export/texture.h"
#include "eyelevel/image/image.h"
#include "eyelevel/ldi/ldi.h"

namespace eyelevel {

// How the glTF export stores the mesh geometry. kMeshopt: every vertex attribute and index
// bufferView compressed losslessly with meshoptimizer (glTF extension EXT_meshopt_compression,
// required; float32 positions and texture coordinates are kept, so the decoded geometry is the
// uncompressed one exactly, with triangles and vertices reordered for the vertex cache).
enum class GeometryCompression { kNone, kMeshopt };

// "none" / "meshopt"; throws Error (naming --geometry-compression) on anything else.
GeometryCompression ParseGeometryCompression(const std::string& text);
std::string GeometryCompressionName(GeometryCompression compression);

struct LdiMeshOptions {
  double capture_height_m = 1.6;  // Camera height above the floor: the world origin's offset.
  double sky_radius_m = 1000.0;   // Sky samples (+inf depth) are placed on this sphere.
  // Largest angular deviation, in degrees, that merging planar cells may cause as seen from any
  // eye within max_eye_offset_m of the capture eye; 0 keeps every cell (two triangles per linked
  // pixel quad). The default is a quarter pixel of a 1024-wide panorama.
  double simplify_tolerance_deg = 0.088;
  // Largest merged block, in degrees of longitude (rounded down to a power-of-two pixel count of
  // at least 4; 0 = no merging). The default is 16 pixels of a 1024-wide panorama.
  double max_block_deg = 5.625;
  double max_eye_offset_m = 0.5;  // Eye displacement the tolerance holds for (radial errors).
  // The layer textures: BuildLdiMesh caps their size (texture.max_size); the glTF export encodes
  // them (texture.format, texture.jpeg_quality).
  TextureOptions texture = {};
  // The glTF export's geometry encoding (BuildLdiMesh ignores it).
  GeometryCompression geometry_compression = GeometryCompression::kMeshopt;

  // Throws Error on out-of-range values.
  void Check() const;
};

// One layer's mesh. Vertices are unique per (sample, side of the +-180 degree seam): a triangle
// crossing the seam uses u + 1 on its left-side vertices (texture wrap mode REPEAT in u).
struct LayerMesh {
  std::vector<float> positions;   // x, y, z per vertex (metres, world frame).
  std::vector<float> uvs;         // u, v per vertex; u = (x + 0.5) / W (+1 across the seam),
                                  // v = (y + 0.5) / H, v = 0 at the top (glTF convention).
  std::vector<uint32_t> indices;  // Three per triangle, counter-clockwise seen from the eye.
  // W x H x 3 sRGB (downscaled to fit options.texture.max_size): the colours this layer's
  // triangles use, every other texel filled from its surroundings (FillEmptyTexels).
  ImageU8 texture;
  int64_t num_triangles() const { return static_cast<int64_t>(indices.size() / 3); }
  int64_t num_vertices() const { return static_cast<int64_t>(positions.size() / 3); }
};

struct LdiMesh {
  std::vector<LayerMesh> layers;  // layers[k]: triangles whose highest-layer corner is layer k.
  int64_t full_resolution_triangles = 0;  // Triangle count without simplification.
  int64_t texel_conflicts = 0;  // Texels two samples of one layer mesh wanted (first kept).
  // Inpainted samples moved up onto the floor (or the captured surface they continue).
  int64_t lifted_floor_samples = 0;
  int64_t num_triangles() const;
};

// Builds the mesh of `ldi`. Deterministic; the LDI is not modified.
LdiMesh BuildLdiMesh(const Ldi& ldi, const LdiMeshOptions& options);

}  // namespace eyelevel
