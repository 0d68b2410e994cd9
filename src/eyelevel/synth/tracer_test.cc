#include "eyelevel/synth/tracer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/synth/families.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;
using Eigen::Vector3d;

const TextureLibrary& Textures() {
  static const TextureLibrary library;  // Procedural only: tests do not depend on packages.
  return library;
}

// A ground plane y = 0 and a box [1, 2] x [0, 1] x [-3, -2].
SynthScene PlaneAndBox() {
  SynthScene scene;
  scene.family = "test";
  scene.lighting.outdoor = true;
  SceneObject ground;
  ground.label = 1;
  ground.instance = kGroundInstance;
  const int g = scene.AddObject(ground);
  scene.AddQuad(Vector3d(-100, 0, -100), Vector3d(100, 0, -100), Vector3d(100, 0, 100),
                Vector3d(-100, 0, 100), g);
  SceneObject box;
  box.label = 5;
  box.instance = 7;
  scene.AddBox(Vector3d(1, 0, -3), Vector3d(2, 1, -2), scene.AddObject(box));
  return scene;
}

// Entry distance into the box [lo, hi] along the ray, or +inf.
double EnterBox(const Vector3d& o, const Vector3d& d, const Vector3d& lo, const Vector3d& hi) {
  double t0 = -1e30, t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return INFINITY;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return (t0 <= t1 && t0 > 0) ? t0 : INFINITY;
}

TEST(TracerTest, DepthAndLabelsMatchThePlaneAndTheBox) {
  const SynthScene scene = PlaneAndBox();
  const SceneTracer tracer(scene, Textures());
  const Vector3d eye(0.2, 1.4, 0.1);
  TraceOptions options;
  options.width = 256;
  options.height = 128;
  options.aa_samples = 1;
  options.ao_rays = 0;
  const TracedView view = tracer.Render(eye, options);
  int box_pixels = 0, ground_pixels = 0;
  for (int y = 0; y < options.height; ++y) {
    for (int x = 0; x < options.width; ++x) {
      const Vector3d d = EquirectPixelToDirection(x, y, options.width, options.height);
      const double t_box = EnterBox(eye, d, Vector3d(1, 0, -3), Vector3d(2, 1, -2));
      double t_ground = d.y() < 0 ? eye.y() / -d.y() : INFINITY;
      const Vector3d g = eye + t_ground * d;
      if (std::abs(g.x()) > 100 || std::abs(g.z()) > 100) t_ground = INFINITY;
      const double expected = std::min(t_box, t_ground);
      const float depth = view.depth.at(x, y);
      if (std::isinf(expected)) {
        ASSERT_TRUE(std::isinf(depth)) << x << "," << y;
        ASSERT_EQ(view.labels.at(x, y), 4);  // Sky.
        continue;
      }
      ASSERT_NEAR(depth, expected, 1e-4 * expected + 1e-4) << x << "," << y;
      const bool on_box = t_box < t_ground;
      ASSERT_EQ(view.labels.at(x, y), on_box ? 5 : 1) << x << "," << y;
      ASSERT_EQ(view.instances.at(x, y), on_box ? 7 : kGroundInstance) << x << "," << y;
      (on_box ? box_pixels : ground_pixels)++;
    }
  }
  EXPECT_GT(box_pixels, 100);
  EXPECT_GT(ground_pixels, 1000);
  EXPECT_NEAR(tracer.TraceDistance(eye, Vector3d(0, -1, 0)), 1.4, 1e-5);
}

