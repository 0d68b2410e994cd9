#include "eyelevel/synth/camera_effects.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/threads.h"

namespace eyelevel {
namespace {

// Largest change a pixel may show when it is outside an effect: the sRGB -> linear -> sRGB round
// trip alone.
constexpr float kRoundTripTolerance = 1e-5f;

ImageF Uniform(int w, int h, float r, float g, float b) {
  ImageF image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float* p = image.pixel(x, y);
      p[0] = r;
      p[1] = g;
      p[2] = b;
    }
  }
  return image;
}

// A smooth colour field plus a fine checkerboard, so that any blur or shift changes every pixel.
ImageF Textured(int w, int h) {
  ImageF image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, w, h);
      const float checker = ((x / 2 + y / 2) % 2) ? 0.15f : 0.0f;
      for (int c = 0; c < 3; ++c) {
        image.at(x, y, c) = static_cast<float>(0.4 + 0.2 * d[c] + checker + 0.05 * c);
      }
    }
  }
  return image;
}

// A smooth image with nothing a JPEG encoder finds hard.
ImageF Smooth(int w, int h) {
  ImageF image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, w, h);
      for (int c = 0; c < 3; ++c) {
        image.at(x, y, c) = static_cast<float>(0.5 + 0.3 * d[c] + 0.1 * d.x() * d.y());
      }
    }
  }
  return image;
}

// Signed angle of pixel (x, y) from the seam's great circle (z = 0), degrees, + on lens B's side.
double SeamAngleDeg(int x, int y, int w, int h) {
  return RadToDeg(std::asin(EquirectPixelToDirection(x, y, w, h).z()));
}

// Angle of row y from straight down, degrees.
double NadirAngleDeg(int y, int h) { return 180.0 * (1.0 - (y + 0.5) / h); }

float MaxDifference(const ImageF& a, const ImageF& b, int x, int y) {
  float m = 0.0f;
  for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(a.at(x, y, c) - b.at(x, y, c)));
  return m;
}

CameraEffects Strong() {
  CameraEffects e;
  e.shot_noise = 0.004f;
  e.read_noise = 0.003f;
  e.vignetting = 0.5f;
  e.aberration = 0.006f;
  e.seam_width_deg = 8.0f;
  e.seam_blur_px = 2.5f;
  e.seam_shift_x_px = 1.5f;
  e.seam_shift_y_px = -1.0f;
  e.seam_gain = 1.05f;
  e.tripod_mode = 1;
  e.tripod_radius_deg = 20.0f;
  e.tripod_grey = 0.05f;
  e.jpeg_quality = 70;
  e.seed = 1234;
  return e;
}

void ExpectSameEffects(const CameraEffects& a, const CameraEffects& b) {
  EXPECT_EQ(a.shot_noise, b.shot_noise);
  EXPECT_EQ(a.read_noise, b.read_noise);
  EXPECT_EQ(a.vignetting, b.vignetting);
  EXPECT_EQ(a.aberration, b.aberration);
  EXPECT_EQ(a.seam_width_deg, b.seam_width_deg);
  EXPECT_EQ(a.seam_blur_px, b.seam_blur_px);
  EXPECT_EQ(a.seam_shift_x_px, b.seam_shift_x_px);
  EXPECT_EQ(a.seam_shift_y_px, b.seam_shift_y_px);
  EXPECT_EQ(a.seam_gain, b.seam_gain);
  EXPECT_EQ(a.tripod_mode, b.tripod_mode);
  EXPECT_EQ(a.tripod_radius_deg, b.tripod_radius_deg);
  EXPECT_EQ(a.tripod_grey, b.tripod_grey);
  EXPECT_EQ(a.jpeg_quality, b.jpeg_quality);
  EXPECT_EQ(a.seed, b.seed);
}

