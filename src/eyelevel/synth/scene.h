// A synthetic scene: one triangle soup (world frame of DESIGN.md, +Y up, metres, ground at
// y = 0 below the camera) whose triangles point to objects carrying material, semantic label
// and instance id, plus lighting and the camera position. Built by the family generators
// (families.h), traced by SceneTracer (tracer.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/environment.h"
#include "eyelevel/synth/textures.h"

namespace eyelevel {

// Instance id of the flat ground / floor the camera stands on. Camera heights are measured
// from it; other floor-like surfaces (kerbs, mounds, rugs) have their own instance ids.
constexpr uint16_t kGroundInstance = 1;

struct SceneObject {
  Material material;
  uint8_t label = 0;      // DESIGN.md semantic class.
  uint16_t instance = 0;  // Instance id (0 = none).
  bool emissive = false;  // Lamps and windows: shown at `material.base` brightness, unlit.

  // Light transport of the path tracer (generator 3; SceneTracer::Render ignores these).
  Eigen::Vector3f emission = Eigen::Vector3f::Zero();  // Area-light radiance, linear RGB.
  // Albedo source: a texture sampled at the vertex uvs times `tint` (catalogue models), else
  // `tint` alone when `flat`, else the procedural material.
  const ImageF* texture = nullptr;  // Linear RGB; owned by the catalogue, outlives the scene.
  bool flat = false;
  Eigen::Vector3f tint = Eigen::Vector3f::Ones();
  float specular = 0.0f;  // Weight of the glossy lobe in [0, 1] (floors 0.02..0.1, mirrors 1).
  float gloss_exponent = 0.0f;  // Phong exponent of the glossy lobe; 0 = a perfect mirror.
  float opacity = 1.0f;         // Chance that a colour ray stops here; glass is below 1.
  Eigen::Vector3f transmission = Eigen::Vector3f::Ones();  // Tint of what is seen through it.
  // A window pane: colour rays pass through it to the environment, and next-event estimation
  // samples it as a light showing the environment (a portal).
  bool portal = false;
};

struct PointLight {
  Eigen::Vector3d position;
  Eigen::Vector3f intensity;  // Linear RGB radiant intensity (W/sr, relative units).
};

struct SceneLighting {
  bool outdoor = false;
  Eigen::Vector3d sun_direction = Eigen::Vector3d(0.3, 0.8, 0.2).normalized();  // Toward the sun.
  Eigen::Vector3f sun_color = Eigen::Vector3f(3.0f, 2.8f, 2.5f);
  Eigen::Vector3f sky_zenith = Eigen::Vector3f(0.25f, 0.45f, 0.9f);
  Eigen::Vector3f sky_horizon = Eigen::Vector3f(0.75f, 0.85f, 1.0f);
  Eigen::Vector3f ambient = Eigen::Vector3f(0.35f, 0.35f, 0.38f);  // Scaled by occlusion.
  std::vector<PointLight> lights;                                  // Indoor lights, with shadows.
  double ao_distance_m = 1.0;  // Reach of ambient-occlusion rays.
  // Path tracer (generator 3): the environment seen outdoors and through windows (portals);
  // none = black.
  std::shared_ptr<const EnvironmentMap> environment;
};

class SynthScene {
 public:
  std::string family;
  uint64_t seed = 0;
  Eigen::Vector2d camera_xz = Eigen::Vector2d::Zero();  // Camera position on the ground (y = 0).
  SceneLighting lighting;
  std::vector<int> models_used;  // Catalogue entries placed (photoreal families).
  std::string environment_name;  // HDRI lighting the scene (photoreal families), or empty.

  // Adds an object and returns its index.
  int AddObject(const SceneObject& object);
  const std::vector<SceneObject>& objects() const { return objects_; }

  // Geometry builders; every triangle belongs to object `object`.
  void AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                   int object);
  void AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
               const Eigen::Vector3d& d, int object);
  // Axis-aligned box [lo, hi], rotated by yaw_rad about the vertical axis through its centre.
  void AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int object, double yaw_rad = 0);
  // Vertical cylinder (or cone when radius_top differs) standing on `base`.
  void AddCylinder(const Eigen::Vector3d& base, double radius, double height, int object,
                   int segments = 16, double radius_top = -1.0);
  // Ellipsoid with centre and semi-axes.
  void AddEllipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, int object,
                    int segments = 12);
  // A height field over [x0, x1] x [z0, z1] with n x n cells.
  template <typename HeightFn>
  void AddHeightField(double x0, double x1, double z0, double z1, int n, HeightFn&& height,
                      int object) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        auto at = [&](int a, int b) {
          const double x = x0 + (x1 - x0) * a / n, z = z0 + (z1 - z0) * b / n;
          return Eigen::Vector3d(x, height(x, z), z);
        };
        AddQuad(at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j), object);
      }
    }
  }

  // A triangle of shared vertices with normals and texture coordinates (catalogue meshes).
  uint32_t AddShadedVertex(const Eigen::Vector3d& p, const Eigen::Vector3f& normal,
                           const Eigen::Vector2f& uv);
  void AddIndexedTriangle(uint32_t a, uint32_t b, uint32_t c, int object);

  const std::vector<float>& vertices() const { return vertices_; }  // x y z per vertex.
  // Per vertex: unit normal (x y z; zero where the face normal applies) and uv (u v).
  const std::vector<float>& vertex_normals() const { return normals_; }
  const std::vector<float>& vertex_uvs() const { return uvs_; }
  const std::vector<uint32_t>& indices() const { return indices_; }  // 3 per triangle.
  const std::vector<uint32_t>& triangle_objects() const { return triangle_object_; }
  size_t num_triangles() const { return triangle_object_.size(); }

 private:
  uint32_t AddVertex(const Eigen::Vector3d& p);

  std::vector<SceneObject> objects_;
  std::vector<float> vertices_;
  std::vector<float> normals_;
  std::vector<float> uvs_;
  std::vector<uint32_t> indices_;
  std::vector<uint32_t> triangle_object_;
};

}  // namespace eyelevel