TEST(TracerTest, DisocclusionOfTwoPlanesIsTheAnalyticRegion) {
  // A back wall at z = -5 and an occluder at z = -2 whose top edge is at y = 1. From the capture
  // eye at 1.5 m the wall is hidden below y = 0.25; from 1.75 m it is visible above y = -0.125:
  // the band y in [-0.125, 0.25) of the wall is disoccluded.
  SynthScene scene;
  scene.family = "test";
  SceneObject wall;
  wall.label = 3;
  const int w_obj = scene.AddObject(wall);
  scene.AddQuad(Vector3d(-50, -50, -5), Vector3d(50, -50, -5), Vector3d(50, 50, -5),
                Vector3d(-50, 50, -5), w_obj);
  const int o_obj = scene.AddObject(wall);
  scene.AddQuad(Vector3d(-50, -50, -2), Vector3d(50, -50, -2), Vector3d(50, 1, -2),
                Vector3d(-50, 1, -2), o_obj);
  const SceneTracer tracer(scene, Textures());
  const Vector3d capture(0, 1.5, 0), target(0, 1.75, 0);
  const int w = 512, h = 256;
  TraceOptions options;
  options.width = w;
  options.height = h;
  options.aa_samples = 1;
  options.ao_rays = 0;
  const TracedView view = tracer.Render(target, options);
  const ImageU8 mask = tracer.Disocclusion(target, view.depth, capture);
  int region = 0, mismatches = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Vector3d d = EquirectPixelToDirection(x, y, w, h);
      bool expected = false;
      if (d.z() < -1e-9) {
        const double y_occluder = target.y() + d.y() * (-2.0 / d.z());
        const double y_wall = target.y() + d.y() * (-5.0 / d.z());
        const double x_wall = d.x() * (-5.0 / d.z());
        const bool wall_seen = y_occluder >= 1.0 && std::abs(x_wall) < 50 && y_wall < 50;
        expected = wall_seen && y_wall < 0.25 && y_wall > -50;
        // Sky beyond the wall's edges, hidden from the capture eye by the occluder or the wall.
        const double x_occluder = d.x() * (-2.0 / d.z());
        const double y_capture_occluder = capture.y() + d.y() * (-2.0 / d.z());
        const double y_capture_wall = capture.y() + d.y() * (-5.0 / d.z());
        const bool hidden =
            (y_capture_occluder < 1.0 && y_capture_occluder > -50 && std::abs(x_occluder) < 50) ||
            (std::abs(y_capture_wall) < 50 && std::abs(x_wall) < 50);
        expected = expected || (y_occluder >= 1.0 && !wall_seen && hidden);
      }
      region += expected;
      mismatches += expected != (mask.at(x, y) != 0);
    }
  }
  EXPECT_GT(region, 500);
  // Only pixels whose centre ray passes within a pixel of the region's edges may differ.
  EXPECT_LT(mismatches, region / 50) << "region " << region;
}

TEST(TracerTest, SkyRevealedAboveAnOccluderIsDisoccluded) {
  // Only the occluder at z = -2 (top edge y = 1) in front of the sky. From 1.75 m the sky is seen
  // just above the edge in directions that, from the capture eye at 1.5 m, hit the occluder.
  SynthScene scene;
  scene.family = "test";
  SceneObject occluder;
  occluder.label = 3;
  const int o_obj = scene.AddObject(occluder);
  scene.AddQuad(Vector3d(-50, -50, -2), Vector3d(50, -50, -2), Vector3d(50, 1, -2),
                Vector3d(-50, 1, -2), o_obj);
  const SceneTracer tracer(scene, Textures());
  const Vector3d capture(0, 1.5, 0), target(0, 1.75, 0);
  const int w = 512, h = 256;
  TraceOptions options;
  options.width = w;
  options.height = h;
  options.aa_samples = 1;
  options.ao_rays = 0;
  const TracedView view = tracer.Render(target, options);
  const ImageU8 mask = tracer.Disocclusion(target, view.depth, capture);
  int region = 0, mismatches = 0, sky_marked = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Vector3d d = EquirectPixelToDirection(x, y, w, h);
      bool expected = false;
      if (d.z() < -1e-9) {
        const double t = -2.0 / d.z();
        const double x_hit = d.x() * t;
        const bool seen_from_target = target.y() + d.y() * t < 1.0 && std::abs(x_hit) < 50;
        const bool hidden_from_capture =
            capture.y() + d.y() * t < 1.0 && std::abs(x_hit) < 50 && capture.y() + d.y() * t > -50;
        expected = !seen_from_target && hidden_from_capture;
      }
      region += expected;
      mismatches += expected != (mask.at(x, y) != 0);
      sky_marked += mask.at(x, y) != 0 && std::isinf(view.depth.at(x, y));
    }
  }
  EXPECT_GT(region, 300);
  EXPECT_EQ(sky_marked, std::count(mask.values().begin(), mask.values().end(), 1));
  EXPECT_LT(mismatches, region / 50) << "region " << region;
}

