#include "eyelevel/synth/families.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/synth/labels.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

using Eigen::Vector3d;

using namespace synth_labels;  // NOLINT: the class names of DESIGN.md.

// Axis-aligned footprints on the ground, to keep objects apart and off the camera.
struct Footprint {
  double x0, z0, x1, z1;
  bool Overlaps(const Footprint& o, double margin) const {
    return x0 - margin < o.x1 && o.x0 - margin < x1 && z0 - margin < o.z1 && o.z0 - margin < z1;
  }
};

// Shared state of one scene build: the scene, its random generator, and the next instance id.
class Builder {
 public:
  Builder(SceneFamily family, uint64_t seed, const TextureLibrary& textures)
      : rng(seed), textures_(textures) {
    scene.family = FamilyName(family);
    scene.seed = seed;
  }

  int Object(TextureKind kind, uint8_t label, bool own_instance = true) {
    SceneObject object;
    object.material = textures_.RandomMaterial(kind, rng);
    object.label = label;
    object.instance = own_instance ? next_instance_++ : 0;
    return scene.AddObject(object);
  }
  int Ground(TextureKind kind) {
    SceneObject object;
    object.material = textures_.RandomMaterial(kind, rng);
    object.label = kFloor;
    object.instance = kGroundInstance;
    return scene.AddObject(object);
  }
  int Emissive(const Eigen::Vector3f& radiance, uint8_t label) {
    SceneObject object;
    object.material.base = radiance;
    object.label = label;
    object.instance = next_instance_++;
    object.emissive = true;
    return scene.AddObject(object);
  }

  // Reserves a footprint if it is free; false when it overlaps another or the camera.
  bool Reserve(const Footprint& f, double margin = 0.1) {
    const Footprint camera{scene.camera_xz.x() - 0.6, scene.camera_xz.y() - 0.6,
                           scene.camera_xz.x() + 0.6, scene.camera_xz.y() + 0.6};
    if (f.Overlaps(camera, 0.0)) return false;
    for (const Footprint& other : taken_) {
      if (f.Overlaps(other, margin)) return false;
    }
    taken_.push_back(f);
    return true;
  }

  // Tries to place a w x d footprint in [x0, x1] x [z0, z1]; returns its centre.
  std::optional<Eigen::Vector2d> Place(double w, double d, double x0, double x1, double z0,
                                       double z1, int tries = 30) {
    for (int t = 0; t < tries; ++t) {
      if (x1 - x0 < w || z1 - z0 < d) return std::nullopt;
      const double cx = rng.Uniform(x0 + w / 2, x1 - w / 2);
      const double cz = rng.Uniform(z0 + d / 2, z1 - d / 2);
      if (Reserve({cx - w / 2, cz - d / 2, cx + w / 2, cz + d / 2})) return Eigen::Vector2d(cx, cz);
    }
    return std::nullopt;
  }

  SynthScene scene;
  Rng rng;

 private:
  const TextureLibrary& textures_;
  uint16_t next_instance_ = kGroundInstance + 1;
  std::vector<Footprint> taken_;
};

// ---- Furniture and figures (shared by the families) ----

void AddTable(Builder& b, double cx, double cz, double w, double d, double top_y) {
  const int wood = b.Object(TextureKind::kWood, kFurniture);
  const double leg = 0.05, t = 0.04;
  b.scene.AddBox(Vector3d(cx - w / 2, top_y - t, cz - d / 2),
                 Vector3d(cx + w / 2, top_y, cz + d / 2), wood);
  for (int i = 0; i < 4; ++i) {
    const double x = cx + ((i & 1) ? w / 2 - leg : -w / 2);
    const double z = cz + ((i & 2) ? d / 2 - leg : -d / 2);
    b.scene.AddBox(Vector3d(x, 0, z), Vector3d(x + leg, top_y - t, z + leg), wood);
  }
}

void AddChair(Builder& b, double cx, double cz, double yaw) {
  const int wood =
      b.Object(b.rng.Chance(0.5) ? TextureKind::kWood : TextureKind::kFabric, kFurniture);
  const double s = 0.22, seat = 0.45, leg = 0.035;
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  auto at = [&](double x, double z) {
    const Eigen::Vector2d p = r * Eigen::Vector2d(x, z);
    return Eigen::Vector2d(cx + p.x(), cz + p.y());
  };
  b.scene.AddBox(Vector3d(cx - s, seat - 0.04, cz - s), Vector3d(cx + s, seat, cz + s), wood, yaw);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d p = at((i & 1) ? s - leg : -s + leg, (i & 2) ? s - leg : -s + leg);
    b.scene.AddBox(Vector3d(p.x() - leg / 2, 0, p.y() - leg / 2),
                   Vector3d(p.x() + leg / 2, seat - 0.04, p.y() + leg / 2), wood, yaw);
  }
  const Eigen::Vector2d back = at(0, -s + 0.02);
  b.scene.AddBox(Vector3d(back.x() - s, seat, back.y() - 0.02),
                 Vector3d(back.x() + s, seat + 0.45, back.y() + 0.02), wood, yaw);
}

