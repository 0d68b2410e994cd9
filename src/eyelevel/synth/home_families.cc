#include "eyelevel/synth/home_families.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <tuple>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/image/resample.h"
#include "eyelevel/synth/labels.h"
#include "eyelevel/synth/random.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

using namespace synth_labels;  // NOLINT: the class names of DESIGN.md.

constexpr double kCell = 0.5;        // Floor-plan cell, metres.
constexpr double kWallInset = 0.06;  // Half the thickness of a wall.
constexpr double kDoorTop = 2.1;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool NameHas(const CatalogueEntry& e, std::initializer_list<const char*> words) {
  const std::string name = Lower(e.name + " " + e.id);
  for (const char* w : words) {
    if (name.find(w) != std::string::npos) return true;
  }
  return false;
}

// Axis-aligned rectangle on the ground.
struct Rect {
  double x0, z0, x1, z1;
  bool Overlaps(const Rect& o, double margin) const {
    return x0 - margin < o.x1 && o.x0 - margin < x1 && z0 - margin < o.z1 && o.z0 - margin < z1;
  }
};

class Builder {
 public:
  Builder(SceneFamily family, uint64_t seed, const TextureLibrary& texture_library,
          const SceneAssets& scene_assets)
      : rng(seed), textures(texture_library), assets(scene_assets) {
    scene.family = FamilyName(family);
    scene.seed = seed;
  }

  SceneObject Surface(TextureKind kind, uint8_t label, uint16_t instance) {
    SceneObject object;
    object.material = textures.RandomMaterial(kind, rng);
    object.label = label;
    object.instance = instance;
    return object;
  }
  int Add(const SceneObject& object) { return scene.AddObject(object); }
  uint16_t NewInstance() { return next_instance_++; }

  // Reserves a rectangle if it overlaps neither another one nor the camera's free disc.
  bool Reserve(const Rect& r, double margin = 0.05) {
    if (camera_set && r.Overlaps(camera_rect, 0.0)) return false;
    for (const Rect& o : taken_) {
      if (r.Overlaps(o, margin)) return false;
    }
    taken_.push_back(r);
    return true;
  }
  void SetCamera(const Vector2d& xz) {
    scene.camera_xz = xz;
    camera_rect = {xz.x() - 0.6, xz.y() - 0.6, xz.x() + 0.6, xz.y() + 0.6};
    camera_set = true;
  }

  // Places catalogue entry `e` with yaw and base; records it. Lamps shine when lamp_power > 0.
  void Place(int e, const Vector3d& base, double yaw, uint16_t instance = 0) {
    AddCatalogueModel(scene, assets.catalogue(), e, base, yaw, instance ? instance : NewInstance(),
                      lamp_power);
    scene.models_used.push_back(e);
  }

  // The footprint of entry e turned by a multiple of 90 degrees (or its bounding square).
  Rect Footprint(int e, const Vector2d& c, double yaw) const {
    const Vector3f s = assets.catalogue().entries()[e].size_m;
    const double cy = std::abs(std::cos(yaw)), sy = std::abs(std::sin(yaw));
    const double hx = 0.5 * (cy * s.x() + sy * s.z()), hz = 0.5 * (sy * s.x() + cy * s.z());
    return {c.x() - hx, c.y() - hz, c.x() + hx, c.y() + hz};
  }

  int Pick(const std::vector<int>& pool) {
    return pool.empty()
               ? -1
               : pool[static_cast<size_t>(rng.UniformInt(0, static_cast<int>(pool.size()) - 1))];
  }

  SynthScene scene;
  Rng rng;
  const TextureLibrary& textures;
  const SceneAssets& assets;
  Rect camera_rect{0, 0, 0, 0};
  bool camera_set = false;
  float lamp_power = 0.0f;  // Power of the catalogue lamps placed (0 = off).

 private:
  uint16_t next_instance_ = kGroundInstance + 1;
  std::vector<Rect> taken_;
};

// Catalogue pools by use.
struct Pools {
  std::vector<int> wall[6];  // Per room type: things that stand against a wall.
  std::vector<int> tables, chairs, small, lamps, plants, people, vehicles, trees, fences,
      outdoor_furniture, doors;
};

enum RoomType { kBedroom, kLiving, kKitchen, kBathroom, kOffice, kDining };

Pools MakePools(const FurnitureCatalogue& catalogue) {
  Pools p;
  const auto& entries = catalogue.entries();
  for (int i = 0; i < static_cast<int>(entries.size()); ++i) {
    const CatalogueEntry& e = entries[static_cast<size_t>(i)];
    const float big = std::max(e.size_m.x(), e.size_m.z());
    const std::string& c = e.category;
    if (e.door_or_window || e.staircase) {
      if (NameHas(e, {"door"}) && !NameHas(e, {"window", "garage"})) p.doors.push_back(i);
      continue;
    }
    if (c == "Characters") {
      if (e.size_m.y() > 1.3f) p.people.push_back(i);
      continue;
    }
    if (c == "Vehicles") {
      if (big > 1.2f && big < 8.0f) p.vehicles.push_back(i);
      continue;
    }
    if (c == "Exterior") {
      if (e.label == kVegetation) {
        (e.size_m.y() > 2.5f ? p.trees : p.plants).push_back(i);
      } else if (e.label == kStructure) {
        p.fences.push_back(i);
      } else if (big < 4.0f) {
        p.outdoor_furniture.push_back(i);
      }
      continue;
    }
    if (e.light && e.size_m.y() > 0.8f) p.lamps.push_back(i);
    if (e.label == kVegetation && e.size_m.y() < 2.5f) p.plants.push_back(i);
    if (e.label == kObject && big < 0.5f && e.size_m.y() < 0.5f && e.elevation_m < 0.05f) {
      p.small.push_back(i);
      continue;
    }
    if (e.elevation_m > 0.3f || e.size_m.y() > 2.6f || big > 3.5f) continue;  // Wall lamps, etc.
    const bool table =
        NameHas(e, {"table", "desk"}) && !NameHas(e, {"bedside", "night", "dressing"});
    const bool chair = NameHas(e, {"chair", "stool"}) && !NameHas(e, {"arm", "high"});
    if (table && e.size_m.y() > 0.6f && e.size_m.y() < 0.85f && big > 0.7f) p.tables.push_back(i);
    if (chair && e.size_m.y() > 0.7f && big < 0.8f) p.chairs.push_back(i);
    if (table || chair || e.label != kFurniture) continue;
    if (c == "Bedroom") p.wall[kBedroom].push_back(i);
    if (c == "Living room") p.wall[kLiving].push_back(i);
    if (c == "Kitchen") p.wall[kKitchen].push_back(i);
    if (c == "Bathroom") p.wall[kBathroom].push_back(i);
    if (c == "Office") p.wall[kOffice].push_back(i);
    if (c == "Living room" || c == "Kitchen" || c == "Miscellaneous") p.wall[kDining].push_back(i);
  }
  return p;
}

// ---- Floor plans ----

