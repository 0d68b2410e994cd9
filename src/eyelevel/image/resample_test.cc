#include "eyelevel/image/resample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "eyelevel/geometry/sphere.h"

namespace eyelevel {
namespace {

// A smooth function on the sphere (no seam or pole singularity): linear in the direction plus
// a low-order product term, so bilinear resampling errors are small and measurable.
float SphereFunction(const Eigen::Vector3d& d, int channel) {
  return static_cast<float>(0.5 + 0.3 * d[channel % 3] + 0.15 * d.x() * d.y() + 0.05 * channel);
}

ImageF SmoothPanorama(int w, int h, int channels = 3) {
  ImageF image(w, h, channels);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, w, h);
      for (int c = 0; c < channels; ++c) image.at(x, y, c) = SphereFunction(d, c);
    }
  }
  return image;
}

double MaxAbsDifference(const ImageF& a, const ImageF& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.values().size(); ++i) {
    m = std::max(m, static_cast<double>(std::abs(a.values()[i] - b.values()[i])));
  }
  return m;
}

TEST(ResampleTest, BilinearIsExactAtPixelCentresAndWrapsColumns) {
  const ImageF image = SmoothPanorama(64, 32);
  float v[3];
  SampleEquirectBilinear(image, 5, 7, v);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(v[c], image.at(5, 7, c));
  // Halfway between the last and the first column is the mean of the two.
  SampleEquirectBilinear(image, 63.5, 10, v);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(v[c], 0.5f * (image.at(63, 10, c) + image.at(0, 10, c)), 1e-6);
  }
  SampleEquirectBilinear(image, -0.5, 10, v);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(v[c], 0.5f * (image.at(63, 10, c) + image.at(0, 10, c)), 1e-6);
  }
}

TEST(ResampleTest, BilinearContinuesOverThePole) {
  // Half a row above row 0 lies the pole; the sample blends row 0 with row 0 half a turn away.
  const ImageF image = SmoothPanorama(64, 32);
  float v[3];
  SampleEquirectBilinear(image, 3, -0.5, v);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(v[c], 0.5f * (image.at(3, 0, c) + image.at(35, 0, c)), 1e-6);
  }
  SampleEquirectBilinear(image, 3, 31.5, v);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(v[c], 0.5f * (image.at(3, 31, c) + image.at(35, 31, c)), 1e-6);
  }
}

TEST(ResampleTest, EquirectToCubemapToEquirectRoundTrip) {
  const int w = 256, h = 128;
  const ImageF pano = SmoothPanorama(w, h);
  const ImageF cube = EquirectToCubemap(pano, 96);
  ASSERT_EQ(cube.width(), 3 * 96);
  ASSERT_EQ(cube.height(), 2 * 96);
  const ImageF back = CubemapToEquirect(cube, w, h);
  // Every pixel, seam and poles included, returns close to where it started.
  EXPECT_LT(MaxAbsDifference(back, pano), 0.01);
}

TEST(ResampleTest, CubemapFacesSeeTheRightDirections) {
  // Each face centre pixel of the cubemap equals the function at that face's axis.
  const ImageF pano = SmoothPanorama(512, 256);
  const int n = 64;
  const ImageF cube = EquirectToCubemap(pano, n);
  for (CubeFace face : kCubeFaces) {
    const Eigen::Vector3d d =
        CubeFacePixelToDirection(face, n / 2 - 0.5, n / 2 - 0.5, n);  // Exact face centre.
    const double cx = C3x2Column(face) * n + n / 2 - 0.5, cy = C3x2Row(face) * n + n / 2 - 0.5;
    // The four pixels around the face centre average to the centre value.
    for (int c = 0; c < 3; ++c) {
      const double avg =
          0.25 * (cube.at(static_cast<int>(cx - 0.5), static_cast<int>(cy - 0.5), c) +
                  cube.at(static_cast<int>(cx + 0.5), static_cast<int>(cy - 0.5), c) +
                  cube.at(static_cast<int>(cx - 0.5), static_cast<int>(cy + 0.5), c) +
                  cube.at(static_cast<int>(cx + 0.5), static_cast<int>(cy + 0.5), c));
      EXPECT_NEAR(avg, SphereFunction(d, c), 0.01) << "face " << CubeFaceName(face);
    }
  }
}

TEST(ResampleTest, OneFaceIsItsSquareOfTheC3x2Layout) {
  const ImageF pano = SmoothPanorama(128, 64);
  const int n = 24;
  const ImageF cube = EquirectToCubemap(pano, n);
  for (CubeFace face : kCubeFaces) {
    const ImageF one = EquirectToCubemap(pano, n, face);
    ASSERT_EQ(one.width(), n);
    ASSERT_EQ(one.height(), n);
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        for (int c = 0; c < 3; ++c) {
          ASSERT_EQ(one.at(x, y, c), cube.at(C3x2Column(face) * n + x, C3x2Row(face) * n + y, c))
              << CubeFaceName(face) << " " << x << "," << y;
        }
      }
    }
  }
}