void AddSofa(Builder& b, double cx, double cz, double w, double yaw) {
  const int fabric = b.Object(TextureKind::kFabric, kFurniture);
  const double d = 0.9;
  b.scene.AddBox(Vector3d(cx - w / 2, 0.08, cz - d / 2), Vector3d(cx + w / 2, 0.42, cz + d / 2),
                 fabric, yaw);
  const Eigen::Vector2d back = Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(0, -d / 2 + 0.1);
  b.scene.AddBox(Vector3d(cx + back.x() - w / 2, 0.42, cz + back.y() - 0.1),
                 Vector3d(cx + back.x() + w / 2, 0.85, cz + back.y() + 0.1), fabric, yaw);
}

void AddBed(Builder& b, double cx, double cz, double w, double len) {
  const int frame = b.Object(TextureKind::kWood, kFurniture);
  const int cover = b.Object(TextureKind::kFabric, kFurniture);
  b.scene.AddBox(Vector3d(cx - w / 2, 0.0, cz - len / 2), Vector3d(cx + w / 2, 0.3, cz + len / 2),
                 frame);
  b.scene.AddBox(Vector3d(cx - w / 2 + 0.03, 0.3, cz - len / 2 + 0.03),
                 Vector3d(cx + w / 2 - 0.03, 0.55, cz + len / 2 - 0.03), cover);
  b.scene.AddBox(Vector3d(cx - w / 2, 0.0, cz - len / 2 - 0.06),
                 Vector3d(cx + w / 2, 1.0, cz - len / 2), frame);
}

void AddShelf(Builder& b, double cx, double cz, double w, double d, double height) {
  const int wood = b.Object(TextureKind::kWood, kFurniture);
  const double t = 0.03;
  b.scene.AddBox(Vector3d(cx - w / 2, 0, cz - d / 2), Vector3d(cx - w / 2 + t, height, cz + d / 2),
                 wood);
  b.scene.AddBox(Vector3d(cx + w / 2 - t, 0, cz - d / 2), Vector3d(cx + w / 2, height, cz + d / 2),
                 wood);
  const int shelves = std::max(2, static_cast<int>(height / 0.4));
  for (int i = 0; i <= shelves; ++i) {
    const double y = std::min(height - t, i * height / shelves);
    b.scene.AddBox(Vector3d(cx - w / 2, y, cz - d / 2), Vector3d(cx + w / 2, y + t, cz + d / 2),
                   wood);
    if (i < shelves && b.rng.Chance(0.7)) {  // Books and boxes on the shelf.
      const int item = b.Object(TextureKind::kNoise, kObject);
      const double bw = b.rng.Uniform(0.1, w * 0.6);
      const double x = cx + b.rng.Uniform(-w / 2 + t, w / 2 - t - bw);
      b.scene.AddBox(Vector3d(x, y + t, cz - d / 2 + 0.02),
                     Vector3d(x + bw, y + t + b.rng.Uniform(0.12, 0.3), cz + d / 2 - 0.02), item);
    }
  }
}

void AddPlant(Builder& b, double cx, double cz, double scale) {
  const int pot = b.Object(TextureKind::kNoise, kObject);
  const int leaves = b.Object(TextureKind::kFoliage, kVegetation);
  b.scene.AddCylinder(Vector3d(cx, 0, cz), 0.15 * scale, 0.3 * scale, pot, 12, 0.18 * scale);
  b.scene.AddEllipsoid(Vector3d(cx, 0.65 * scale, cz), Vector3d(0.3, 0.4, 0.3) * scale, leaves, 10);
}

void AddLamp(Builder& b, double cx, double cz, double height) {
  const int pole = b.Object(TextureKind::kNoise, kObject);
  const int shade = b.Emissive(Eigen::Vector3f(1.6f, 1.45f, 1.1f), kObject);
  b.scene.AddCylinder(Vector3d(cx, 0, cz), 0.12, 0.03, pole, 10);
  b.scene.AddCylinder(Vector3d(cx, 0.03, cz), 0.015, height - 0.3, pole, 6);
  b.scene.AddCylinder(Vector3d(cx, height - 0.3, cz), 0.2, 0.25, shade, 12, 0.12);
}