// A grid of cells; room[i][j] = 0 outside, else the room number (1..).
struct Plan {
  int nx = 0, nz = 0;
  double x0 = 0, z0 = 0;
  std::vector<int> room;
  int At(int i, int j) const {
    return (i < 0 || j < 0 || i >= nx || j >= nz) ? 0 : room[static_cast<size_t>(j) * nx + i];
  }
  void Set(int i, int j, int r) { room[static_cast<size_t>(j) * nx + i] = r; }
  double X(int i) const { return x0 + i * kCell; }
  double Z(int j) const { return z0 + j * kCell; }
};

struct RoomStyle {
  double ceiling = 2.6;  // At the low side.
  double slope = 0.0;    // Rise per metre along `slope_axis_x ? x : z`.
  bool slope_axis_x = true;
  double slope_origin = 0.0;
  RoomType type = kLiving;
  int wall = -1, floor = -1, ceiling_object = -1;
  double Height(double x, double z) const {
    return ceiling + slope * std::max(0.0, (slope_axis_x ? x : z) - slope_origin);
  }
};

// Fills a rectangle of cells with room r where free; returns the cells set.
int FillRect(Plan& plan, int i0, int j0, int i1, int j1, int r) {
  int n = 0;
  for (int j = std::max(0, j0); j < std::min(plan.nz, j1); ++j) {
    for (int i = std::max(0, i0); i < std::min(plan.nx, i1); ++i) {
      if (plan.At(i, j) == 0) {
        plan.Set(i, j, r);
        ++n;
      }
    }
  }
  return n;
}

// One wall edge between cell (i, j) of room r and its neighbour in direction (di, dj).
struct Edge {
  int room, other;
  int di, dj;     // Outward direction from room r.
  double line;    // Boundary coordinate (x for di != 0, z for dj != 0).
  double a0, a1;  // Extent along the boundary.
};

// An opening in a wall run: [a0, a1] from y0 to y1; portal = a window pane.
struct Opening {
  double a0, a1, y0, y1;
  bool window;
};

using RunKey = std::tuple<int, int, int, int, long>;  // room, other, di, dj, line (mm).

struct Run {
  Edge edge;
  std::vector<Opening> openings;
};

std::vector<Run> WallRuns(const Plan& plan) {
  std::map<RunKey, std::vector<std::pair<double, double>>> pieces;
  for (int j = 0; j < plan.nz; ++j) {
    for (int i = 0; i < plan.nx; ++i) {
      const int r = plan.At(i, j);
      if (r == 0) continue;
      const int dirs[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const auto& d : dirs) {
        const int o = plan.At(i + d[0], j + d[1]);
        if (o == r) continue;
        double line, a0;
        if (d[0] != 0) {
          line = plan.X(d[0] > 0 ? i + 1 : i);
          a0 = plan.Z(j);
        } else {
          line = plan.Z(d[1] > 0 ? j + 1 : j);
          a0 = plan.X(i);
        }
        pieces[{r, o, d[0], d[1], std::lround(line * 1000)}].push_back({a0, a0 + kCell});
      }
    }
  }
  std::vector<Run> runs;
  for (auto& [key, list] : pieces) {
    std::sort(list.begin(), list.end());
    const auto [r, o, di, dj, line_mm] = key;
    size_t k = 0;
    while (k < list.size()) {
      double a0 = list[k].first, a1 = list[k].second;
      while (k + 1 < list.size() && std::abs(list[k + 1].first - a1) < 1e-6) a1 = list[++k].second;
      ++k;
      runs.push_back({Edge{r, o, di, dj, static_cast<double>(line_mm) / 1000.0, a0, a1}, {}});
    }
  }
  return runs;
}

// Point on a run's wall: along coordinate a, at distance `inward` into the room from the line.
Vector3d RunPoint(const Edge& e, double a, double inward, double y) {
  if (e.di != 0) return Vector3d(e.line - e.di * inward, y, a);
  return Vector3d(a, y, e.line - e.dj * inward);
}

// A quad of a run between a0..a1 and heights, at distance `inward` from the line, facing in.
void RunQuad(SynthScene& scene, const Edge& e, double a0, double a1, double inward,
             const std::function<double(const Vector3d&)>& y0,
             const std::function<double(const Vector3d&)>& y1, int object) {
  Vector3d p0 = RunPoint(e, a0, inward, 0), p1 = RunPoint(e, a1, inward, 0);
  const Vector3d b0(p0.x(), y0(p0), p0.z()), b1(p1.x(), y0(p1), p1.z());
  const Vector3d t0(p0.x(), y1(p0), p0.z()), t1(p1.x(), y1(p1), p1.z());
  if (t0.y() <= b0.y() + 1e-4 && t1.y() <= b1.y() + 1e-4) return;
  scene.AddQuad(b0, b1, t1, t0, object);
}

// The opening's sides (jambs), head and sill, from the wall face out to `depth` past the line.
void Reveal(SynthScene& scene, const Edge& e, const Opening& op, double depth, int object) {
  for (double a : {op.a0, op.a1}) {
    scene.AddQuad(RunPoint(e, a, kWallInset, op.y0), RunPoint(e, a, -depth, op.y0),
                  RunPoint(e, a, -depth, op.y1), RunPoint(e, a, kWallInset, op.y1), object);
  }
  for (double y : {op.y0, op.y1}) {
    if (y <= 1e-6) continue;
    scene.AddQuad(RunPoint(e, op.a0, kWallInset, y), RunPoint(e, op.a1, kWallInset, y),
                  RunPoint(e, op.a1, -depth, y), RunPoint(e, op.a0, -depth, y), object);
  }
}