TEST(FamiliesTest, EveryFamilyGeneratesPlausibleDeterministicScenes) {
  for (SceneFamily family : kAllFamilies) {
    const SynthScene a = GenerateScene(family, 1234, Textures());
    const SynthScene b = GenerateScene(family, 1234, Textures());
    const SynthScene c = GenerateScene(family, 99, Textures());
    EXPECT_EQ(a.vertices(), b.vertices()) << FamilyName(family);
    EXPECT_NE(a.vertices(), c.vertices()) << FamilyName(family);
    EXPECT_GT(a.num_triangles(), 50u) << FamilyName(family);
    EXPECT_GT(a.objects().size(), 5u) << FamilyName(family);
    EXPECT_EQ(a.family, FamilyName(family));
    EXPECT_EQ(ParseFamily(FamilyName(family)), family);
  }
  EXPECT_THROW(ParseFamily("moon"), Error);
}

class SynthDatasetTest : public ::testing::Test {
 protected:
  SynthOptions SmallOptions(const fs::path& out) const {
    SynthOptions options;
    options.generator = 2;
    options.families = {SceneFamily::kRoom, SceneFamily::kCorridor, SceneFamily::kPark,
                        SceneFamily::kStreet};
    options.count = 4;
    options.seed = 42;
    options.width = 128;
    options.height = 64;
    options.shifts_m = {-0.25, 0.25};
    options.output = out;
    options.texture_folders = {dir_ / "no-textures"};
    return options;
  }
  TempDir temp_{"eyelevel_synth_"};
  const fs::path& dir_ = temp_.path();
};

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST_F(SynthDatasetTest, SameSeedGivesByteIdenticalFiles) {
  RunSynth(SmallOptions(dir_ / "a"));
  RunSynth(SmallOptions(dir_ / "b"));
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir_ / "a")) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), dir_ / "a");
    ASSERT_TRUE(fs::exists(dir_ / "b" / rel)) << rel;
    ASSERT_EQ(FileBytes(entry.path()), FileBytes(dir_ / "b" / rel)) << rel;
    ++files;
  }
  // 4 scenes x (meta + 3 views x 4 images + 2 disocclusion masks).
  EXPECT_EQ(files, 4 * (1 + 3 * 4 + 2));
}

TEST_F(SynthDatasetTest, ViewsDifferOnlyByCameraHeightAndTheGroundIsMetric) {
  RunSynth(SmallOptions(dir_ / "a"));
  const std::vector<SynthSceneInfo> scenes = ListSynthScenes(dir_ / "a");
  ASSERT_EQ(scenes.size(), 4u);
  for (const SynthSceneInfo& scene : scenes) {
    ASSERT_EQ(scene.views.size(), 3u);
    EXPECT_GE(scene.capture_height_m, 1.2);
    EXPECT_LE(scene.capture_height_m, 1.7);
    const SynthViewInfo& capture = scene.views.front();
    EXPECT_EQ(capture.shift_m, 0.0);
    for (const SynthViewInfo& view : scene.views) {
      EXPECT_NEAR(view.height_m, scene.capture_height_m + view.shift_m, 1e-9);
      // Same x and z as the capture; y differs by exactly the shift.
      EXPECT_EQ(view.camera_position_m.x(), capture.camera_position_m.x());
      EXPECT_EQ(view.camera_position_m.z(), capture.camera_position_m.z());
      EXPECT_NEAR(view.camera_position_m.y() - capture.camera_position_m.y(), view.shift_m, 1e-12);
      EXPECT_NEAR(view.camera_position_m.y(), view.height_m, 1e-12);
      // Every pixel of the ground the camera stands on is exactly the camera height below it:
      // depth * sin(-lat) = height (within 1%), which fixes metric scale and the frame.
      const DepthMap depth = ReadDepth(scene.folder / view.name / "depth.exr");
      const ImageU16 instances = ReadInstances(scene.folder / view.name / "instances.png");
      int ground = 0;
      for (int y = 0; y < depth.height(); ++y) {
        const double lat = EquirectPixelToLonLat(0, y, depth.width(), depth.height()).lat;
        for (int x = 0; x < depth.width(); ++x) {
          if (instances.at(x, y) != kGroundInstance) continue;
          ++ground;
          ASSERT_NEAR(depth.at(x, y) * std::sin(-lat), view.height_m, 0.01 * view.height_m)
              << scene.folder << " " << view.name << " pixel " << x << "," << y;
        }
      }
      EXPECT_GT(ground, 100) << scene.folder << " " << view.name;
    }
  }
}

}  // namespace
}  // namespace eyelevel