void AddPerson(Builder& b, double cx, double cz, double height, double yaw) {
  const int body = b.Object(TextureKind::kFabric, kPerson, true);
  const double s = height / 1.75;
  const Eigen::Vector2d side = Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(0.1 * s, 0);
  for (int sign : {-1, 1}) {
    b.scene.AddCylinder(Vector3d(cx + sign * side.x(), 0, cz + sign * side.y()), 0.07 * s, 0.85 * s,
                        body, 8);
  }
  b.scene.AddEllipsoid(Vector3d(cx, 1.15 * s, cz), Vector3d(0.2, 0.33, 0.13) * s, body, 10);
  b.scene.AddEllipsoid(Vector3d(cx, 1.6 * s, cz), Vector3d(0.1, 0.12, 0.1) * s, body, 10);
}

void AddSmallObjects(Builder& b, double x0, double x1, double z0, double z1, double y, int count) {
  for (int i = 0; i < count; ++i) {
    const int item =
        b.Object(b.rng.Chance(0.5) ? TextureKind::kNoise : TextureKind::kPhoto, kObject);
    const double x = b.rng.Uniform(x0, x1), z = b.rng.Uniform(z0, z1);
    if (b.rng.Chance(0.5)) {
      const double s = b.rng.Uniform(0.08, 0.25);
      b.scene.AddBox(Vector3d(x - s / 2, y, z - s / 2),
                     Vector3d(x + s / 2, y + s * b.rng.Uniform(0.5, 1.5), z + s / 2), item,
                     b.rng.Uniform(0, kPi));
    } else {
      b.scene.AddCylinder(Vector3d(x, y, z), b.rng.Uniform(0.03, 0.08), b.rng.Uniform(0.1, 0.3),
                          item, 10);
    }
  }
}

// A door (structure) set into the wall plane at fixed coordinate `c` along an axis.
void AddWallPanel(Builder& b, bool along_x, double wall, double inward, double a, double width,
                  double y0, double y1, int object) {
  const double t = 0.03 * inward;
  if (along_x) {
    b.scene.AddBox(Vector3d(a - width / 2, y0, std::min(wall, wall + t)),
                   Vector3d(a + width / 2, y1, std::max(wall, wall + t)), object);
  } else {
    b.scene.AddBox(Vector3d(std::min(wall, wall + t), y0, a - width / 2),
                   Vector3d(std::max(wall, wall + t), y1, a + width / 2), object);
  }
}

// A closed box room [-w/2, w/2] x [0, ceiling] x [-d/2, d/2] with doors and windows.
void AddRoomShell(Builder& b, double w, double d, double ceiling, TextureKind floor_kind, int doors,
                  int windows) {
  const int floor = b.Ground(floor_kind);
  const int ceil = b.Object(TextureKind::kPlaster, kCeiling);
  const int wall = b.Object(b.rng.Chance(0.2)   ? TextureKind::kBrick
                            : b.rng.Chance(0.3) ? TextureKind::kPhoto
                                                : TextureKind::kPlaster,
                            kWall);
  const double x0 = -w / 2, x1 = w / 2, z0 = -d / 2, z1 = d / 2;
  b.scene.AddQuad(Vector3d(x0, 0, z0), Vector3d(x1, 0, z0), Vector3d(x1, 0, z1),
                  Vector3d(x0, 0, z1), floor);
  b.scene.AddQuad(Vector3d(x0, ceiling, z0), Vector3d(x0, ceiling, z1), Vector3d(x1, ceiling, z1),
                  Vector3d(x1, ceiling, z0), ceil);
  b.scene.AddQuad(Vector3d(x0, 0, z0), Vector3d(x0, ceiling, z0), Vector3d(x1, ceiling, z0),
                  Vector3d(x1, 0, z0), wall);
  b.scene.AddQuad(Vector3d(x0, 0, z1), Vector3d(x1, 0, z1), Vector3d(x1, ceiling, z1),
                  Vector3d(x0, ceiling, z1), wall);
  b.scene.AddQuad(Vector3d(x0, 0, z0), Vector3d(x0, 0, z1), Vector3d(x0, ceiling, z1),
                  Vector3d(x0, ceiling, z0), wall);
  b.scene.AddQuad(Vector3d(x1, 0, z0), Vector3d(x1, ceiling, z0), Vector3d(x1, ceiling, z1),
                  Vector3d(x1, 0, z1), wall);
  // Doors and windows on random walls.
  for (int i = 0; i < doors + windows; ++i) {
    const bool door = i < doors;
    const int side = b.rng.UniformInt(0, 3);
    const bool along_x = side < 2;
    const double wall_c = side == 0 ? z0 : side == 1 ? z1 : side == 2 ? x0 : x1;
    const double inward = (side == 0 || side == 2) ? 1.0 : -1.0;
    const double span = along_x ? w : d;
    const double width = door ? 0.9 : b.rng.Uniform(0.8, std::min(2.5, span - 0.6));
    const double a = b.rng.Uniform(-span / 2 + width / 2 + 0.2, span / 2 - width / 2 - 0.2);
    if (door) {
      AddWallPanel(b, along_x, wall_c, inward, a, width, 0.0, 2.05,
                   b.Object(TextureKind::kWood, kStructure));
    } else {
      const double sill = b.rng.Uniform(0.8, 1.0);
      const double top = std::min(ceiling - 0.2, sill + b.rng.Uniform(1.0, 1.5));
      const int frame = b.Object(TextureKind::kPlaster, kStructure);
      AddWallPanel(b, along_x, wall_c, inward * 2.0, a, width + 0.1, sill - 0.05, top + 0.05,
                   frame);
      const int glass = b.Emissive(Eigen::Vector3f(0.9f, 1.0f, 1.1f), kStructure);
      AddWallPanel(b, along_x, wall_c + inward * 0.061, inward, a, width, sill, top, glass);
    }
  }
}