// Builds floors, ceilings, walls with doors and windows; returns the runs (with openings).
std::vector<Run> BuildShell(Builder& b, const Plan& plan, std::vector<RoomStyle>& styles,
                            bool hall) {
  std::vector<Run> runs = WallRuns(plan);
  const int rooms = static_cast<int>(styles.size()) - 1;
  // Doors between rooms: one per pair, on their longest shared run (both sides see it).
  std::map<std::pair<int, int>, std::tuple<long, double, double>> doors;  // pair -> line, a0, a1
  for (const Run& run : runs) {
    const Edge& e = run.edge;
    if (e.other == 0 || e.room > e.other) continue;
    const std::pair<int, int> key(e.room, e.other);
    const double len = e.a1 - e.a0;
    if (len < 1.2) continue;
    auto it = doors.find(key);
    if (it == doors.end() || len > std::get<2>(it->second) - std::get<1>(it->second)) {
      const double width =
          std::min(len - 0.3, hall ? b.rng.Uniform(1.2, 2.4) : b.rng.Uniform(0.8, 1.0));
      const double a = b.rng.Uniform(e.a0 + 0.15 + width / 2, e.a1 - 0.15 - width / 2);
      doors[key] = {std::lround(e.line * 1000) * 10 + (e.di != 0), a - width / 2, a + width / 2};
    }
  }
  const int frame = b.Add(b.Surface(TextureKind::kPlaster, kStructure, b.NewInstance()));
  for (Run& run : runs) {
    const Edge& e = run.edge;
    RoomStyle& style = styles[static_cast<size_t>(e.room)];
    if (e.other != 0) {
      const auto it = doors.find({std::min(e.room, e.other), std::max(e.room, e.other)});
      if (it != doors.end() &&
          std::get<0>(it->second) == std::lround(e.line * 1000) * 10 + (e.di != 0) &&
          std::get<1>(it->second) >= e.a0 - 1e-6 && std::get<2>(it->second) <= e.a1 + 1e-6) {
        const double top = std::min(hall ? 2.6 : kDoorTop, style.ceiling - 0.1);
        run.openings.push_back({std::get<1>(it->second), std::get<2>(it->second), 0.0, top, false});
      }
    } else if (e.a1 - e.a0 > 1.4 && b.rng.Chance(hall ? 0.7 : 0.55)) {
      // Windows on outside walls: one or a row.
      const int n = (e.a1 - e.a0 > 4.0 && b.rng.Chance(0.5)) ? 2 : 1;
      const double span = (e.a1 - e.a0) / n;
      const bool french = b.rng.Chance(0.2);  // A glass door down to the floor.
      for (int k = 0; k < n; ++k) {
        const double width = std::min(span - 0.4, b.rng.Uniform(0.8, hall ? 3.0 : 2.0));
        if (width < 0.5) continue;
        const double c = e.a0 + span * (k + 0.5) + b.rng.Uniform(-0.1, 0.1) * (span - width);
        const double sill = french ? 0.0 : b.rng.Uniform(0.6, 1.0);
        const double top =
            std::min(style.ceiling - 0.15, french ? 2.2 : sill + b.rng.Uniform(1.0, 1.6));
        if (top - sill < 0.5) continue;
        run.openings.push_back({c - width / 2, c + width / 2, sill, top, true});
      }
    }
    // The wall around the openings.
    auto floor_y = [](const Vector3d&) { return 0.0; };
    auto ceil_y = [&](const Vector3d& p) { return style.Height(p.x(), p.z()) + 0.001; };
    std::sort(run.openings.begin(), run.openings.end(),
              [](const Opening& a, const Opening& c) { return a.a0 < c.a0; });
    // Each run reaches past its ends by the inset, so that walls meet at inner (reflex) corners.
    double a = e.a0 - kWallInset;
    for (const Opening& op : run.openings) {
      RunQuad(b.scene, e, a, op.a0, kWallInset, floor_y, ceil_y, style.wall);
      if (op.y0 > 0.0) {
        RunQuad(
            b.scene, e, op.a0, op.a1, kWallInset, floor_y, [&](const Vector3d&) { return op.y0; },
            style.wall);
      }
      RunQuad(
          b.scene, e, op.a0, op.a1, kWallInset, [&](const Vector3d&) { return op.y1; }, ceil_y,
          style.wall);
      if (op.window) {
        Reveal(b.scene, e, op, 0.12, frame);
        SceneObject pane;
        pane.portal = true;
        pane.label = kStructure;
        pane.instance = b.NewInstance();
        pane.transmission = Vector3f(0.92f, 0.95f, 0.94f);
        const int glass = b.Add(pane);
        b.scene.AddQuad(RunPoint(e, op.a0, -0.08, op.y0), RunPoint(e, op.a1, -0.08, op.y0),
                        RunPoint(e, op.a1, -0.08, op.y1), RunPoint(e, op.a0, -0.08, op.y1), glass);
        // Mullions: a frame cross in the pane.
        if (op.a1 - op.a0 > 1.0 && b.rng.Chance(0.6)) {
          const double m = 0.5 * (op.a0 + op.a1);
          const Vector3d lo = RunPoint(e, m - 0.03, 0.0, op.y0),
                         hi = RunPoint(e, m + 0.03, -0.07, op.y1);
          b.scene.AddBox(lo.cwiseMin(hi), lo.cwiseMax(hi), frame);
        }
      } else {
        Reveal(b.scene, e, op, 0.0, frame);  // Each room builds its half of the door reveal.
      }
      a = op.a1;
    }
    RunQuad(b.scene, e, a, e.a1 + kWallInset, kWallInset, floor_y, ceil_y, style.wall);
  }
  // Floors and ceilings, cell by cell (ceilings follow their slope).
  for (int j = 0; j < plan.nz; ++j) {
    for (int i = 0; i < plan.nx; ++i) {
      const int r = plan.At(i, j);
      if (r == 0) continue;
      const RoomStyle& s = styles[static_cast<size_t>(r)];
      const double x0 = plan.X(i), x1 = plan.X(i + 1), z0 = plan.Z(j), z1 = plan.Z(j + 1);
      b.scene.AddQuad(Vector3d(x0, 0, z0), Vector3d(x1, 0, z0), Vector3d(x1, 0, z1),
                      Vector3d(x0, 0, z1), s.floor);
      b.scene.AddQuad(Vector3d(x0, s.Height(x0, z0), z0), Vector3d(x0, s.Height(x0, z1), z1),
                      Vector3d(x1, s.Height(x1, z1), z1), Vector3d(x1, s.Height(x1, z0), z0),
                      s.ceiling_object);
    }
  }
  (void)rooms;
  return runs;
}

// Cells of room r whose centre is at least `clear` from every wall of the room.
bool InsideRoom(const Plan& plan, int r, const Rect& rect) {
  const int i0 = static_cast<int>(std::floor((rect.x0 - plan.x0) / kCell + 1e-6));
  const int i1 = static_cast<int>(std::ceil((rect.x1 - plan.x0) / kCell - 1e-6));
  const int j0 = static_cast<int>(std::floor((rect.z0 - plan.z0) / kCell + 1e-6));
  const int j1 = static_cast<int>(std::ceil((rect.z1 - plan.z0) / kCell - 1e-6));
  for (int j = j0; j < j1; ++j) {
    for (int i = i0; i < i1; ++i) {
      if (plan.At(i, j) != r) return false;
    }
  }
  // Keep clear of the wall faces, which are inset from the cell boundary.
  return true;
}

Rect Shrink(const Rect& r, double m) { return {r.x0 + m, r.z0 + m, r.x1 - m, r.z1 - m}; }

// Small things on a surface of height y over rect.
void ThingsOnTop(Builder& b, const Pools& pools, const Rect& top, double y, int count) {
  for (int k = 0; k < count && !pools.small.empty(); ++k) {
    const int e = b.Pick(pools.small);
    const Vector3f s = b.assets.catalogue().entries()[static_cast<size_t>(e)].size_m;
    const double yaw = b.rng.Uniform(0, kTwoPi);
    const double r = 0.5 * std::hypot(s.x(), s.z());
    if (top.x1 - top.x0 < 2 * r || top.z1 - top.z0 < 2 * r) continue;
    const Vector2d c(b.rng.Uniform(top.x0 + r, top.x1 - r), b.rng.Uniform(top.z0 + r, top.z1 - r));
    b.Place(e, Vector3d(c.x(), y, c.y()), yaw);
  }
}