TEST(CameraEffectsTest, NoEffectIsTheIdentity) {
  const ImageF in = Textured(128, 64);
  CameraEffects e;
  ImageF out = ApplyCameraEffects(in, e);
  ASSERT_TRUE(out.SameShape(in));
  EXPECT_TRUE(out.values() == in.values());
  // A tripod mode without a radius, or a radius without a mode, is no tripod either.
  e.tripod_mode = 2;
  EXPECT_TRUE(ApplyCameraEffects(in, e).values() == in.values());
  e.tripod_mode = 0;
  e.tripod_radius_deg = 15.0f;
  EXPECT_TRUE(ApplyCameraEffects(in, e).values() == in.values());
}

TEST(CameraEffectsTest, SameParametersGiveTheSameBytes) {
  const ImageF in = Textured(256, 128);
  CameraEffects e = Strong();
  const ImageF a = ApplyCameraEffects(in, e);
  const ImageF b = ApplyCameraEffects(in, e);
  EXPECT_TRUE(a.values() == b.values());
  // Whatever the thread count.
  SetNumThreads(1);
  const ImageF single = ApplyCameraEffects(in, e);
  SetNumThreads(0);
  EXPECT_TRUE(single.values() == a.values());
  // Another noise seed is another image.
  e.seed = 1235;
  EXPECT_FALSE(ApplyCameraEffects(in, e).values() == a.values());
}

TEST(CameraEffectsTest, InputIsLeftUntouched) {
  const ImageF in = Textured(256, 128);
  const ImageF copy = in;
  const ImageF out = ApplyCameraEffects(in, Strong());
  EXPECT_TRUE(in.values() == copy.values());
  EXPECT_FALSE(out.values() == in.values());
}

TEST(CameraEffectsTest, VignettingFollowsTheAnalyticFactor) {
  const int w = 256, h = 128;
  const ImageF in = Uniform(w, h, 0.6f, 0.6f, 0.6f);
  CameraEffects e;
  e.vignetting = 0.4f;
  const ImageF out = ApplyCameraEffects(in, e);
  const double base = SrgbToLinear(0.6f);
  int bad = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d d = EquirectPixelToDirection(x, y, w, h);
      const double r = std::acos(std::abs(d.z())) / (kPi / 2);
      const double expected = 1.0 - 0.4 * r * r * r * r;
      for (int c = 0; c < 3; ++c) {
        const double factor = SrgbToLinear(out.at(x, y, c)) / base;
        if (std::abs(factor - expected) > 1e-4 && bad++ < 5) {
          ADD_FAILURE() << "pixel (" << x << ", " << y << ") channel " << c << ": factor " << factor
                        << ", expected " << expected;
        }
      }
    }
  }
  EXPECT_EQ(bad, 0);
  // On the equator: darkest at longitudes +-90 deg (the seam), untouched at the lens centres.
  const int y = h / 2;
  const double centre_a = SrgbToLinear(out.at(w / 2, y, 1)) / base;  // Longitude ~0.
  const double centre_b = SrgbToLinear(out.at(0, y, 1)) / base;      // Longitude ~-180.
  const double seam_right = SrgbToLinear(out.at(3 * w / 4, y, 1)) / base;
  const double seam_left = SrgbToLinear(out.at(w / 4, y, 1)) / base;
  EXPECT_GT(centre_a, 0.999);
  EXPECT_GT(centre_b, 0.999);
  // 1 - 0.4 at exactly 90 deg; these pixel centres lie within a degree of it.
  EXPECT_NEAR(seam_right, 0.6, 0.02);
  EXPECT_NEAR(seam_left, 0.6, 0.02);
}

TEST(CameraEffectsTest, AberrationKeepsAUniformImage) {
  const ImageF in = Uniform(256, 128, 0.3f, 0.5f, 0.7f);
  CameraEffects e;
  e.aberration = 0.006f;
  const ImageF out = ApplyCameraEffects(in, e);
  float worst = 0.0f;
  for (int y = 0; y < in.height(); ++y) {
    for (int x = 0; x < in.width(); ++x) worst = std::max(worst, MaxDifference(in, out, x, y));
  }
  EXPECT_LT(worst, kRoundTripTolerance);
}

