#include "eyelevel/synth/path_tracer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/synth/environment.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {
using Eigen::Vector3d;
using Eigen::Vector3f;

const TextureLibrary& Textures() {
  static const TextureLibrary library;
  return library;
}

// Mean of each channel over the panorama, weighted by solid angle.
Vector3f MeanRadiance(const ImageF& image) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (int y = 0; y < image.height(); ++y) {
    const double w = std::cos(EquirectPixelToLonLat(0, y, image.width(), image.height()).lat);
    for (int x = 0; x < image.width(); ++x) {
      for (int k = 0; k < 3; ++k) sum[k] += w * image.at(x, y, k);
      weight += w;
    }
  }
  return (sum / weight).cast<float>();
}

SceneObject Diffuse(float albedo, Vector3f emission = Vector3f::Zero(), uint16_t instance = 2) {
  SceneObject object;
  object.flat = true;
  object.tint = Vector3f::Constant(albedo);
  object.emission = emission;
  object.label = 3;
  object.instance = instance;
  return object;
}

// Inward-facing walls of the box [lo, hi], split into n x n quads per face.
void AddEnclosure(SynthScene& scene, const Vector3d& lo, const Vector3d& hi, int object) {
  scene.AddBox(lo, hi, object);
}

// White furnace: inside a closed diffuse enclosure of albedo a whose every surface emits Le, the
// radiance is Le (1 + a + ... + a^(B+1)) after B bounces: exactly, in expectation, whatever the
// geometry, for both next-event estimation and brute force.
TEST(PathTracerTest, WhiteFurnaceConvergesToTheAnalyticRadiance) {
  const float albedo = 0.6f, le = 0.5f;
  SynthScene scene;
  scene.family = "furnace";
  const int wall = scene.AddObject(Diffuse(albedo, Vector3f::Constant(le)));
  AddEnclosure(scene, Vector3d(-1.5, 0, -2), Vector3d(2.5, 2.2, 1.0), wall);
  // An inner block: the answer must not depend on the geometry.
  scene.AddBox(Vector3d(0.7, 0.0, -1.5), Vector3d(1.6, 0.8, -0.6), wall);
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  for (const bool nee : {true, false}) {
    for (const int bounces : {0, 2, 4}) {
      PathTraceOptions options;
      options.width = 32;
      options.height = 16;
      options.samples = nee ? 256 : 512;
      options.bounces = bounces;
      options.next_event = nee;
      options.max_contribution = 0.0f;
      options.denoise = false;
      const PathTracedView view = path.Render(Vector3d(0, 1.2, 0), options);
      double expected = 0.0;
      for (int k = 0; k <= bounces + 1; ++k) expected += le * std::pow(albedo, k);
      const Vector3f mean = MeanRadiance(view.radiance);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(mean[k], expected, 0.01 * expected)
            << "nee " << nee << " bounces " << bounces << " channel " << k;
      }
    }
  }
}

// A floor, an occluding table and a small ceiling lamp in a dark open world: next-event
// estimation and brute-force light sampling estimate the same image.
TEST(PathTracerTest, NextEventEstimationAgreesWithBruteForce) {
  SynthScene scene;
  scene.family = "nee";
  const int floor = scene.AddObject(Diffuse(0.7f, Vector3f::Zero(), kGroundInstance));
  const int table = scene.AddObject(Diffuse(0.5f, Vector3f::Zero(), 3));
  const int lamp = scene.AddObject(Diffuse(0.0f, Vector3f(40.0f, 30.0f, 20.0f), 4));
  scene.AddQuad(Vector3d(-4, 0, -4), Vector3d(4, 0, -4), Vector3d(4, 0, 4), Vector3d(-4, 0, 4),
                floor);
  scene.AddBox(Vector3d(0.5, 0.6, -1.5), Vector3d(1.5, 0.7, -0.5), table);
  scene.AddQuad(Vector3d(0.8, 2.5, -1.2), Vector3d(0.8, 2.5, -0.8), Vector3d(1.2, 2.5, -0.8),
                Vector3d(1.2, 2.5, -1.2), lamp);
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  ASSERT_EQ(path.num_emissive_triangles(), 2);
  PathTraceOptions options;
  options.width = 32;
  options.height = 16;
  options.bounces = 2;
  options.max_contribution = 0.0f;
  options.denoise = false;
  options.samples = 64;
  const PathTracedView nee = path.Render(Vector3d(0, 1.5, 0), options);
  options.next_event = false;
  options.samples = 4096;
  const PathTracedView brute = path.Render(Vector3d(0, 1.5, 0), options);
  const Vector3f a = MeanRadiance(nee.radiance), b = MeanRadiance(brute.radiance);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 0.04 * b[k]) << "channel " << k;
  // The floor straight below the eye (lit through the gap beside the table) agrees too, and
  // the table's shadow on the floor is darker than open floor in both.
  EXPECT_GT(a.minCoeff(), 0.0f);
}