// Furniture against the walls of room r.
void FurnishWalls(Builder& b, const Pools& pools, const Plan& plan, const std::vector<Run>& runs,
                  int r, RoomType type, int tries) {
  const std::vector<int>& pool = pools.wall[type];
  if (pool.empty()) return;
  const auto& entries = b.assets.catalogue().entries();
  for (int t = 0; t < tries; ++t) {
    const Run& run =
        runs[static_cast<size_t>(b.rng.UniformInt(0, static_cast<int>(runs.size()) - 1))];
    const Edge& e = run.edge;
    if (e.room != r) continue;
    const int id = b.Pick(pool);
    const CatalogueEntry& entry = entries[static_cast<size_t>(id)];
    const double w = entry.size_m.x(), d = entry.size_m.z();
    if (e.a1 - e.a0 < w + 0.1) continue;
    const double a = b.rng.Uniform(e.a0 + w / 2 + 0.05, e.a1 - w / 2 - 0.05);
    // Not in front of a door; under a window only when lower than its sill.
    bool blocked = false;
    for (const Opening& op : run.openings) {
      const bool overlaps = a + w / 2 > op.a0 - 0.1 && a - w / 2 < op.a1 + 0.1;
      if (overlaps && (!op.window || entry.size_m.y() > op.y0 - 0.05)) blocked = true;
    }
    if (blocked) continue;
    const Vector3d base = RunPoint(e, a, kWallInset + d / 2 + 0.01, 0.0);
    const double yaw = std::atan2(-static_cast<double>(e.di), -static_cast<double>(e.dj));
    const Rect rect = b.Footprint(id, Vector2d(base.x(), base.z()), yaw);
    if (!InsideRoom(plan, r, Shrink(rect, 0.02))) continue;
    if (!b.Reserve(rect)) continue;
    b.Place(id, base, yaw);
    if (entry.drop_on_top_m > 0.3f && entry.drop_on_top_m < 1.3f && b.rng.Chance(0.6)) {
      ThingsOnTop(b, pools, Shrink(rect, 0.08), entry.drop_on_top_m, b.rng.UniformInt(1, 3));
    }
  }
}

// A table with chairs around it, a rug under it sometimes.
void TableGroup(Builder& b, const Pools& pools, const Plan& plan, int r, const Rect& bounds) {
  if (pools.tables.empty()) return;
  const auto& entries = b.assets.catalogue().entries();
  const int id = b.Pick(pools.tables);
  const CatalogueEntry& table = entries[static_cast<size_t>(id)];
  const double yaw = b.rng.Chance(0.5) ? 0.0 : kPi / 2;
  for (int t = 0; t < 20; ++t) {
    const Vector2d c(b.rng.Uniform(bounds.x0, bounds.x1), b.rng.Uniform(bounds.z0, bounds.z1));
    const Rect rect = b.Footprint(id, c, yaw);
    const Rect with_chairs = Shrink(rect, -0.55);
    if (!InsideRoom(plan, r, Shrink(with_chairs, -0.1)) || !b.Reserve(with_chairs)) continue;
    if (b.rng.Chance(0.4)) {  // A rug.
      SceneObject rug = b.Surface(TextureKind::kFabric, kFloor, b.NewInstance());
      const int o = b.Add(rug);
      const Rect rr = Shrink(with_chairs, -0.15);
      b.scene.AddBox(Vector3d(rr.x0, 0.0, rr.z0), Vector3d(rr.x1, 0.012, rr.z1), o);
    }
    b.Place(id, Vector3d(c.x(), 0, c.y()), yaw);
    if (table.drop_on_top_m > 0.3f && b.rng.Chance(0.7)) {
      ThingsOnTop(b, pools, Shrink(rect, 0.1), table.drop_on_top_m, b.rng.UniformInt(1, 3));
    }
    if (pools.chairs.empty()) return;
    const int chair = b.Pick(pools.chairs);
    const double hx = 0.5 * (rect.x1 - rect.x0), hz = 0.5 * (rect.z1 - rect.z0);
    const double cd = 0.5 * entries[static_cast<size_t>(chair)].size_m.z();
    // Chairs face the table: front (+Z) towards its centre.
    const std::pair<Vector2d, double> seats[4] = {
        {Vector2d(c.x(), c.y() - hz - cd + 0.15), 0.0},
        {Vector2d(c.x(), c.y() + hz + cd - 0.15), kPi},
        {Vector2d(c.x() - hx - cd + 0.15, c.y()), kPi / 2},
        {Vector2d(c.x() + hx + cd - 0.15, c.y()), -kPi / 2}};
    for (const auto& [p, chair_yaw] : seats) {
      if (b.rng.Chance(0.8))
        b.Place(chair, Vector3d(p.x(), 0, p.y()), chair_yaw + b.rng.Uniform(-0.15, 0.15));
    }
    return;
  }
}

// A mirror on a wall (label object; depth is the mirror's plane, as a depth sensor sees it).
void Mirror(Builder& b, const Plan& plan, const std::vector<Run>& runs, int r) {
  for (int t = 0; t < 10; ++t) {
    const Run& run =
        runs[static_cast<size_t>(b.rng.UniformInt(0, static_cast<int>(runs.size()) - 1))];
    const Edge& e = run.edge;
    if (e.room != r || !run.openings.empty() || e.a1 - e.a0 < 1.2) continue;
    const double w = b.rng.Uniform(0.4, std::min(1.5, e.a1 - e.a0 - 0.4));
    const double a = b.rng.Uniform(e.a0 + w / 2 + 0.2, e.a1 - w / 2 - 0.2);
    const double y0 = b.rng.Uniform(0.3, 1.0), y1 = y0 + b.rng.Uniform(0.6, 1.2);
    SceneObject mirror;
    mirror.flat = true;
    mirror.tint = Vector3f(0.9f, 0.9f, 0.9f);
    mirror.specular = 1.0f;
    mirror.label = kObject;
    mirror.instance = b.NewInstance();
    const int o = b.Add(mirror);
    b.scene.AddQuad(RunPoint(e, a - w / 2, kWallInset + 0.01, y0),
                    RunPoint(e, a + w / 2, kWallInset + 0.01, y0),
                    RunPoint(e, a + w / 2, kWallInset + 0.01, y1),
                    RunPoint(e, a - w / 2, kWallInset + 0.01, y1), o);
    (void)plan;
    return;
  }
}

// Ceiling lights of a room: panels just below the ceiling.
void CeilingLights(Builder& b, const Plan& plan, int r, const RoomStyle& s, float radiance,
                   const Vector3f& colour) {
  std::vector<std::pair<int, int>> cells;
  for (int j = 1; j < plan.nz - 1; ++j) {
    for (int i = 1; i < plan.nx - 1; ++i) {
      if (plan.At(i, j) == r && plan.At(i + 1, j) == r && plan.At(i, j + 1) == r &&
          plan.At(i - 1, j) == r && plan.At(i, j - 1) == r)
        cells.push_back({i, j});
    }
  }
  if (cells.empty()) return;
  const int n = std::min<int>(static_cast<int>(cells.size()),
                              b.rng.UniformInt(1, 1 + static_cast<int>(cells.size()) / 12));
  SceneObject panel;
  panel.flat = true;
  panel.tint = Vector3f::Constant(0.8f);
  panel.emission = colour * radiance;
  panel.label = kObject;
  panel.instance = b.NewInstance();
  const int o = b.Add(panel);
  const bool round = b.rng.Chance(0.5);
  for (int k = 0; k < n; ++k) {
    const auto [i, j] =
        cells[static_cast<size_t>(b.rng.UniformInt(0, static_cast<int>(cells.size()) - 1))];
    const double cx = plan.X(i) + kCell / 2, cz = plan.Z(j) + kCell / 2;
    const double y = s.Height(cx, cz);
    const double half = b.rng.Uniform(0.15, 0.35);
    if (round) {
      b.scene.AddEllipsoid(Vector3d(cx, y - 0.08, cz), Vector3d(half * 0.6, 0.07, half * 0.6), o,
                           10);
    } else {
      b.scene.AddBox(Vector3d(cx - half, y - 0.04, cz - half),
                     Vector3d(cx + half, y - 0.005, cz + half), o);
    }
  }
}