TEST(CameraEffectsTest, AberrationMovesRedInwardAndBlueOutward) {
  // White within 45 deg of either lens axis along the equator, black in between.
  const int w = 512, h = 256;
  ImageF in(w, h, 3, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double lon = std::abs(EquirectPixelToLonLat(x, y, w, h).lon);
      if (lon < DegToRad(45.0) || lon > DegToRad(135.0)) {
        for (int c = 0; c < 3; ++c) in.at(x, y, c) = 1.0f;
      }
    }
  }
  CameraEffects e;
  e.aberration = 0.02f;
  const ImageF out = ApplyCameraEffects(in, e);
  // An edge's position is the white mass along the equator row between the lens axis and the
  // seam: bilinear sampling moves it by exactly the sampled displacement. Red is sampled at
  // 45 deg * (1 + a) from the axis, so its edge appears at 45 / (1 + a) deg; blue the other way.
  const double px_per_deg = w / 360.0;
  const double red_shift = (45.0 / 1.02 - 45.0) * px_per_deg;
  const double blue_shift = (45.0 / 0.98 - 45.0) * px_per_deg;
  const int y = h / 2;
  struct Span {
    const char* name;
    int begin, end;
  };
  for (const Span& span :
       {Span{"lens A, right", w / 2, 3 * w / 4}, Span{"lens B, right", 3 * w / 4, w},
        Span{"lens B, left", 0, w / 4}, Span{"lens A, left", w / 4, w / 2}}) {
    SCOPED_TRACE(span.name);
    double mass[3] = {0, 0, 0};
    for (int x = span.begin; x < span.end; ++x) {
      for (int c = 0; c < 3; ++c) mass[c] += SrgbToLinear(out.at(x, y, c));
    }
    EXPECT_NEAR(mass[0] - mass[1], red_shift, 0.25 * std::abs(red_shift));
    EXPECT_NEAR(mass[2] - mass[1], blue_shift, 0.25 * std::abs(blue_shift));
    EXPECT_LT(mass[0] - mass[1], -1.0);
    EXPECT_GT(mass[2] - mass[1], 1.0);
  }
}

TEST(CameraEffectsTest, NoiseHasTheExpectedStandardDeviationAndZeroMean) {
  const int w = 512, h = 256;
  const ImageF in = Uniform(w, h, 0.5f, 0.5f, 0.5f);
  CameraEffects e;
  e.shot_noise = 0.003f;
  e.read_noise = 0.002f;
  e.seed = 99;
  const ImageF out = ApplyCameraEffects(in, e);
  const double level = SrgbToLinear(0.5f);
  const double sigma = std::sqrt(0.003 * level + 0.002 * 0.002);
  const double n = static_cast<double>(w) * h;
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0}, cross = 0.0, neighbour = 0.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double v[3];
      for (int c = 0; c < 3; ++c) {
        v[c] = SrgbToLinear(out.at(x, y, c)) - level;
        sum[c] += v[c];
        sum2[c] += v[c] * v[c];
      }
      cross += v[0] * v[1];
      neighbour += v[1] * (SrgbToLinear(out.at((x + 1) % w, y, 1)) - level);
    }
  }
  for (int c = 0; c < 3; ++c) {
    const double mean = sum[c] / n;
    const double sd = std::sqrt(sum2[c] / n - mean * mean);
    EXPECT_NEAR(mean, 0.0, 4.0 * sigma / std::sqrt(n)) << "channel " << c;
    EXPECT_NEAR(sd / sigma, 1.0, 0.1) << "channel " << c << ": sd " << sd << " vs " << sigma;
  }
  // Mostly luma: the channels are correlated, but not identical; neighbours are independent.
  const double channel_correlation = cross / n / (sigma * sigma);
  EXPECT_GT(channel_correlation, 0.5);
  EXPECT_LT(channel_correlation, 0.95);
  EXPECT_LT(std::abs(neighbour / n / (sigma * sigma)), 0.05);
}