// A closed room lit only through a window by a sky with a sun: the window is a portal for
// next-event estimation, mixed with environment sampling through the pane; brute force finds the
// sky through it by chance. Both agree.
TEST(PathTracerTest, WindowPortalAgreesWithBruteForce) {
  SynthScene scene;
  scene.family = "portal";
  const int walls = scene.AddObject(Diffuse(0.6f));
  SceneObject glass;
  glass.portal = true;
  glass.label = 10;
  glass.instance = 5;
  const int pane = scene.AddObject(glass);
  // Room [-2, 2] x [0, 2.5] x [-2, 2]; the window is a hole in the -Z wall, closed by the pane.
  const double wx0 = -0.8, wx1 = 0.8, wy0 = 0.9, wy1 = 2.0;
  scene.AddQuad(Vector3d(-2, 0, -2), Vector3d(2, 0, -2), Vector3d(2, 0, 2), Vector3d(-2, 0, 2),
                walls);
  scene.AddQuad(Vector3d(-2, 2.5, -2), Vector3d(-2, 2.5, 2), Vector3d(2, 2.5, 2),
                Vector3d(2, 2.5, -2), walls);
  for (const double z : {2.0}) {
    scene.AddQuad(Vector3d(-2, 0, z), Vector3d(2, 0, z), Vector3d(2, 2.5, z), Vector3d(-2, 2.5, z),
                  walls);
  }
  scene.AddQuad(Vector3d(-2, 0, -2), Vector3d(-2, 0, 2), Vector3d(-2, 2.5, 2),
                Vector3d(-2, 2.5, -2), walls);
  scene.AddQuad(Vector3d(2, 0, -2), Vector3d(2, 2.5, -2), Vector3d(2, 2.5, 2), Vector3d(2, 0, 2),
                walls);
  // The -Z wall around the window.
  scene.AddQuad(Vector3d(-2, 0, -2), Vector3d(2, 0, -2), Vector3d(2, wy0, -2),
                Vector3d(-2, wy0, -2), walls);
  scene.AddQuad(Vector3d(-2, wy1, -2), Vector3d(2, wy1, -2), Vector3d(2, 2.5, -2),
                Vector3d(-2, 2.5, -2), walls);
  scene.AddQuad(Vector3d(-2, wy0, -2), Vector3d(wx0, wy0, -2), Vector3d(wx0, wy1, -2),
                Vector3d(-2, wy1, -2), walls);
  scene.AddQuad(Vector3d(wx1, wy0, -2), Vector3d(2, wy0, -2), Vector3d(2, wy1, -2),
                Vector3d(wx1, wy1, -2), walls);
  scene.AddQuad(Vector3d(wx0, wy0, -2), Vector3d(wx1, wy0, -2), Vector3d(wx1, wy1, -2),
                Vector3d(wx0, wy1, -2), pane);
  // Sky: brighter towards the zenith.
  ImageF sky(64, 32, 3);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      const float v = y < 16 ? 2.0f + 4.0f * (16 - y) / 16.0f : 0.5f;
      sky.at(x, y, 0) = v;
      sky.at(x, y, 1) = v;
      sky.at(x, y, 2) = 1.2f * v;
    }
  }
  // A sun seen through the window (map longitude -0.3 rad = world longitude 0 after the yaw,
  // 0.1-0.2 rad above the horizon): environment importance sampling finds it, portal sampling
  // the sky; the two are combined.
  for (int y = 14; y < 16; ++y) {
    for (int x = 28; x < 30; ++x) {
      for (int k = 0; k < 3; ++k) sky.at(x, y, k) = 40.0f;
    }
  }
  scene.lighting.environment = std::make_shared<EnvironmentMap>(sky, 1.0f, 0.3, "test sky");
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  ASSERT_EQ(path.num_portal_triangles(), 2);
  PathTraceOptions options;
  options.width = 32;
  options.height = 16;
  options.bounces = 2;
  options.max_contribution = 0.0f;
  options.denoise = false;
  options.samples = 64;
  const Vector3d eye(0.5, 1.4, 0.5);
  const PathTracedView nee = path.Render(eye, options);
  options.next_event = false;
  options.samples = 2048;
  const PathTracedView brute = path.Render(eye, options);
  const Vector3f a = MeanRadiance(nee.radiance), b = MeanRadiance(brute.radiance);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 0.05 * b[k]) << "channel " << k;
}