// Beams across a flat ceiling.
void Beams(Builder& b, const Plan& plan, int r, const RoomStyle& s) {
  const int beam = b.Add(b.Surface(TextureKind::kWood, kCeiling, b.NewInstance()));
  const double depth = b.rng.Uniform(0.12, 0.25), width = b.rng.Uniform(0.1, 0.2);
  const int every = b.rng.UniformInt(2, 4);
  for (int j = 1; j < plan.nz; j += every) {
    int i = 0;
    while (i < plan.nx) {
      if (plan.At(i, j) != r || plan.At(i, j - 1) != r) {
        ++i;
        continue;
      }
      const int i0 = i;
      while (i < plan.nx && plan.At(i, j) == r && plan.At(i, j - 1) == r) ++i;
      const double z = plan.Z(j);
      b.scene.AddBox(Vector3d(plan.X(i0) + kWallInset, s.ceiling - depth, z - width / 2),
                     Vector3d(plan.X(i) - kWallInset, s.ceiling, z + width / 2), beam);
    }
  }
}

// Columns in a hall.
void Columns(Builder& b, const Plan& plan, int r, const RoomStyle& s) {
  const int column =
      b.Add(b.Surface(b.rng.Chance(0.5) ? TextureKind::kPlaster : TextureKind::kPhoto, kStructure,
                      b.NewInstance()));
  const int step = b.rng.UniformInt(6, 10);
  const double half = b.rng.Uniform(0.15, 0.3);
  const bool round = b.rng.Chance(0.5);
  for (int j = step / 2; j < plan.nz; j += step) {
    for (int i = step / 2; i < plan.nx; i += step) {
      if (plan.At(i, j) != r || plan.At(i - 1, j - 1) != r || plan.At(i + 1, j + 1) != r) continue;
      const double cx = plan.X(i), cz = plan.Z(j);
      if (!b.Reserve({cx - half, cz - half, cx + half, cz + half}, 0.1)) continue;
      if (round) {
        b.scene.AddCylinder(Vector3d(cx, 0, cz), half, s.Height(cx, cz), column, 16);
      } else {
        b.scene.AddBox(Vector3d(cx - half, 0, cz - half),
                       Vector3d(cx + half, s.Height(cx, cz), cz + half), column);
      }
    }
  }
}

// A daylight outdoor HDRI: not the indoor ones of blender-data ("interior", "studio"), whose
// walls would stand at infinity, nor "night"; any map when no other is left. -1 when none.
int PickDaylightEnvironment(Builder& b) {
  const SceneAssets& assets = b.assets;
  std::vector<int> candidates;
  for (int i = 0; i < assets.num_environments(); ++i) {
    const std::string& name = assets.environment_name(i);
    if (name != "interior" && name != "studio" && name != "night") candidates.push_back(i);
  }
  if (candidates.empty()) {
    for (int i = 0; i < assets.num_environments(); ++i) candidates.push_back(i);
  }
  return b.Pick(candidates);
}

// Lighting of an indoor scene: day (the HDRI through the windows, lamps off or dim) or night.
void IndoorLighting(Builder& b, bool* night) {
  const SceneAssets& assets = b.assets;
  *night = b.rng.Chance(0.25);
  const int n = assets.FindEnvironment("night");
  const int env = *night && n >= 0 ? n : PickDaylightEnvironment(b);
  if (env >= 0) {
    b.scene.lighting.environment =
        assets.Environment(env, *night ? 0.05f : static_cast<float>(b.rng.Uniform(1.0, 3.0)),
                           b.rng.Uniform(0, kTwoPi));
    b.scene.environment_name = assets.environment_name(env);
  }
}