SynthScene Room(Builder& b) {
  const double w = b.rng.Uniform(3.0, 10.0), d = b.rng.Uniform(3.0, 10.0);
  const double ceiling = b.rng.Uniform(2.4, 3.5);
  b.scene.camera_xz = Eigen::Vector2d(b.rng.Uniform(-w / 2 + 1.0, w / 2 - 1.0),
                                      b.rng.Uniform(-d / 2 + 1.0, d / 2 - 1.0));
  AddRoomShell(b, w, d, ceiling, b.rng.Chance(0.5) ? TextureKind::kWood : TextureKind::kTiles,
               b.rng.UniformInt(1, 2), b.rng.UniformInt(0, 3));
  const double x0 = -w / 2 + 0.05, x1 = w / 2 - 0.05, z0 = -d / 2 + 0.05, z1 = d / 2 - 0.05;
  const int furniture = static_cast<int>(w * d / 6.0) + b.rng.UniformInt(1, 3);
  for (int i = 0; i < furniture; ++i) {
    switch (b.rng.UniformInt(0, 5)) {
      case 0:
      case 1: {  // A table with chairs and things on it.
        const double tw = b.rng.Uniform(0.8, 1.8), td = b.rng.Uniform(0.6, 1.0);
        if (const auto c = b.Place(tw + 0.9, td + 0.9, x0, x1, z0, z1)) {
          const double top = b.rng.Uniform(0.7, 0.78);
          AddTable(b, c->x(), c->y(), tw, td, top);
          AddSmallObjects(b, c->x() - tw / 2 + 0.1, c->x() + tw / 2 - 0.1, c->y() - td / 2 + 0.1,
                          c->y() + td / 2 - 0.1, top, b.rng.UniformInt(0, 3));
          for (int k = 0; k < b.rng.UniformInt(1, 4); ++k) {
            const double side = (k % 2 == 0 ? 1 : -1);
            AddChair(b, c->x() + (k < 2 ? 0.0 : side * (tw / 2 + 0.25)),
                     c->y() + (k < 2 ? side * (td / 2 + 0.25) : 0.0),
                     k < 2 ? (side > 0 ? kPi : 0.0) : side * kPi / 2);
          }
        }
        break;
      }
      case 2: {
        const double sw = b.rng.Uniform(1.6, 2.4);
        if (const auto c = b.Place(sw, 0.95, x0, x1, z0, z1)) AddSofa(b, c->x(), c->y(), sw, 0.0);
        break;
      }
      case 3: {
        const double bw = b.rng.Uniform(0.9, 1.8);
        if (const auto c = b.Place(bw, 2.1, x0, x1, z0, z1)) AddBed(b, c->x(), c->y(), bw, 2.0);
        break;
      }
      case 4: {  // A shelf against the back or front wall.
        const double sw = b.rng.Uniform(0.6, 1.6), sd = 0.35;
        const double z = b.rng.Chance(0.5) ? z0 + sd / 2 : z1 - sd / 2;
        if (const auto c = b.Place(sw, sd, x0, x1, z - sd / 2 - 0.001, z + sd / 2 + 0.001)) {
          AddShelf(b, c->x(), c->y(), sw, sd, std::min(ceiling - 0.2, b.rng.Uniform(1.2, 2.2)));
        }
        break;
      }
      default: {
        if (const auto c = b.Place(0.6, 0.6, x0, x1, z0, z1)) {
          if (b.rng.Chance(0.5)) {
            AddPlant(b, c->x(), c->y(), b.rng.Uniform(0.8, 1.8));
          } else {
            AddLamp(b, c->x(), c->y(), b.rng.Uniform(1.3, 1.8));
          }
        }
      }
    }
  }
  for (int i = 0; i < b.rng.UniformInt(0, 2); ++i) {
    if (const auto c = b.Place(0.5, 0.5, x0, x1, z0, z1)) {
      AddPerson(b, c->x(), c->y(), b.rng.Uniform(1.5, 1.9), b.rng.Uniform(0, kTwoPi));
    }
  }
  // Ceiling lights.
  const int lights = w * d > 30 ? 2 : 1;
  for (int i = 0; i < lights; ++i) {
    const double lx = lights == 1 ? 0.0 : (i == 0 ? -w / 4 : w / 4);
    const Vector3d pos(lx + b.rng.Uniform(-0.5, 0.5), ceiling - 0.25, b.rng.Uniform(-d / 4, d / 4));
    b.scene.lighting.lights.push_back(
        {pos, Eigen::Vector3f(2.2f, 2.0f, 1.7f) * static_cast<float>(ceiling * ceiling / 4.0)});
    const int bulb = b.Emissive(Eigen::Vector3f(2.5f, 2.4f, 2.0f), kObject);
    b.scene.AddEllipsoid(pos + Vector3d(0, 0.12, 0), Vector3d(0.15, 0.06, 0.15), bulb, 10);
  }
  b.scene.lighting.outdoor = false;
  b.scene.lighting.ambient = Eigen::Vector3f(0.28f, 0.27f, 0.25f);
  b.scene.lighting.ao_distance_m = 0.8;
  return std::move(b.scene);
}

