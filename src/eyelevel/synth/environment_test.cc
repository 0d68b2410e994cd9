#include "eyelevel/synth/environment.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// A map with a bright patch and a gradient, so the distribution is far from uniform.
ImageF TestMap() {
  ImageF map(64, 32, 3);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      const float v = 0.1f + 0.05f * x + ((x > 40 && x < 46 && y > 8 && y < 12) ? 50.0f : 0.0f);
      map.at(x, y, 0) = v;
      map.at(x, y, 1) = 0.5f * v;
      map.at(x, y, 2) = 0.2f + 0.01f * y;
    }
  }
  return map;
}

TEST(EnvironmentMapTest, RadianceLooksUpThePixelOfADirectionTurnedByTheYaw) {
  const ImageF map = TestMap();
  const EnvironmentMap env(map, 2.0f, 0.0, "test");
  for (int y = 0; y < 32; y += 5) {
    for (int x = 0; x < 64; x += 7) {
      const Eigen::Vector3f d = EquirectPixelToDirection(x, y, 64, 32).cast<float>();
      EXPECT_FLOAT_EQ(env.Radiance(d).x(), 2.0f * map.at(x, y, 0)) << x << "," << y;
    }
  }
  // Turned by +90 degrees: what was at longitude 0 is now at +90 (to the right, +X).
  const EnvironmentMap turned(map, 1.0f, kPi / 2, "turned");
  const Eigen::Vector3f front(0, 0, -1), right(1, 0, 0);
  EXPECT_FLOAT_EQ(turned.Radiance(right).x(), env.Radiance(front).x() / 2.0f);
}

TEST(EnvironmentMapTest, SampleAndPdfAgreeAndThePdfIntegratesToOne) {
  const EnvironmentMap env(TestMap(), 1.0f, 0.7, "test");
  // The density integrates to 1 over the sphere (midpoint rule on a fine grid).
  double integral = 0.0;
  const int w = 512, h = 256;
  for (int y = 0; y < h; ++y) {
    const double solid = kTwoPi / w * kPi / h * std::cos(EquirectPixelToLonLat(0, y, w, h).lat);
    for (int x = 0; x < w; ++x) {
      integral += env.Pdf(EquirectPixelToDirection(x, y, w, h).cast<float>()) * solid;
    }
  }
  EXPECT_NEAR(integral, 1.0, 0.01);
  // Sample() returns unit directions with the density Pdf() gives them; and the mean of
  // radiance / pdf over samples estimates the integral of the radiance (4 pi x Mean()).
  double estimate = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const float u1 = (static_cast<float>(i) + 0.5f) / n;
    const float u2 = std::fmod(static_cast<float>(i) * 0.618034f, 1.0f);
    float pdf = 0.0f;
    const Eigen::Vector3f d = env.Sample(u1, u2, &pdf);
    ASSERT_NEAR(d.norm(), 1.0f, 1e-4f);
    ASSERT_GT(pdf, 0.0f);
    ASSERT_NEAR(pdf, env.Pdf(d), 1e-3f * pdf + 1e-6f) << i;
    estimate += env.Radiance(d).x() / pdf;
  }
  estimate /= n;
  EXPECT_NEAR(estimate, 4.0 * kPi * env.Mean().x(), 0.01 * 4.0 * kPi * env.Mean().x());
}

TEST(EnvironmentMapTest, UniformMapHasItsRadianceEverywhere) {
  const EnvironmentMap env(Eigen::Vector3f(0.5f, 1.0f, 2.0f));
  EXPECT_FLOAT_EQ(env.Radiance(Eigen::Vector3f(0, 1, 0)).z(), 2.0f);
  EXPECT_NEAR(env.Mean().y(), 1.0f, 1e-5f);
  EXPECT_NEAR(env.Pdf(Eigen::Vector3f(0.6f, 0.0f, 0.8f)), 1.0 / (4.0 * kPi), 1e-5);
}

TEST(EnvironmentMapTest, BlenderWorldMapsLoad) {
  const auto files = EnvironmentMap::DefaultFiles();
  ASSERT_GE(files.size(), 8u) << "blender-data is missing: run scripts/setup-deps.sh";
  for (const auto& file : files) {
    const EnvironmentMap env = EnvironmentMap::Load(file, 1.0f, 0.0, 256);
    EXPECT_GT(env.Mean().maxCoeff(), 0.0f) << file;
    EXPECT_EQ(env.name(), file.stem().string());
  }
}

TEST(EnvironmentMapTest, BadInputIsAnErrorNamingTheFile) {
  try {
    EnvironmentMap::Load("/nonexistent/sky.exr", 1.0f, 0.0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/sky.exr"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EnvironmentMap(ImageF(10, 10, 3), 1.0f, 0.0, "square"), Error);
  EXPECT_THROW(EnvironmentMap(ImageF(20, 10, 3), -1.0f, 0.0, "negative"), Error);
}

}  // namespace
}  // namespace eyelevel