SynthScene Home(Builder& b, bool hall) {
  const Pools pools = MakePools(b.assets.catalogue());
  // Floor plan: a main room of 1-3 rectangles (L, T, U), then 0-3 rooms around it.
  Plan plan;
  plan.nx = plan.nz = hall ? 48 : 32;
  plan.x0 = plan.z0 = -kCell * plan.nx / 2;
  plan.room.assign(static_cast<size_t>(plan.nx) * plan.nz, 0);
  const int c = plan.nx / 2;
  auto cells = [&](double lo, double hi) {
    return static_cast<int>(std::lround(b.rng.Uniform(lo, hi) / kCell));
  };
  const int w0 = cells(hall ? 8 : 3, hall ? 18 : 7), d0 = cells(hall ? 8 : 3, hall ? 18 : 6);
  FillRect(plan, c - w0 / 2, c - d0 / 2, c - w0 / 2 + w0, c - d0 / 2 + d0, 1);
  const int wings = b.rng.UniformInt(0, 2);  // 0 = a box, 1 = L/T, 2 = U/cross.
  for (int k = 0; k < wings; ++k) {
    const int ww = cells(1.5, hall ? 8 : 3.5), wd = cells(1.5, hall ? 8 : 3.5);
    const int side = b.rng.UniformInt(0, 3);
    // A wing wider than the room is placed flush with its first corner.
    const int along = b.rng.UniformInt(-w0 / 2, std::max(-w0 / 2, w0 / 2 - ww));
    if (side == 0)
      FillRect(plan, c + along, c + d0 - d0 / 2, c + along + ww, c + d0 - d0 / 2 + wd, 1);
    if (side == 1) FillRect(plan, c + along, c - d0 / 2 - wd, c + along + ww, c - d0 / 2, 1);
    if (side == 2)
      FillRect(plan, c + w0 - w0 / 2, c + along, c + w0 - w0 / 2 + wd, c + along + ww, 1);
    if (side == 3) FillRect(plan, c - w0 / 2 - wd, c + along, c - w0 / 2, c + along + ww, 1);
  }
  const int extra = hall ? b.rng.UniformInt(0, 1) : b.rng.UniformInt(0, 3);
  int rooms = 1;
  for (int k = 0; k < extra; ++k) {
    const int rw = cells(2.0, 4.5), rd = cells(2.0, 4.5);
    for (int t = 0; t < 20; ++t) {
      // A rectangle touching room 1 on one side.
      const int i0 = b.rng.UniformInt(1, plan.nx - rw - 1),
                j0 = b.rng.UniformInt(1, plan.nz - rd - 1);
      bool free = true, touches = false;
      for (int j = j0; j < j0 + rd && free; ++j) {
        for (int i = i0; i < i0 + rw; ++i) {
          if (plan.At(i, j) != 0) free = false;
          if (plan.At(i - 1, j) == 1 || plan.At(i + 1, j) == 1 || plan.At(i, j - 1) == 1 ||
              plan.At(i, j + 1) == 1)
            touches = true;
        }
      }
      if (!free || !touches) continue;
      FillRect(plan, i0, j0, i0 + rw, j0 + rd, ++rooms);
      break;
    }
  }
  // Styles.
  std::vector<RoomStyle> styles(static_cast<size_t>(rooms) + 1);
  const TextureKind floor_kinds[] = {TextureKind::kWood, TextureKind::kTiles, TextureKind::kPhoto,
                                     TextureKind::kWood};
  for (int r = 1; r <= rooms; ++r) {
    RoomStyle& s = styles[static_cast<size_t>(r)];
    s.ceiling = hall ? b.rng.Uniform(3.2, 6.0) : b.rng.Uniform(2.4, 3.1);
    if (!hall && b.rng.Chance(0.2)) {  // A sloped (attic) ceiling.
      s.slope = b.rng.Uniform(0.15, 0.5);
      s.slope_axis_x = b.rng.Chance(0.5);
      s.slope_origin = b.rng.Uniform(-2.0, 1.0);
    }
    s.type = static_cast<RoomType>(b.rng.UniformInt(0, 5));
    if (s.type == kBathroom && r == 1 && !hall) s.type = kLiving;
    SceneObject floor = b.Surface(floor_kinds[b.rng.UniformInt(0, 3)], kFloor, kGroundInstance);
    if (s.type == kBathroom || s.type == kKitchen)
      floor = b.Surface(TextureKind::kTiles, kFloor, kGroundInstance);
    floor.specular = b.rng.Chance(0.6) ? static_cast<float>(b.rng.Uniform(0.02, 0.15)) : 0.0f;
    floor.gloss_exponent = static_cast<float>(b.rng.Uniform(40, 600));
    s.floor = b.Add(floor);
    SceneObject wall = b.Surface(b.rng.Chance(0.1)   ? TextureKind::kBrick
                                 : b.rng.Chance(0.1) ? TextureKind::kPhoto
                                                     : TextureKind::kPlaster,
                                 kWall, b.NewInstance());
    if (wall.material.kind == TextureKind::kPlaster && b.rng.Chance(0.8)) {
      // Painted walls: mostly light, sometimes coloured.
      const float l = static_cast<float>(b.rng.Uniform(0.45, 0.85));
      wall.material.base = Vector3f(l * static_cast<float>(b.rng.Uniform(0.85, 1.05)), l,
                                    l * static_cast<float>(b.rng.Uniform(0.8, 1.05)));
      wall.material.accent = wall.material.base * 0.95f;
    }
    s.wall = b.Add(wall);
    SceneObject ceiling = b.Surface(TextureKind::kPlaster, kCeiling, b.NewInstance());
    const float cl = static_cast<float>(b.rng.Uniform(0.6, 0.85));
    ceiling.material.base = Vector3f::Constant(cl);
    ceiling.material.accent = Vector3f::Constant(cl * 0.97f);
    s.ceiling_object = b.Add(ceiling);
  }
  // The camera: a free cell of room 1 (or a doorway, sometimes), then the shell.
  std::vector<std::pair<int, int>> inner;
  for (int j = 0; j < plan.nz; ++j) {
    for (int i = 0; i < plan.nx; ++i) {
      bool ok = true;
      for (int dj = -1; dj <= 1 && ok; ++dj) {
        for (int di = -1; di <= 1; ++di) ok = ok && plan.At(i + di, j + dj) == 1;
      }
      if (ok) inner.push_back({i, j});
    }
  }
  if (inner.empty()) throw Error("home: no room for the camera (generator bug)");
  const auto [ci, cj] =
      inner[static_cast<size_t>(b.rng.UniformInt(0, static_cast<int>(inner.size()) - 1))];
  b.SetCamera(Vector2d(plan.X(ci) + kCell / 2 + b.rng.Uniform(-0.2, 0.2),
                       plan.Z(cj) + kCell / 2 + b.rng.Uniform(-0.2, 0.2)));
  const std::vector<Run> runs = BuildShell(b, plan, styles, hall);
  // Sometimes the tripod stands in a wide doorway between two rooms.
  if (b.rng.Chance(0.15)) {
    std::vector<Vector2d> doorways;
    for (const Run& run : runs) {
      if (run.edge.other == 0 || run.edge.room != 1) continue;
      for (const Opening& op : run.openings) {
        if (!op.window && op.a1 - op.a0 >= 1.3) {
          const Vector3d p = RunPoint(run.edge, 0.5 * (op.a0 + op.a1), 0.0, 0.0);
          doorways.push_back(Vector2d(p.x(), p.z()));
        }
      }
    }
    if (!doorways.empty())
      b.SetCamera(doorways[static_cast<size_t>(
          b.rng.UniformInt(0, static_cast<int>(doorways.size()) - 1))]);
  }
  // Keep doorways free (reserve the floor in front of every door).
  for (const Run& run : runs) {
    for (const Opening& op : run.openings) {
      if (op.window) continue;
      const Vector3d p0 = RunPoint(run.edge, op.a0, -0.7, 0),
                     p1 = RunPoint(run.edge, op.a1, 0.7, 0);
      b.Reserve({std::min(p0.x(), p1.x()), std::min(p0.z(), p1.z()), std::max(p0.x(), p1.x()),
                 std::max(p0.z(), p1.z())},
                0.0);
    }
  }
  // Lighting.
  bool night = false;
  IndoorLighting(b, &night);
  if (night || b.rng.Chance(0.3)) b.lamp_power = static_cast<float>(b.rng.Uniform(2.0, 8.0));
  const Vector3f warm(1.0f, 0.85f, 0.65f), neutral(1.0f, 0.97f, 0.92f);
  for (int r = 1; r <= rooms; ++r) {
    const bool on = night || b.rng.Chance(0.5);
    if (on)
      CeilingLights(b, plan, r, styles[static_cast<size_t>(r)],
                    static_cast<float>(b.rng.Uniform(night ? 6.0 : 3.0, night ? 20.0 : 10.0)),
                    b.rng.Chance(0.5) ? warm : neutral);
  }
  // Furniture.
  for (int r = 1; r <= rooms; ++r) {
    const RoomStyle& s = styles[static_cast<size_t>(r)];
    Rect bounds{1e9, 1e9, -1e9, -1e9};
    int n = 0;
    for (int j = 0; j < plan.nz; ++j) {
      for (int i = 0; i < plan.nx; ++i) {
        if (plan.At(i, j) != r) continue;
        ++n;
        bounds = {std::min(bounds.x0, plan.X(i)), std::min(bounds.z0, plan.Z(j)),
                  std::max(bounds.x1, plan.X(i + 1)), std::max(bounds.z1, plan.Z(j + 1))};
      }
    }
    const double area = n * kCell * kCell;
    FurnishWalls(b, pools, plan, runs, r, s.type, static_cast<int>(area * (hall ? 1.0 : 3.0)) + 6);
    if (s.type == kDining || s.type == kKitchen || s.type == kLiving || s.type == kOffice || hall) {
      const int groups = hall ? b.rng.UniformInt(1, 4) : 1;
      for (int g = 0; g < groups; ++g) TableGroup(b, pools, plan, r, Shrink(bounds, 0.8));
    }
    if (b.rng.Chance(0.35)) Mirror(b, plan, runs, r);
    if (hall && r == 1) Columns(b, plan, r, s);
    if (s.slope == 0.0 && !hall && b.rng.Chance(0.25)) Beams(b, plan, r, s);
    // Lamps and plants in free spots; people sometimes.
    for (int k = 0; k < static_cast<int>(area / 8) + 1; ++k) {
      const std::vector<int>* pool = b.rng.Chance(0.5) ? &pools.plants : &pools.lamps;
      if (b.rng.Chance(0.15)) pool = &pools.people;
      const int id = b.Pick(*pool);
      if (id < 0) continue;
      const Vector2d p(b.rng.Uniform(bounds.x0 + 0.4, bounds.x1 - 0.4),
                       b.rng.Uniform(bounds.z0 + 0.4, bounds.z1 - 0.4));
      const double yaw = b.rng.Uniform(0, kTwoPi);
      const Vector3f sz = b.assets.catalogue().entries()[static_cast<size_t>(id)].size_m;
      const double half = 0.5 * std::hypot(sz.x(), sz.z());
      const Rect rect{p.x() - half, p.y() - half, p.x() + half, p.y() + half};
      if (!InsideRoom(plan, r, Shrink(rect, -0.1)) || sz.y() > s.ceiling - 0.1 || !b.Reserve(rect))
        continue;
      b.Place(id, Vector3d(p.x(), 0, p.y()), yaw);
    }
  }
  return std::move(b.scene);
}