SynthScene Corridor(Builder& b) {
  const double w = b.rng.Uniform(2.0, 4.0), len = b.rng.Uniform(15.0, 40.0);
  const double ceiling = b.rng.Uniform(2.5, 3.5);
  b.scene.camera_xz = Eigen::Vector2d(b.rng.Uniform(-w / 2 + 0.8, w / 2 - 0.8),
                                      b.rng.Uniform(-len / 2 + 2.0, len / 2 - 2.0));
  AddRoomShell(b, w, len, ceiling, b.rng.Chance(0.5) ? TextureKind::kTiles : TextureKind::kNoise, 0,
               0);
  const double spacing = b.rng.Uniform(3.0, 6.0);
  const bool round = b.rng.Chance(0.5);
  const int column = b.Object(round ? TextureKind::kPlaster : TextureKind::kBrick, kStructure);
  for (double z = -len / 2 + spacing / 2; z < len / 2; z += spacing) {
    for (int side : {-1, 1}) {
      const double x = side * (w / 2 - 0.25);
      if (!b.Reserve({x - 0.2, z - 0.2, x + 0.2, z + 0.2}, 0.0)) continue;
      if (round) {
        b.scene.AddCylinder(Vector3d(x, 0, z), 0.18, ceiling, column, 16);
      } else {
        b.scene.AddBox(Vector3d(x - 0.2, 0, z - 0.2), Vector3d(x + 0.2, ceiling, z + 0.2), column);
      }
    }
    // Doors between the columns, on alternate sides.
    if (b.rng.Chance(0.7)) {
      const int side = b.rng.Chance(0.5) ? -1 : 1;
      AddWallPanel(b, false, side * w / 2, -side, z + spacing / 2, 0.95, 0.0, 2.1,
                   b.Object(TextureKind::kWood, kStructure));
    }
    if (b.rng.Chance(0.4)) {  // A bench against a wall.
      const int side = b.rng.Chance(0.5) ? -1 : 1;
      const double x = side * (w / 2 - 0.25);
      if (b.Reserve({x - 0.22, z + 0.5, x + 0.22, z + 2.0})) {
        const int bench = b.Object(TextureKind::kWood, kFurniture);
        b.scene.AddBox(Vector3d(x - 0.2, 0.4, z + 0.5), Vector3d(x + 0.2, 0.45, z + 2.0), bench);
        b.scene.AddBox(Vector3d(x - 0.15, 0, z + 0.6), Vector3d(x + 0.15, 0.4, z + 0.7), bench);
        b.scene.AddBox(Vector3d(x - 0.15, 0, z + 1.8), Vector3d(x + 0.15, 0.4, z + 1.9), bench);
      }
    }
  }
  for (int i = 0; i < b.rng.UniformInt(0, 3); ++i) {
    if (const auto c = b.Place(0.5, 0.5, -w / 2 + 0.5, w / 2 - 0.5, -len / 2, len / 2)) {
      AddPerson(b, c->x(), c->y(), b.rng.Uniform(1.5, 1.9), b.rng.Uniform(0, kTwoPi));
    }
  }
  for (int i = 0; i < 2; ++i) {  // The two ceiling lights nearest the camera.
    const Vector3d pos(0, ceiling - 0.15, b.scene.camera_xz.y() + (i == 0 ? -2.5 : 2.5));
    b.scene.lighting.lights.push_back(
        {pos, Eigen::Vector3f(2.0f, 2.0f, 1.9f) * static_cast<float>(ceiling * ceiling / 4.0)});
    const int panel = b.Emissive(Eigen::Vector3f(2.5f, 2.5f, 2.3f), kObject);
    b.scene.AddBox(pos + Vector3d(-0.3, 0.1, -0.6), pos + Vector3d(0.3, 0.14, 0.6), panel);
  }
  b.scene.lighting.outdoor = false;
  b.scene.lighting.ambient = Eigen::Vector3f(0.3f, 0.3f, 0.3f);
  b.scene.lighting.ao_distance_m = 0.8;
  return std::move(b.scene);
}