TEST(ResampleTest, CubemapDepthAndLabelsInventNoValues) {
  // A near box (1 m) against a far wall (5 m) and a sky pixel: every cube depth is one of them,
  // and labels keep their values; smooth depth still interpolates.
  DepthMap depth(64, 32, 1, 5.0f);
  ImageU8 labels(64, 32, 1, 3);
  for (int y = 10; y < 20; ++y) {
    for (int x = 20; x < 30; ++x) {
      depth.at(x, y) = 1.0f;
      labels.at(x, y) = 7;
    }
  }
  depth.at(40, 16) = std::numeric_limits<float>::infinity();
  const DepthMap cube = EquirectDepthToCubemap(depth, 40);
  ASSERT_EQ(cube.width(), 120);
  ASSERT_EQ(cube.height(), 80);
  int near = 0;
  for (float d : cube.values()) {
    EXPECT_TRUE(d == 1.0f || d == 5.0f || std::isinf(d)) << d;
    near += d == 1.0f;
  }
  EXPECT_GT(near, 0);
  const ImageU8 cube_labels = EquirectLabelsToCubemap(labels, 40, CubeFace::kLeft);
  ASSERT_EQ(cube_labels.width(), 40);
  for (uint8_t v : cube_labels.values()) EXPECT_TRUE(v == 3 || v == 7) << int(v);
  DepthMap ramp(64, 32, 1);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) ramp.at(x, y) = 2.0f + 0.001f * y;
  }
  const DepthMap front = EquirectDepthToCubemap(ramp, 16, CubeFace::kFront);
  // The front face's centre column runs down the meridian, so its depths follow the ramp.
  float previous = 0.0f;
  for (int y = 0; y < 16; ++y) {
    EXPECT_GT(front.at(8, y), previous);
    previous = front.at(8, y);
  }
}

TEST(ResampleTest, PerspectiveViewSamplesTheSphere) {
  const ImageF pano = SmoothPanorama(512, 256);
  for (const auto& [yaw, pitch] : {std::pair{0.0, 0.0}, std::pair{90.0, 30.0},
                                   std::pair{-170.0, -60.0}, std::pair{45.0, 89.0}}) {
    PerspectiveCamera camera;
    camera.yaw_deg = yaw;
    camera.pitch_deg = pitch;
    camera.hfov_deg = 100;
    camera.width = 64;
    camera.height = 48;
    const ImageF view = EquirectToPerspective(pano, camera);
    double err = 0.0;
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const Eigen::Vector3d d = camera.PixelToDirection(x, y);
        for (int c = 0; c < 3; ++c) {
          err =
              std::max(err, static_cast<double>(std::abs(view.at(x, y, c) - SphereFunction(d, c))));
        }
      }
    }
    EXPECT_LT(err, 0.01) << "yaw " << yaw << " pitch " << pitch;
  }
}

TEST(ResampleTest, ResizeEquirectDownAndUp) {
  const ImageF big = SmoothPanorama(512, 256);
  const ImageF small = ResizeEquirect(big, 128, 64);
  EXPECT_LT(MaxAbsDifference(small, SmoothPanorama(128, 64)), 0.01);
  const ImageF up = ResizeEquirect(small, 512, 256);
  EXPECT_LT(MaxAbsDifference(up, big), 0.02);
}

TEST(ResampleTest, ResizeDepthKeepsDiscontinuitiesSharp) {
  // A near object (1 m) against a far wall (5 m): no output pixel may take an in-between depth.
  DepthMap depth(64, 32, 1, 5.0f);
  for (int y = 10; y < 20; ++y) {
    for (int x = 20; x < 30; ++x) depth.at(x, y) = 1.0f;
  }
  depth.at(0, 0) = std::numeric_limits<float>::quiet_NaN();
  const DepthMap up = ResizeDepth(depth, 256, 128);
  for (float d : up.values()) {
    if (std::isnan(d)) continue;
    EXPECT_TRUE(d == 1.0f || d == 5.0f) << d;
  }
  EXPECT_TRUE(std::isnan(up.at(0, 0)));
  // Smooth regions interpolate: a linear ramp stays a ramp.
  DepthMap ramp(64, 32, 1);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) ramp.at(x, y) = 2.0f + 0.001f * y;
  }
  const DepthMap ramp_up = ResizeDepth(ramp, 128, 64);
  EXPECT_NEAR(ramp_up.at(10, 21), 2.0f + 0.001f * ((21 + 0.5) * 0.5 - 0.5), 1e-6);
}

TEST(ResampleTest, ResizeNearestKeepsLabelValues) {
  ImageU8 labels(4, 2, 1);
  for (int x = 0; x < 4; ++x) {
    labels.at(x, 0) = static_cast<uint8_t>(x);
    labels.at(x, 1) = static_cast<uint8_t>(10 + x);
  }
  const ImageU8 up = ResizeNearest(labels, 8, 4);
  EXPECT_EQ(up.at(0, 0), 0);
  EXPECT_EQ(up.at(7, 0), 3);
  EXPECT_EQ(up.at(2, 3), 11);
}

}  // namespace
}  // namespace eyelevel