SynthScene Yard(Builder& b) {
  const Pools pools = MakePools(b.assets.catalogue());
  b.scene.lighting.outdoor = true;
  b.SetCamera(Vector2d(b.rng.Uniform(-2, 2), b.rng.Uniform(-2, 2)));
  const SceneAssets& assets = b.assets;
  if (const int env = PickDaylightEnvironment(b); env >= 0) {
    b.scene.lighting.environment = assets.Environment(
        env, static_cast<float>(b.rng.Uniform(1.0, 3.0)), b.rng.Uniform(0, kTwoPi));
    b.scene.environment_name = assets.environment_name(env);
  }
  // Ground: a lawn, a paved yard or a street.
  const TextureKind ground_kinds[] = {TextureKind::kGrass, TextureKind::kAsphalt,
                                      TextureKind::kTiles, TextureKind::kPhoto};
  const int ground =
      b.Add(b.Surface(ground_kinds[b.rng.UniformInt(0, 3)], kFloor, kGroundInstance));
  b.scene.AddQuad(Vector3d(-300, 0, -300), Vector3d(300, 0, -300), Vector3d(300, 0, 300),
                  Vector3d(-300, 0, 300), ground);
  // Houses around.
  const int houses = b.rng.UniformInt(2, 7);
  for (int k = 0; k < houses; ++k) {
    const double angle = b.rng.Uniform(0, kTwoPi), dist = b.rng.Uniform(7, 30);
    const double w = b.rng.Uniform(5, 16), d = b.rng.Uniform(5, 12), h = b.rng.Uniform(3, 12);
    const Vector2d c(dist * std::sin(angle), -dist * std::cos(angle));
    if (!b.Reserve({c.x() - w / 2, c.y() - d / 2, c.x() + w / 2, c.y() + d / 2}, 1.0)) continue;
    SceneObject facade = b.Surface(b.rng.Chance(0.5) ? TextureKind::kBrick : TextureKind::kPlaster,
                                   kWall, b.NewInstance());
    const int wall = b.Add(facade);
    b.scene.AddBox(Vector3d(c.x() - w / 2, 0, c.y() - d / 2),
                   Vector3d(c.x() + w / 2, h, c.y() + d / 2), wall);
    // A pitched roof.
    if (b.rng.Chance(0.6)) {
      const int roof = b.Add(b.Surface(TextureKind::kTiles, kStructure, b.NewInstance()));
      const double rh = b.rng.Uniform(1.5, 3.5);
      const Vector3d a(c.x() - w / 2 - 0.3, h, c.y() - d / 2 - 0.3),
          bb(c.x() + w / 2 + 0.3, h, c.y() - d / 2 - 0.3);
      const Vector3d cc(c.x() + w / 2 + 0.3, h, c.y() + d / 2 + 0.3),
          dd(c.x() - w / 2 - 0.3, h, c.y() + d / 2 + 0.3);
      const Vector3d r0(c.x() - w / 2 - 0.3, h + rh, c.y()), r1(c.x() + w / 2 + 0.3, h + rh, c.y());
      b.scene.AddQuad(a, bb, r1, r0, roof);
      b.scene.AddQuad(cc, dd, r0, r1, roof);
      b.scene.AddTriangle(a, r0, dd, roof);
      b.scene.AddTriangle(bb, cc, r1, roof);
    }
    // Windows: glossy dark panes on the facades (they reflect the sky).
    SceneObject glass;
    glass.flat = true;
    glass.tint = Vector3f(0.05f, 0.06f, 0.07f);
    glass.specular = 0.5f;
    glass.gloss_exponent = 2000.0f;
    glass.label = kStructure;
    glass.instance = b.NewInstance();
    const int pane = b.Add(glass);
    const int floors = std::max(1, static_cast<int>(h / 3.0));
    for (int f = 0; f < floors; ++f) {
      const double y0 = f * 3.0 + 1.0, y1 = y0 + 1.3;
      for (double x = c.x() - w / 2 + 1.0; x + 1.0 < c.x() + w / 2; x += 2.5) {
        for (int sgn : {-1, 1}) {
          const double z = c.y() + sgn * (d / 2 + 0.01);
          b.scene.AddQuad(Vector3d(x, y0, z), Vector3d(x + 1.0, y0, z), Vector3d(x + 1.0, y1, z),
                          Vector3d(x, y1, z), pane);
        }
      }
    }
  }
  // Catalogue things: trees, plants, fences, outdoor furniture, vehicles, people.
  struct Kind {
    const std::vector<int>* pool;
    int count;
    double r0, r1;
  };
  const Kind kinds[] = {{&pools.trees, b.rng.UniformInt(2, 10), 4, 35},
                        {&pools.plants, b.rng.UniformInt(2, 12), 1.5, 12},
                        {&pools.fences, b.rng.UniformInt(0, 6), 3, 15},
                        {&pools.outdoor_furniture, b.rng.UniformInt(0, 5), 1.5, 10},
                        {&pools.vehicles, b.rng.UniformInt(0, 4), 3, 20},
                        {&pools.people, b.rng.UniformInt(0, 4), 1.5, 12}};
  for (const Kind& kind : kinds) {
    for (int k = 0; k < kind.count; ++k) {
      const int id = b.Pick(*kind.pool);
      if (id < 0) break;
      const double angle = b.rng.Uniform(0, kTwoPi), dist = b.rng.Uniform(kind.r0, kind.r1);
      const Vector2d p =
          b.scene.camera_xz + Vector2d(dist * std::sin(angle), -dist * std::cos(angle));
      const double yaw = b.rng.Uniform(0, kTwoPi);
      const Vector3f sz = assets.catalogue().entries()[static_cast<size_t>(id)].size_m;
      const double half = 0.5 * std::hypot(sz.x(), sz.z());
      if (!b.Reserve({p.x() - half, p.y() - half, p.x() + half, p.y() + half}, 0.2)) continue;
      b.Place(id, Vector3d(p.x(), 0, p.y()), yaw);
    }
  }
  return std::move(b.scene);
}

}  // namespace