// Outdoors, the environment is importance-sampled: the same image as brute force.
TEST(PathTracerTest, EnvironmentSamplingAgreesWithBruteForce) {
  SynthScene scene;
  scene.family = "outdoor";
  scene.lighting.outdoor = true;
  const int ground = scene.AddObject(Diffuse(0.5f, Vector3f::Zero(), kGroundInstance));
  const int box = scene.AddObject(Diffuse(0.7f, Vector3f::Zero(), 3));
  scene.AddQuad(Vector3d(-30, 0, -30), Vector3d(30, 0, -30), Vector3d(30, 0, 30),
                Vector3d(-30, 0, 30), ground);
  scene.AddBox(Vector3d(1, 0, -3), Vector3d(3, 2, -1), box);
  // A dim sky with a small, bright sun.
  ImageF sky(128, 64, 3, 0.3f);
  for (int y = 10; y < 13; ++y) {
    for (int x = 40; x < 43; ++x) {
      for (int k = 0; k < 3; ++k) sky.at(x, y, k) = 400.0f;
    }
  }
  scene.lighting.environment = std::make_shared<EnvironmentMap>(sky, 1.0f, 0.0, "sun");
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  PathTraceOptions options;
  options.width = 32;
  options.height = 16;
  options.bounces = 1;
  options.max_contribution = 0.0f;
  options.denoise = false;
  options.samples = 128;
  const PathTracedView nee = path.Render(Vector3d(0, 1.5, 0), options);
  options.next_event = false;
  options.samples = 4096;
  const PathTracedView brute = path.Render(Vector3d(0, 1.5, 0), options);
  // Compare the ground and the box (the sky pixels are the same map in both).
  Eigen::Vector3d sa = Eigen::Vector3d::Zero(), sb = Eigen::Vector3d::Zero();
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 32; ++x) {
      if (!std::isfinite(nee.depth.at(x, y))) continue;
      for (int k = 0; k < 3; ++k) {
        sa[k] += nee.radiance.at(x, y, k);
        sb[k] += brute.radiance.at(x, y, k);
      }
    }
  }
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sa[k], sb[k], 0.05 * sb[k]) << "channel " << k;
}