TEST(CameraEffectsTest, SeamBlurChangesOnlyTheBand) {
  const int w = 256, h = 128;
  const ImageF in = Textured(w, h);
  CameraEffects e;
  e.seam_width_deg = 8.0f;
  e.seam_blur_px = 2.0f;
  const ImageF out = ApplyCameraEffects(in, e);
  int outside_changed = 0, core = 0, core_changed = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double angle = std::abs(SeamAngleDeg(x, y, w, h));
      const float diff = MaxDifference(in, out, x, y);
      if (angle > 4.0 && diff > kRoundTripTolerance && outside_changed++ < 5) {
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") " << angle
                      << " deg from the seam changed by " << diff;
      }
      if (angle < 2.0) {
        ++core;
        core_changed += diff > 0.01f;
      }
    }
  }
  EXPECT_EQ(outside_changed, 0);
  ASSERT_GT(core, 0);
  EXPECT_GT(core_changed, core * 3 / 4);
}

TEST(CameraEffectsTest, SeamShiftMovesOnlyLensBNearTheSeam) {
  const int w = 256, h = 128;
  const ImageF in = Textured(w, h);
  CameraEffects e;
  e.seam_shift_x_px = 2.0f;
  e.seam_shift_y_px = 1.0f;
  const ImageF out = ApplyCameraEffects(in, e);
  int outside_changed = 0, near = 0, near_changed = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double angle = SeamAngleDeg(x, y, w, h);
      const float diff = MaxDifference(in, out, x, y);
      if ((angle <= 0.0 || angle >= 20.0) && diff > kRoundTripTolerance && outside_changed++ < 5) {
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") at " << angle
                      << " deg from the seam changed by " << diff;
      }
      if (angle > 0.0 && angle < 5.0 && std::abs(NadirAngleDeg(y, h) - 90.0) < 60.0) {
        ++near;
        near_changed += diff > 0.01f;
      }
    }
  }
  EXPECT_EQ(outside_changed, 0);
  ASSERT_GT(near, 0);
  EXPECT_GT(near_changed, near * 3 / 4);
}

TEST(CameraEffectsTest, SeamGainScalesLensBInLinearLight) {
  const int w = 256, h = 128;
  const ImageF in = Uniform(w, h, 0.5f, 0.5f, 0.5f);
  CameraEffects e;
  e.seam_width_deg = 4.0f;
  e.seam_gain = 1.05f;
  const ImageF out = ApplyCameraEffects(in, e);
  const double base = SrgbToLinear(0.5f);
  int bad = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double angle = SeamAngleDeg(x, y, w, h);
      const double factor = SrgbToLinear(out.at(x, y, 0)) / base;
      const bool ok = angle < -2.0  ? std::abs(factor - 1.0) < 1e-4
                      : angle > 2.0 ? std::abs(factor - 1.05) < 1e-4
                                    : factor > 1.0 - 1e-4 && factor < 1.05 + 1e-4;
      if (!ok && bad++ < 5) {
        ADD_FAILURE() << "pixel (" << x << ", " << y << ") at " << angle << " deg: factor "
                      << factor;
      }
    }
  }
  EXPECT_EQ(bad, 0);
}