SceneAssets SceneAssets::Load(const std::vector<std::filesystem::path>& catalogues,
                              const std::vector<std::filesystem::path>& hdris) {
  SceneAssets assets;
  const auto catalogue_files = catalogues.empty() ? FurnitureCatalogue::DefaultFiles() : catalogues;
  if (catalogue_files.empty()) {
    throw Error(
        "no furniture catalogue found (install sweethome3d-furniture: scripts/setup-deps.sh)");
  }
  assets.catalogue_ = FurnitureCatalogue::Load(catalogue_files);
  const auto hdri_files = hdris.empty() ? EnvironmentMap::DefaultFiles() : hdris;
  if (hdri_files.empty()) {
    throw Error("no environment HDRI found (install blender-data: scripts/setup-deps.sh)");
  }
  for (const auto& file : hdri_files) {
    ImageF rgb = EnvironmentMap::ReadImage(file, 512);
    // Mean of the upper hemisphere (solid-angle weighted), for normalising.
    double sum = 0.0, weight = 0.0;
    for (int y = 0; y < rgb.height() / 2; ++y) {
      const double wgt = std::cos(EquirectPixelToLonLat(0, y, rgb.width(), rgb.height()).lat);
      for (int x = 0; x < rgb.width(); ++x) {
        const float v =
            0.2126f * rgb.at(x, y, 0) + 0.7152f * rgb.at(x, y, 1) + 0.0722f * rgb.at(x, y, 2);
        if (std::isfinite(v) && v > 0.0f) sum += wgt * v;
        weight += wgt;
      }
    }
    assets.upper_mean_.push_back(static_cast<float>(std::max(1e-6, sum / weight)));
    assets.hdris_.push_back(std::move(rgb));
    assets.names_.push_back(file.stem().string());
  }
  return assets;
}

int SceneAssets::FindEnvironment(const std::string& name) const {
  for (size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::shared_ptr<const EnvironmentMap> SceneAssets::Environment(int index, float mean,
                                                               double yaw_rad) const {
  const size_t i = static_cast<size_t>(index);
  return std::make_shared<EnvironmentMap>(hdris_.at(i), mean / upper_mean_.at(i), yaw_rad,
                                          names_.at(i));
}

void AddCatalogueModel(SynthScene& scene, const FurnitureCatalogue& catalogue, int entry,
                       const Eigen::Vector3d& base, double yaw_rad, uint16_t instance,
                       float light_power) {
  const CatalogueEntry& e = catalogue.entries().at(static_cast<size_t>(entry));
  const ModelMesh& mesh = catalogue.Mesh(entry);
  const Eigen::Matrix3f rotation =
      Eigen::AngleAxisf(static_cast<float>(yaw_rad), Vector3f::UnitY()).toRotationMatrix();
  std::vector<int> objects(mesh.materials.size(), -1);
  for (size_t m = 0; m < mesh.materials.size(); ++m) {
    const ModelMaterial& material = mesh.materials[m];
    SceneObject object;
    object.flat = true;
    object.tint = material.diffuse;
    if (material.texture >= 0 && material.texture < static_cast<int>(mesh.textures.size())) {
      object.texture = &mesh.textures[static_cast<size_t>(material.texture)];
      // OBJ exporters often leave Kd black or dim beside a texture: the texture alone then.
      if (object.tint.maxCoeff() < 0.05f) object.tint = Vector3f::Ones();
    }
    const float ks = material.specular.maxCoeff();
    if (ks > 0.05f && material.shininess > 5.0f) {
      object.specular = std::min(0.3f, 0.5f * ks);
      object.gloss_exponent = std::min(2000.0f, material.shininess * 4.0f);
    }
    if (material.opacity < 0.95f) {
      object.opacity = std::max(0.05f, material.opacity);
      object.transmission = material.diffuse.cwiseMax(0.5f).cwiseMin(1.0f);
    }
    object.emission = material.emission;
    object.label = e.label;
    object.instance = instance;
    objects[m] = scene.AddObject(object);
  }
  const size_t first = scene.vertices().size() / 3;
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vector3f p = rotation * mesh.positions[v] + Vector3f(0, e.elevation_m, 0);
    scene.AddShadedVertex(base + p.cast<double>(), rotation * mesh.normals[v], mesh.uvs[v]);
  }
  for (size_t t = 0; t < mesh.num_triangles(); ++t) {
    const int m = mesh.triangle_material[t];
    scene.AddIndexedTriangle(static_cast<uint32_t>(first + mesh.indices[3 * t]),
                             static_cast<uint32_t>(first + mesh.indices[3 * t + 1]),
                             static_cast<uint32_t>(first + mesh.indices[3 * t + 2]),
                             objects[static_cast<size_t>(m)]);
  }
  // Light sources: emissive spheres, the power shared among them.
  if (light_power > 0.0f && !e.lights.empty()) {
    for (const CatalogueLight& light : e.lights) {
      const float r = std::max(0.01f, 0.5f * light.diameter_m);
      const float luminance = std::max(
          1e-3f, 0.2126f * light.color.x() + 0.7152f * light.color.y() + 0.0722f * light.color.z());
      const float radiance = light_power / static_cast<float>(e.lights.size()) /
                             (static_cast<float>(kPi) * 4.0f * static_cast<float>(kPi) * r * r);
      SceneObject bulb;
      bulb.flat = true;
      bulb.tint = Vector3f::Constant(0.8f);
      bulb.emission = light.color / luminance * radiance;
      bulb.label = e.label;
      bulb.instance = instance;
      const int o = scene.AddObject(bulb);
      const Vector3f p = rotation * (light.position_m + Vector3f(0, e.elevation_m, 0));
      scene.AddEllipsoid(base + p.cast<double>(), Vector3d::Constant(r), o, 8);
    }
  }
}

SynthScene GeneratePhotorealScene(SceneFamily family, uint64_t seed, const TextureLibrary& textures,
                                  const SceneAssets& assets) {
  Builder builder(family, seed, textures, assets);
  switch (family) {
    case SceneFamily::kHome:
      return Home(builder, false);
    case SceneFamily::kHall:
      return Home(builder, true);
    case SceneFamily::kYard:
      return Yard(builder);
    default:
      break;
  }
  throw Error(std::string("scene family '") + FamilyName(family) +
              "' is procedural: use GenerateScene");
}

}  // namespace eyelevel
