// Furniture catalogues of Sweet Home 3D (`.sh3f` files, installed by the Debian package
// sweethome3d-furniture): zip archives holding PluginFurnitureCatalog.properties (every model's
// name, category, size in cm, model path, creator) and textured OBJ/MTL models. Read with libzip
// and tinyobjloader; textures decoded with OpenCV from memory. Models are loaded on demand and
// cached; each is scaled to its catalogue size and carries its materials (colour, texture,
// opacity, specular) and a DESIGN.md semantic label derived from its category and name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/image/image.h"

namespace eyelevel {

// A light source of a lamp model (catalogue lightSourceX/Y/Z/Color/Diameter).
struct CatalogueLight {
  // In the model's frame after scaling (x right, y up from its base, z to its front; the model's
  // box is centred on x and z), metres.
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
  float diameter_m = 0.05f;
  Eigen::Vector3f color = Eigen::Vector3f::Ones();  // Linear RGB of lightSourceColor (power).
};

// One entry of a catalogue's PluginFurnitureCatalog.properties.
struct CatalogueEntry {
  std::string id;        // "id#N", unique within the catalogue set, e.g. "Blend Swap CC-0#bed1".
  std::string name;      // "Bed".
  std::string category;  // "Bedroom", "Kitchen", "Doors and windows", "Exterior", ...
  std::string creator;   // Author, for the credits (may be empty).
  std::string license;   // The catalogue's license line ("Public domain", "CC-BY", ...).
  std::filesystem::path catalogue;  // The .sh3f file it comes from.
  std::string model_path;           // Path of the OBJ inside the zip, without the leading '/'.
  // Size after scaling, metres: x = width, y = height, z = depth (catalogue cm / 100).
  Eigen::Vector3f size_m = Eigen::Vector3f::Ones();
  float elevation_m = 0.0f;     // Height above the floor it is placed at (catalogue "elevation").
  float drop_on_top_m = -1.0f;  // Height of the surface things can stand on; -1 when none.
  bool door_or_window = false;
  bool staircase = false;
  bool light = false;                  // Has lightSource entries (a lamp).
  std::vector<CatalogueLight> lights;  // Its light sources.
  // "modelRotation" of the catalogue (row-major 3x3, applied to the OBJ before scaling);
  // identity when absent.
  Eigen::Matrix3f model_rotation = Eigen::Matrix3f::Identity();
  uint8_t label = 5;  // DESIGN.md class, from CatalogueLabel().
};

// DESIGN.md class of a model from its category and name: Characters -> person (8),
// Vehicles -> vehicle (9), Doors and windows / Staircases -> structure (10), trees, plants,
// flowers, bushes, hedges, grass -> vegetation (7), fences, gates, columns, poles -> structure
// (10), lamps and lights, small items (food, dishes, books, vases, ...; or any model whose largest
// side is under 0.35 m) and rugs or carpets -> object (6); the rest
// (beds, sofas, tables, cabinets, bathtubs, ...) -> furniture (5). Never returns 0, 2, 3 or 4.
uint8_t CatalogueLabel(const std::string& category, const std::string& name,
                       const Eigen::Vector3f& size_m);

// A material of a model, from its MTL file.
struct ModelMaterial {
  std::string name;
  Eigen::Vector3f diffuse = Eigen::Vector3f(0.7f, 0.7f, 0.7f);  // Kd, linear RGB.
  Eigen::Vector3f specular = Eigen::Vector3f::Zero();           // Ks, linear RGB.
  float shininess = 0.0f;                                       // Ns (Phong exponent).
  float opacity = 1.0f;                                         // d, or 1 - Tr; below 1 for glass.
  int texture = -1;  // map_Kd: index into ModelMesh::textures, or -1.
  Eigen::Vector3f emission = Eigen::Vector3f::Zero();  // Ke, when present.
};

// A model's triangles, scaled to its catalogue size: the bounding box of `positions` is
// [-sx/2, sx/2] x [0, sy] x [-sz/2, sz/2] (floor-standing, centred on x and z), after the
// catalogue's modelRotation. The front of the model faces +Z, as in Sweet Home 3D.
struct ModelMesh {
  std::vector<Eigen::Vector3f> positions;  // One per vertex.
  std::vector<Eigen::Vector3f> normals;    // One per vertex (unit), from the OBJ or computed.
  std::vector<Eigen::Vector2f> uvs;        // One per vertex; (0, 0) when the OBJ has none.
  std::vector<uint32_t> indices;           // 3 per triangle.
  std::vector<int> triangle_material;      // Per triangle: index into `materials`.
  std::vector<ModelMaterial> materials;    // At least one.
  // map_Kd images, linear RGB, 3 channels (alpha dropped), at most `max_texture_size` per side.
  std::vector<ImageF> textures;
  size_t num_triangles() const { return triangle_material.size(); }
};

class FurnitureCatalogue {
 public:
  // Reads the properties of every .sh3f file given (sorted by path). A file that is missing, not
  // a zip, or has no PluginFurnitureCatalog.properties throws Error naming it. Entries without a
  // model or a size are skipped.
  static FurnitureCatalogue Load(const std::vector<std::filesystem::path>& files,
                                 int max_texture_size = 256);

  // The .sh3f files that scripts/setup-deps.sh installs (sweethome3d-furniture), sorted;
  // empty when the package is missing.
  static std::vector<std::filesystem::path> DefaultFiles();

  FurnitureCatalogue();
  ~FurnitureCatalogue();
  FurnitureCatalogue(FurnitureCatalogue&&) noexcept;
  FurnitureCatalogue& operator=(FurnitureCatalogue&&) noexcept;

  const std::vector<CatalogueEntry>& entries() const { return entries_; }
  bool empty() const { return entries_.empty(); }

  // Indices of the entries whose label is `label` / whose category is `category` (exact match).
  std::vector<int> WithLabel(uint8_t label) const;
  std::vector<int> InCategory(const std::string& category) const;

  // The mesh of entry `index`, loaded on first use and cached (thread-safe). Throws Error naming
  // the catalogue and the model when the OBJ is missing or cannot be parsed or has no triangles;
  // a missing or undecodable texture is a warning (stderr, once) and the material keeps its
  // colour.
  const ModelMesh& Mesh(int index) const;

 private:
  struct Archive;
  std::vector<CatalogueEntry> entries_;
  std::vector<int> entry_archive_;                          // Per entry: index into archives_.
  std::vector<std::unique_ptr<Archive>> archives_;          // Open zip files.
  mutable std::vector<std::unique_ptr<ModelMesh>> meshes_;  // Per entry, lazily.
  mutable std::unique_ptr<std::mutex> mutex_;
  int max_texture_size_ = 256;
};

}  // namespace eyelevel