TEST(CameraEffectsTest, TripodChangesOnlyTheNadirDisc) {
  const int w = 256, h = 128;
  const ImageF in = Textured(w, h);
  for (int mode : {1, 2}) {
    SCOPED_TRACE("tripod mode " + std::to_string(mode));
    CameraEffects e;
    e.tripod_mode = mode;
    e.tripod_radius_deg = 15.0f;
    e.tripod_grey = 0.05f;
    const ImageF out = ApplyCameraEffects(in, e);
    int outside_changed = 0;
    double ring_row_mean = 0.0;
    int ring_row = 0;
    for (int y = 0; y < h; ++y) {
      const double alpha = NadirAngleDeg(y, h);
      if (std::abs(alpha - 10.5) < std::abs(NadirAngleDeg(ring_row, h) - 10.5)) ring_row = y;
      for (int x = 0; x < w; ++x) {
        const float diff = MaxDifference(in, out, x, y);
        if (alpha >= 15.0 && diff > kRoundTripTolerance && outside_changed++ < 5) {
          ADD_FAILURE() << "pixel (" << x << ", " << y << ") " << alpha
                        << " deg from the nadir changed by " << diff;
        }
        if (alpha < 5.0) {
          // Well inside: the blob's shade (grey at the centre, slightly lighter outward) or the
          // patch's flat grey.
          const double expected = mode == 1 ? 0.05 * (0.85 + 0.3 * alpha / 15.0) : 0.05;
          for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(SrgbToLinear(out.at(x, y, c)), expected, 1e-3)
                << "pixel (" << x << ", " << y << ")";
          }
        }
      }
    }
    EXPECT_EQ(outside_changed, 0);
    for (int x = 0; x < w; ++x) ring_row_mean += SrgbToLinear(out.at(x, ring_row, 1)) / w;
    if (mode == 2) {
      EXPECT_GT(ring_row_mean, 0.15) << "the logo's ring at 70% of the radius";
    } else {
      EXPECT_LT(ring_row_mean, 0.1) << "the blob has no ring";
    }
  }
}

TEST(CameraEffectsTest, JpegChangesTheImageButKeepsItClose) {
  const ImageF in = Smooth(256, 128);
  auto psnr = [&](int quality) {
    CameraEffects e;
    e.jpeg_quality = quality;
    const ImageF out = ApplyCameraEffects(in, e);
    EXPECT_TRUE(out.SameShape(in));
    double mse = 0.0;
    for (size_t i = 0; i < in.values().size(); ++i) {
      const double d = out.values()[i] - in.values()[i];
      mse += d * d;
    }
    mse /= static_cast<double>(in.values().size());
    return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
  };
  const double high = psnr(90);
  const double low = psnr(10);
  EXPECT_TRUE(std::isfinite(high)) << "JPEG left the image unchanged";
  EXPECT_GT(high, 30.0);
  EXPECT_LT(low, high);
}

TEST(CameraEffectsTest, RandomEffectsAreDeterministicAndVaried) {
  Rng a(5), b(5);
  for (int i = 0; i < 20; ++i) {
    const CameraEffects ea = RandomCameraEffects(a), eb = RandomCameraEffects(b);
    ExpectSameEffects(ea, eb);
    EXPECT_EQ(ea.Describe(), eb.Describe());
  }
  Rng rng(11);
  int noise = 0, vignette = 0, aberration = 0, seam = 0, blob = 0, patch = 0, jpeg = 0;
  const ImageF tiny = Textured(16, 8);
  for (int i = 0; i < 200; ++i) {
    const CameraEffects e = RandomCameraEffects(rng);
    noise += e.shot_noise > 0.0f;
    vignette += e.vignetting > 0.0f;
    aberration += e.aberration > 0.0f;
    seam += e.seam_width_deg > 0.0f;
    blob += e.tripod_mode == 1;
    patch += e.tripod_mode == 2;
    jpeg += e.jpeg_quality > 0;
    EXPECT_LE(e.shot_noise, 0.004f);
    EXPECT_LE(e.read_noise, 0.004f);
    EXPECT_LE(e.vignetting, 0.5f);
    EXPECT_LE(e.aberration, 0.006f);
    EXPECT_LE(e.seam_width_deg, 8.0f);
    EXPECT_LE(e.seam_blur_px, 3.0f);
    EXPECT_LE(std::abs(e.seam_shift_x_px), 2.0f);
    EXPECT_LE(std::abs(e.seam_shift_y_px), 2.0f);
    EXPECT_NEAR(e.seam_gain, 1.0f, 0.05f);
    if (e.tripod_mode != 0) {
      EXPECT_GE(e.tripod_radius_deg, 8.0f);
      EXPECT_LE(e.tripod_radius_deg, 25.0f);
    }
    if (e.jpeg_quality != 0) {
      EXPECT_GE(e.jpeg_quality, 55);
      EXPECT_LE(e.jpeg_quality, 95);
    }
    EXPECT_NO_THROW(ApplyCameraEffects(tiny, e)) << e.Describe();
  }
  for (int count : {noise, vignette, aberration, seam, blob, patch, jpeg}) {
    EXPECT_GT(count, 0);
    EXPECT_LT(count, 200);
  }
}

