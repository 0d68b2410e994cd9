#include "eyelevel/synth/scene.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"

namespace eyelevel {

int SynthScene::AddObject(const SceneObject& object) {
  objects_.push_back(object);
  return static_cast<int>(objects_.size()) - 1;
}

uint32_t SynthScene::AddVertex(const Eigen::Vector3d& p) {
  vertices_.push_back(static_cast<float>(p.x()));
  vertices_.push_back(static_cast<float>(p.y()));
  vertices_.push_back(static_cast<float>(p.z()));
  normals_.insert(normals_.end(), {0.0f, 0.0f, 0.0f});
  uvs_.insert(uvs_.end(), {0.0f, 0.0f});
  return static_cast<uint32_t>(vertices_.size() / 3 - 1);
}

uint32_t SynthScene::AddShadedVertex(const Eigen::Vector3d& p, const Eigen::Vector3f& normal,
                                     const Eigen::Vector2f& uv) {
  const uint32_t index = AddVertex(p);
  std::copy(normal.data(), normal.data() + 3, normals_.end() - 3);
  std::copy(uv.data(), uv.data() + 2, uvs_.end() - 2);
  return index;
}

void SynthScene::AddIndexedTriangle(uint32_t a, uint32_t b, uint32_t c, int object) {
  EL_CHECK_GE(object, 0);
  EL_CHECK_LT(object, static_cast<int>(objects_.size()));
  const auto n = static_cast<uint32_t>(vertices_.size() / 3);
  EL_CHECK_LT(a, n);
  EL_CHECK_LT(b, n);
  EL_CHECK_LT(c, n);
  indices_.insert(indices_.end(), {a, b, c});
  triangle_object_.push_back(static_cast<uint32_t>(object));
}

void SynthScene::AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, int object) {
  EL_CHECK_GE(object, 0);
  EL_CHECK_LT(object, static_cast<int>(objects_.size()));
  indices_.push_back(AddVertex(a));
  indices_.push_back(AddVertex(b));
  indices_.push_back(AddVertex(c));
  triangle_object_.push_back(static_cast<uint32_t>(object));
}

void SynthScene::AddQuad(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& c, const Eigen::Vector3d& d, int object) {
  AddTriangle(a, b, c, object);
  AddTriangle(a, c, d, object);
}

void SynthScene::AddBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int object,
                        double yaw_rad) {
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Eigen::Vector3d c[8];
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                                 (i & 4) ? hi.z() : lo.z());
    c[i] = centre + rotation * (corner - centre);
  }
  AddQuad(c[0], c[1], c[3], c[2], object);  // z = lo
  AddQuad(c[4], c[6], c[7], c[5], object);  // z = hi
  AddQuad(c[0], c[4], c[5], c[1], object);  // y = lo
  AddQuad(c[2], c[3], c[7], c[6], object);  // y = hi
  AddQuad(c[0], c[2], c[6], c[4], object);  // x = lo
  AddQuad(c[1], c[5], c[7], c[3], object);  // x = hi
}

void SynthScene::AddCylinder(const Eigen::Vector3d& base, double radius, double height, int object,
                             int segments, double radius_top) {
  if (radius_top < 0) radius_top = radius;
  const Eigen::Vector3d top = base + Eigen::Vector3d(0, height, 0);
  for (int i = 0; i < segments; ++i) {
    const double a0 = kTwoPi * i / segments, a1 = kTwoPi * (i + 1) / segments;
    const Eigen::Vector3d d0(std::cos(a0), 0, std::sin(a0)), d1(std::cos(a1), 0, std::sin(a1));
    AddQuad(base + radius * d0, base + radius * d1, top + radius_top * d1, top + radius_top * d0,
            object);
    AddTriangle(base, base + radius * d1, base + radius * d0, object);
    if (radius_top > 0) AddTriangle(top, top + radius_top * d0, top + radius_top * d1, object);
  }
}

void SynthScene::AddEllipsoid(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii,
                              int object, int segments) {
  const int rings = std::max(3, segments / 2);
  auto point = [&](int ring, int seg) {
    const double theta = kPi * ring / rings, phi = kTwoPi * seg / segments;
    return Eigen::Vector3d(centre.x() + radii.x() * std::sin(theta) * std::cos(phi),
                           centre.y() + radii.y() * std::cos(theta),
                           centre.z() + radii.z() * std::sin(theta) * std::sin(phi));
  };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const Eigen::Vector3d p00 = point(r, s), p01 = point(r, s + 1), p10 = point(r + 1, s),
                            p11 = point(r + 1, s + 1);
      if (r > 0) AddTriangle(p00, p01, p11, object);
      if (r < rings - 1) AddTriangle(p00, p11, p10, object);
    }
  }
}

}  // namespace eyelevel