void SetSun(Builder& b) {
  SceneLighting& light = b.scene.lighting;
  light.outdoor = true;
  const double elevation = b.rng.Uniform(0.35, 1.2), azimuth = b.rng.Uniform(0, kTwoPi);
  light.sun_direction = Vector3d(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                 -std::cos(elevation) * std::cos(azimuth));
  light.sun_color = Eigen::Vector3f(2.6f, 2.45f, 2.2f);
  light.ambient = Eigen::Vector3f(0.55f, 0.58f, 0.65f);
  light.ao_distance_m = 3.0;
}

void AddTree(Builder& b, double x, double z, double height) {
  const int bark = b.Object(TextureKind::kBark, kVegetation);
  const int leaves = b.Object(TextureKind::kFoliage, kVegetation);
  const double trunk = height * b.rng.Uniform(0.35, 0.5);
  b.scene.AddCylinder(Vector3d(x, 0, z), height * 0.03, trunk + 0.3, bark, 10, height * 0.02);
  const double r = height * b.rng.Uniform(0.22, 0.32);
  b.scene.AddEllipsoid(Vector3d(x, trunk + r * 0.9, z), Vector3d(r, r * 1.2, r), leaves, 14);
}

void AddBuildings(Builder& b, double radius_min, double radius_max, int count) {
  for (int i = 0; i < count; ++i) {
    const double a = kTwoPi * (i + b.rng.Uniform(0, 0.6)) / count;
    const double r = b.rng.Uniform(radius_min, radius_max);
    const double x = b.scene.camera_xz.x() + r * std::sin(a),
                 z = b.scene.camera_xz.y() - r * std::cos(a);
    const double bw = b.rng.Uniform(8, 25), bd = b.rng.Uniform(8, 20), bh = b.rng.Uniform(6, 35);
    const int facade =
        b.Object(b.rng.Chance(0.5) ? TextureKind::kBrick : TextureKind::kPlaster, kWall);
    b.scene.AddBox(Vector3d(x - bw / 2, 0, z - bd / 2), Vector3d(x + bw / 2, bh, z + bd / 2),
                   facade, b.rng.Uniform(0, kPi));
  }
}