TEST(CameraEffectsTest, BadInputsThrow) {
  const ImageF good = Uniform(32, 16, 0.5f, 0.5f, 0.5f);
  EXPECT_THROW(ApplyCameraEffects(Uniform(30, 16, 0.5f, 0.5f, 0.5f), {}), Error);
  EXPECT_THROW(ApplyCameraEffects(ImageF(32, 16, 1), {}), Error);
  EXPECT_THROW(ApplyCameraEffects(ImageF(32, 16, 4), {}), Error);
  EXPECT_THROW(ApplyCameraEffects(ImageF(), {}), Error);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  auto expect_bad = [&](auto&& change, const char* what) {
    CameraEffects e;
    change(e);
    EXPECT_THROW(ApplyCameraEffects(good, e), Error) << what;
  };
  expect_bad([](CameraEffects& e) { e.shot_noise = -0.001f; }, "negative shot noise");
  expect_bad([&](CameraEffects& e) { e.read_noise = nan; }, "NaN read noise");
  expect_bad([](CameraEffects& e) { e.vignetting = -0.1f; }, "negative vignetting");
  expect_bad([&](CameraEffects& e) { e.aberration = nan; }, "NaN aberration");
  expect_bad([](CameraEffects& e) { e.seam_width_deg = -1.0f; }, "negative seam width");
  expect_bad([&](CameraEffects& e) { e.seam_blur_px = inf; }, "infinite blur");
  expect_bad([&](CameraEffects& e) { e.seam_shift_x_px = nan; }, "NaN shift");
  expect_bad([](CameraEffects& e) { e.seam_gain = 0.0f; }, "zero gain");
  expect_bad([&](CameraEffects& e) { e.seam_gain = nan; }, "NaN gain");
  expect_bad([](CameraEffects& e) { e.tripod_mode = 3; }, "tripod mode 3");
  expect_bad([](CameraEffects& e) { e.tripod_mode = -1; }, "tripod mode -1");
  expect_bad([](CameraEffects& e) { e.tripod_radius_deg = -5.0f; }, "negative tripod radius");
  expect_bad([&](CameraEffects& e) { e.tripod_grey = nan; }, "NaN tripod grey");
  expect_bad([](CameraEffects& e) { e.jpeg_quality = -1; }, "JPEG quality -1");
  expect_bad([](CameraEffects& e) { e.jpeg_quality = 101; }, "JPEG quality 101");
  // The boundaries are accepted.
  CameraEffects e;
  e.jpeg_quality = 1;
  EXPECT_NO_THROW(ApplyCameraEffects(good, e));
  e.jpeg_quality = 100;
  EXPECT_NO_THROW(ApplyCameraEffects(good, e));
}

TEST(CameraEffectsTest, DescribeNamesTheEffectsPresent) {
  CameraEffects e;
  EXPECT_EQ(e.Describe(), "none");
  e.jpeg_quality = 80;
  EXPECT_EQ(e.Describe(), "jpeg 80");
  e.vignetting = 0.3f;
  e.tripod_mode = 2;
  e.tripod_radius_deg = 12.0f;
  const std::string text = e.Describe();
  EXPECT_NE(text.find("vignette 0.3"), std::string::npos) << text;
  EXPECT_NE(text.find("tripod patch 12deg"), std::string::npos) << text;
  EXPECT_EQ(text.find("noise"), std::string::npos) << text;
  EXPECT_EQ(text.find('\n'), std::string::npos) << text;
}

}  // namespace
}  // namespace eyelevel