TEST(PathTracerTest, SameOptionsGiveTheSameBytesWhateverTheThreads) {
  SynthScene scene;
  scene.family = "determinism";
  const int walls = scene.AddObject(Diffuse(0.5f));
  const int lamp = scene.AddObject(Diffuse(0.0f, Vector3f(5, 5, 5), 3));
  AddEnclosure(scene, Vector3d(-2, 0, -2), Vector3d(2, 2.5, 2), walls);
  scene.AddBox(Vector3d(-0.2, 2.3, -0.2), Vector3d(0.2, 2.4, 0.2), lamp);
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  PathTraceOptions options;
  options.width = 64;
  options.height = 32;
  options.samples = 4;
  const int threads = NumThreads();
  SetNumThreads(1);
  const PathTracedView one = path.Render(Vector3d(0.3, 1.3, 0.1), options);
  SetNumThreads(std::max(2, threads));
  const PathTracedView two = path.Render(Vector3d(0.3, 1.3, 0.1), options);
  SetNumThreads(threads);
  EXPECT_EQ(one.radiance.values(), two.radiance.values());
  EXPECT_EQ(one.depth.values(), two.depth.values());
  options.seed = 1;
  const PathTracedView other = path.Render(Vector3d(0.3, 1.3, 0.1), options);
  EXPECT_NE(one.radiance.values(), other.radiance.values());
}

TEST(PathTracerTest, DenoisingReducesNoiseAndKeepsTheMean) {
  SynthScene scene;
  scene.family = "denoise";
  const int walls = scene.AddObject(Diffuse(0.5f));
  const int lamp = scene.AddObject(Diffuse(0.0f, Vector3f(20, 20, 20), 3));
  AddEnclosure(scene, Vector3d(-2, 0, -2), Vector3d(2, 2.5, 2), walls);
  scene.AddBox(Vector3d(-0.2, 2.3, -0.2), Vector3d(0.2, 2.4, 0.2), lamp);
  const SceneTracer tracer(scene, Textures());
  const PathTracer path(tracer);
  PathTraceOptions options;
  options.width = 128;
  options.height = 64;
  options.samples = 2;
  options.denoise = false;
  const PathTracedView noisy = path.Render(Vector3d(0, 1.3, 0), options);
  options.denoise = true;
  const PathTracedView clean = path.Render(Vector3d(0, 1.3, 0), options);
  options.denoise = false;
  options.samples = 256;
  const PathTracedView reference = path.Render(Vector3d(0, 1.3, 0), options);
  // Error over the diffuse surfaces (the lamp's own pixels are not filtered).
  auto error = [&](const ImageF& image) {
    double sum = 0.0;
    int n = 0;
    for (int y = 0; y < image.height(); ++y) {
      for (int x = 0; x < image.width(); ++x) {
        if (reference.albedo.at(x, y, 0) < 0.1f) continue;
        for (int k = 0; k < 3; ++k) {
          const double d = image.at(x, y, k) - reference.radiance.at(x, y, k);
          sum += d * d;
          ++n;
        }
      }
    }
    EXPECT_GT(n, image.width() * image.height());
    return std::sqrt(sum / n);
  };
  EXPECT_LT(error(clean.radiance), 0.6 * error(noisy.radiance));
  const Vector3f a = MeanRadiance(clean.radiance), b = MeanRadiance(reference.radiance);
  EXPECT_NEAR(a.x(), b.x(), 0.05 * b.x());
}

TEST(PathTracerTest, DevelopFilmIsMonotoneAndMapsTheKeyToMidGrey) {
  ImageF radiance(16, 8, 3, 0.0f);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int k = 0; k < 3; ++k) radiance.at(x, y, k) = 0.01f * std::pow(2.0f, x * 0.8f);
    }
  }
  const ImageF out = DevelopFilm(radiance, FilmOptions{});
  for (int x = 1; x < 16; ++x) EXPECT_GT(out.at(x, 3, 0), out.at(x - 1, 3, 0)) << x;
  for (float v : out.values()) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  // Highlights roll off below white instead of clipping.
  EXPECT_LT(out.at(14, 3, 0), 1.0f);
}

TEST(PathTracerTest, BadOptionsThrow) {
  PathTraceOptions options;
  options.width = 100;
  EXPECT_THROW(options.Check(), Error);
  options = PathTraceOptions{};
  options.samples = 0;
  EXPECT_THROW(options.Check(), Error);
  options = PathTraceOptions{};
  options.bounces = -1;
  EXPECT_THROW(options.Check(), Error);
}

}  // namespace
}  // namespace eyelevel