SynthScene Park(Builder& b) {
  b.scene.camera_xz = Eigen::Vector2d(b.rng.Uniform(-5, 5), b.rng.Uniform(-5, 5));
  const int ground = b.Ground(TextureKind::kGrass);
  const double extent = 150.0;
  b.scene.AddQuad(Vector3d(-extent, 0, -extent), Vector3d(extent, 0, -extent),
                  Vector3d(extent, 0, extent), Vector3d(-extent, 0, extent), ground);
  // Terrain variation: grassy mounds (floor class, their own instances).
  for (int i = 0; i < b.rng.UniformInt(3, 8); ++i) {
    const double r = b.rng.Uniform(3, 12), x = b.rng.Uniform(-40, 40), z = b.rng.Uniform(-40, 40);
    if (!b.Reserve({x - r, z - r, x + r, z + r}, 1.0)) continue;
    const int mound = b.Object(TextureKind::kGrass, kFloor);
    const double peak = b.rng.Uniform(0.5, 2.5);
    b.scene.AddEllipsoid(Vector3d(x, -peak * 0.3, z), Vector3d(r, peak * 1.3, r), mound, 20);
  }
  // A path through the camera position, slightly raised.
  const int path =
      b.Object(b.rng.Chance(0.5) ? TextureKind::kAsphalt : TextureKind::kNoise, kFloor);
  const double path_w = b.rng.Uniform(1.5, 3.0);
  const double px = b.scene.camera_xz.x() + b.rng.Uniform(-0.3, 0.3) - path_w / 2 - 1.0;
  b.scene.AddBox(Vector3d(px - path_w / 2, -0.05, -60), Vector3d(px + path_w / 2, 0.02, 60), path);
  b.Reserve({px - path_w / 2, -60, px + path_w / 2, 60}, 0.0);
  for (int i = 0; i < b.rng.UniformInt(8, 25); ++i) {
    if (const auto c = b.Place(1.0, 1.0, -35, 35, -35, 35))
      AddTree(b, c->x(), c->y(), b.rng.Uniform(4, 12));
  }
  for (int i = 0; i < b.rng.UniformInt(5, 15); ++i) {
    if (const auto c = b.Place(1.5, 1.5, -25, 25, -25, 25)) {
      const int bush = b.Object(TextureKind::kFoliage, kVegetation);
      const double r = b.rng.Uniform(0.4, 1.0);
      b.scene.AddEllipsoid(Vector3d(c->x(), r * 0.6, c->y()), Vector3d(r, r * 0.8, r), bush, 12);
    }
  }
  for (int i = 0; i < b.rng.UniformInt(2, 6); ++i) {
    if (const auto c = b.Place(1.2, 1.2, -20, 20, -20, 20)) {
      const int rock = b.Object(TextureKind::kNoise, kObject);
      const double r = b.rng.Uniform(0.3, 0.9);
      b.scene.AddEllipsoid(Vector3d(c->x(), r * 0.3, c->y()), Vector3d(r, r * 0.6, r * 0.8), rock,
                           10);
    }
  }
  for (int i = 0; i < b.rng.UniformInt(1, 4); ++i) {
    if (const auto c = b.Place(1.8, 0.7, px - path_w / 2 - 2.5, px + path_w / 2 + 2.5, -15, 15)) {
      const int bench = b.Object(TextureKind::kWood, kFurniture);
      b.scene.AddBox(Vector3d(c->x() - 0.2, 0.42, c->y() - 0.8),
                     Vector3d(c->x() + 0.2, 0.47, c->y() + 0.8), bench);
      b.scene.AddBox(Vector3d(c->x() - 0.2, 0, c->y() - 0.7),
                     Vector3d(c->x() + 0.2, 0.42, c->y() - 0.6), bench);
      b.scene.AddBox(Vector3d(c->x() - 0.2, 0, c->y() + 0.6),
                     Vector3d(c->x() + 0.2, 0.42, c->y() + 0.7), bench);
      b.scene.AddBox(Vector3d(c->x() + 0.15, 0.47, c->y() - 0.8),
                     Vector3d(c->x() + 0.2, 0.9, c->y() + 0.8), bench);
    }
  }
  for (int i = 0; i < b.rng.UniformInt(0, 4); ++i) {
    if (const auto c = b.Place(0.5, 0.5, -15, 15, -15, 15)) {
      AddPerson(b, c->x(), c->y(), b.rng.Uniform(1.5, 1.9), b.rng.Uniform(0, kTwoPi));
    }
  }
  AddBuildings(b, 60, 110, b.rng.UniformInt(3, 8));
  SetSun(b);
  return std::move(b.scene);
}

SynthScene Street(Builder& b) {
  const double road_w = b.rng.Uniform(6.0, 12.0), walk_w = b.rng.Uniform(2.0, 4.0);
  b.scene.camera_xz =
      Eigen::Vector2d(b.rng.Uniform(-road_w / 2 + 0.8, road_w / 2 - 0.8), b.rng.Uniform(-5, 5));
  const int road = b.Ground(TextureKind::kAsphalt);
  const double len = 150.0;
  b.scene.AddQuad(Vector3d(-road_w / 2, 0, -len), Vector3d(road_w / 2, 0, -len),
                  Vector3d(road_w / 2, 0, len), Vector3d(-road_w / 2, 0, len), road);
  b.Reserve({-road_w / 2 - walk_w, -len, -road_w / 2 + 0.01, len}, 0.0);
  b.Reserve({road_w / 2 - 0.01, -len, road_w / 2 + walk_w, len}, 0.0);
  const double kerb = b.rng.Uniform(0.1, 0.16);
  for (int side : {-1, 1}) {
    const int walk = b.Object(TextureKind::kTiles, kFloor);
    const double xi = side * road_w / 2, xo = side * (road_w / 2 + walk_w);
    b.scene.AddBox(Vector3d(std::min(xi, xo), 0, -len), Vector3d(std::max(xi, xo), kerb, len),
                   walk);
    // Facades: a row of buildings of different heights and materials.
    for (double z = -len; z < len;) {
      const double bw = b.rng.Uniform(6, 20), bh = b.rng.Uniform(5, 25), bd = 12;
      const int facade = b.Object(b.rng.Chance(0.4)   ? TextureKind::kBrick
                                  : b.rng.Chance(0.4) ? TextureKind::kPhoto
                                                      : TextureKind::kPlaster,
                                  kWall);
      const double x_front = xo, x_back = xo + side * bd;
      b.scene.AddBox(Vector3d(std::min(x_front, x_back), 0, z),
                     Vector3d(std::max(x_front, x_back), bh, z + bw), facade);
      // Windows and a door: thin dark panels on the facade (structure).
      if (std::abs(z + bw / 2 - b.scene.camera_xz.y()) < 40) {
        const int glass = b.Object(TextureKind::kNoise, kStructure);
        for (double wy = 3.0; wy + 1.4 < bh; wy += 3.0) {
          for (double wz = z + 1.0; wz + 1.2 < z + bw - 0.5; wz += 2.2) {
            b.scene.AddBox(Vector3d(x_front - (side > 0 ? 0.05 : -0.0), wy, wz),
                           Vector3d(x_front + (side > 0 ? 0.0 : 0.05), wy + 1.4, wz + 1.2), glass);
          }
        }
        const int door = b.Object(TextureKind::kWood, kStructure);
        const double dz = z + b.rng.Uniform(0.5, bw - 1.7);
        b.scene.AddBox(Vector3d(x_front - (side > 0 ? 0.06 : 0.0), kerb, dz),
                       Vector3d(x_front + (side > 0 ? 0.0 : 0.06), kerb + 2.2, dz + 1.2), door);
      }
      z += bw;
    }
    // Poles and street lamps along the kerb.
    const int pole = b.Object(TextureKind::kNoise, kStructure);
    for (double z = -60 + b.rng.Uniform(0, 10); z < 60; z += b.rng.Uniform(12, 25)) {
      const double x = side * (road_w / 2 + 0.4);
      b.scene.AddCylinder(Vector3d(x, kerb, z), 0.07, b.rng.Uniform(4, 7), pole, 10);
    }
  }
  // Parked cars along both kerbs.
  for (int i = 0; i < b.rng.UniformInt(3, 10); ++i) {
    const int side = b.rng.Chance(0.5) ? -1 : 1;
    const double cx = side * (road_w / 2 - 1.1), cz = b.rng.Uniform(-40, 40);
    if (!b.Reserve({cx - 0.9, cz - 2.2, cx + 0.9, cz + 2.2}, 0.5)) continue;
    const int body = b.Object(TextureKind::kNoise, kVehicle);
    const int glass = b.Object(TextureKind::kNoise, kVehicle, false);
    b.scene.AddBox(Vector3d(cx - 0.9, 0.3, cz - 2.2), Vector3d(cx + 0.9, 0.95, cz + 2.2), body);
    b.scene.AddBox(Vector3d(cx - 0.8, 0.95, cz - 1.2), Vector3d(cx + 0.8, 1.45, cz + 1.0), glass);
    for (int k = 0; k < 4; ++k) {
      const double wx = cx + ((k & 1) ? 0.75 : -0.95), wz = cz + ((k & 2) ? 1.4 : -1.7);
      b.scene.AddBox(Vector3d(wx, 0, wz), Vector3d(wx + 0.2, 0.6, wz + 0.6), body);
    }
  }
  for (int i = 0; i < b.rng.UniformInt(1, 6); ++i) {
    const int side = b.rng.Chance(0.5) ? -1 : 1;
    const double x = side * (road_w / 2 + b.rng.Uniform(0.8, walk_w - 0.4)),
                 z = b.rng.Uniform(-25, 25);
    AddPerson(b, x, z, b.rng.Uniform(1.5, 1.9), b.rng.Uniform(0, kTwoPi));
  }
  SetSun(b);
  return std::move(b.scene);
}

}  // namespace

const char* FamilyName(SceneFamily family) {
  switch (family) {
    case SceneFamily::kRoom:
      return "room";
    case SceneFamily::kCorridor:
      return "corridor";
    case SceneFamily::kPark:
      return "park";
    case SceneFamily::kStreet:
      return "street";
    case SceneFamily::kHome:
      return "home";
    case SceneFamily::kHall:
      return "hall";
    case SceneFamily::kYard:
      return "yard";
  }
  return "?";
}

bool IsPhotorealFamily(SceneFamily family) {
  return family == SceneFamily::kHome || family == SceneFamily::kHall ||
         family == SceneFamily::kYard;
}

SceneFamily ParseFamily(const std::string& name) {
  for (SceneFamily family : kAllFamilies) {
    if (name == FamilyName(family)) return family;
  }
  for (SceneFamily family : kPhotorealFamilies) {
    if (name == FamilyName(family)) return family;
  }
  throw Error("unknown scene family '" + name +
              "' (room, corridor, park, street, home, hall, yard)");
}

SynthScene GenerateScene(SceneFamily family, uint64_t seed, const TextureLibrary& textures) {
  Builder builder(family, seed, textures);
  switch (family) {
    case SceneFamily::kRoom:
      return Room(builder);
    case SceneFamily::kCorridor:
      return Corridor(builder);
    case SceneFamily::kPark:
      return Park(builder);
    case SceneFamily::kStreet:
      return Street(builder);
    case SceneFamily::kHome:
    case SceneFamily::kHall:
    case SceneFamily::kYard:
      break;
  }
  throw Error(std::string("scene family '") + FamilyName(family) +
              "' is photoreal: it needs the catalogue and generator 3");
}

}  // namespace eyelevel
