#include "eyelevel/geometry/perspective.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/limits.h"

namespace eyelevel {
namespace {

using ::testing::HasSubstr;
using V = Eigen::Vector3d;

PerspectiveCamera Camera(double yaw_deg, double pitch_deg, double hfov_deg, int width, int height) {
  PerspectiveCamera camera;
  camera.yaw_deg = yaw_deg;
  camera.pitch_deg = pitch_deg;
  camera.hfov_deg = hfov_deg;
  camera.width = width;
  camera.height = height;
  return camera;
}

// Direction through the image centre (between pixels for even sizes).
V CentreDirection(const PerspectiveCamera& camera) {
  return camera.PixelToDirection(camera.width / 2.0 - 0.5, camera.height / 2.0 - 0.5);
}

void ExpectDirectionNear(const V& actual, const V& expected, double tolerance) {
  EXPECT_LT((actual - expected).norm(), tolerance)
      << "actual (" << actual.transpose() << ") expected (" << expected.transpose() << ")";
}

double AngleBetween(const V& a, const V& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

std::string ErrorMessage(const std::string& text) {
  try {
    PerspectiveCamera::Parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no Error thrown)";
}

TEST(PerspectiveTest, DefaultViewLooksForward) {
  const PerspectiveCamera camera;
  ExpectDirectionNear(CentreDirection(camera), V(0, 0, -1), 1e-15);
  // Odd sizes have a centre pixel.
  ExpectDirectionNear(Camera(0, 0, 60, 101, 51).PixelToDirection(50, 25), V(0, 0, -1), 1e-15);
}

TEST(PerspectiveTest, PositiveYawTurnsRight) {
  ExpectDirectionNear(CentreDirection(Camera(90, 0, 90, 640, 480)), V(1, 0, 0), 1e-15);
  ExpectDirectionNear(CentreDirection(Camera(-90, 0, 90, 640, 480)), V(-1, 0, 0), 1e-15);
  ExpectDirectionNear(CentreDirection(Camera(180, 0, 90, 640, 480)), V(0, 0, 1), 1e-15);
  const double s = std::sin(DegToRad(30)), c = std::cos(DegToRad(30));
  ExpectDirectionNear(CentreDirection(Camera(30, 0, 90, 640, 480)), V(s, 0, -c), 1e-15);
  // A yaw = 90 view looks where the equirect's x = 3W/4 looks.
  const PixelCoord p =
      DirectionToEquirectPixel(CentreDirection(Camera(90, 0, 90, 64, 48)), 400, 200);
  EXPECT_NEAR(p.x, 300 - 0.5, 1e-9);
  EXPECT_NEAR(p.y, 100 - 0.5, 1e-9);
}

TEST(PerspectiveTest, PositivePitchLooksUp) {
  const double s = std::sin(DegToRad(30)), c = std::cos(DegToRad(30));
  ExpectDirectionNear(CentreDirection(Camera(0, 30, 90, 640, 480)), V(0, s, -c), 1e-15);
  ExpectDirectionNear(CentreDirection(Camera(0, -30, 90, 640, 480)), V(0, -s, -c), 1e-15);
  ExpectDirectionNear(CentreDirection(Camera(0, 90, 90, 640, 480)), V(0, 1, 0), 1e-15);
  // Pitch is applied after yaw: yaw 90 then pitch 30 looks right and up.
  ExpectDirectionNear(CentreDirection(Camera(90, 30, 90, 640, 480)), V(c, s, 0), 1e-15);
}

TEST(PerspectiveTest, ImageAxesAreRightAndUp) {
  // Columns increase to the right (+X for the default view), rows increase downward.
  const PerspectiveCamera camera = Camera(0, 0, 90, 100, 80);
  EXPECT_GT(camera.PixelToDirection(99, 40).x(), 0.5);
  EXPECT_LT(camera.PixelToDirection(0, 40).x(), -0.5);
  EXPECT_GT(camera.PixelToDirection(50, 0).y(), 0.3);
  EXPECT_LT(camera.PixelToDirection(50, 79).y(), -0.3);
  // With yaw 90 the image's right is the panorama's +Z (the back).
  EXPECT_GT(Camera(90, 0, 90, 100, 80).PixelToDirection(99, 40).z(), 0.5);
}

TEST(PerspectiveTest, WorldFromCameraIsARotation) {
  const PerspectiveCamera camera = Camera(37, -21, 75, 320, 200);
  const Eigen::Matrix3d r = camera.WorldFromCamera();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
}

TEST(PerspectiveTest, FocalLength) {
  EXPECT_NEAR(Camera(0, 0, 90, 1024, 768).FocalPx(), 512.0, 1e-9);
  EXPECT_NEAR(Camera(0, 0, 60, 1000, 10).FocalPx(), 500.0 / std::tan(DegToRad(30)), 1e-9);
}

TEST(PerspectiveTest, HorizontalFieldOfViewAtTheEdges) {
  for (const double hfov : {10.0, 60.0, 90.0, 120.0, 170.0}) {
    for (const auto& [w, h] : {std::pair{1280, 960}, std::pair{64, 200}, std::pair{7, 3}}) {
      const PerspectiveCamera camera = Camera(25, -15, hfov, w, h);
      const V forward = CentreDirection(camera);
      const double half = DegToRad(hfov / 2);
      const double cy = h / 2.0 - 0.5;
      // The outer edges of the first and last columns are exactly hfov / 2 off axis.
      EXPECT_NEAR(AngleBetween(camera.PixelToDirection(-0.5, cy), forward), half, 1e-12)
          << "hfov " << hfov << " size " << w << "x" << h;
      EXPECT_NEAR(AngleBetween(camera.PixelToDirection(w - 0.5, cy), forward), half, 1e-12)
          << "hfov " << hfov << " size " << w << "x" << h;
      // The edge pixels' centres are inside by at most half a pixel's angle (largest at the
      // image centre: atan(1 / f)).
      const double half_pixel = 0.5 * std::atan(1.0 / camera.FocalPx());
      for (const double x : {0.0, w - 1.0}) {
        const double inside = half - AngleBetween(camera.PixelToDirection(x, cy), forward);
        EXPECT_GT(inside, 0.0) << "hfov " << hfov << " x " << x;
        EXPECT_LE(inside, half_pixel + 1e-12) << "hfov " << hfov << " x " << x;
      }
      // Square pixels: the vertical half-angle at the top edge is atan((H / 2) / f).
      EXPECT_NEAR(AngleBetween(camera.PixelToDirection(w / 2.0 - 0.5, -0.5), forward),
                  std::atan(0.5 * h / camera.FocalPx()), 1e-12);
    }
  }
}

TEST(PerspectiveTest, PixelDirectionPixelRoundTrip) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> yaw(-180, 180), pitch(-90, 90), hfov(5, 175);
  std::uniform_int_distribution<int> size(1, 2000);
  int checked = 0;
  for (int c = 0; c < 200; ++c) {
    const PerspectiveCamera camera = Camera(yaw(rng), pitch(rng), hfov(rng), size(rng), size(rng));
    camera.Check();
    std::uniform_real_distribution<double> ux(-0.5, camera.width - 0.5);
    std::uniform_real_distribution<double> uy(-0.5, camera.height - 0.5);
    for (int i = 0; i < 50; ++i) {
      const double x = ux(rng), y = uy(rng);
      const V d = camera.PixelToDirection(x, y);
      ASSERT_NEAR(d.norm(), 1.0, 1e-14);
      const std::optional<Eigen::Vector2d> p = camera.DirectionToPixel(d);
      ASSERT_TRUE(p.has_value()) << camera.Tag() << " pixel (" << x << ", " << y << ")";
      ASSERT_NEAR(p->x(), x, 1e-8) << camera.Tag() << " " << camera.width << "x" << camera.height
                                   << " pixel (" << x << ", " << y << ") -> " << p->transpose();
      ASSERT_NEAR(p->y(), y, 1e-8) << camera.Tag() << " " << camera.width << "x" << camera.height
                                   << " pixel (" << x << ", " << y << ") -> " << p->transpose();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 10000);
}

TEST(PerspectiveTest, DirectionPixelDirectionRoundTrip) {
  std::mt19937 rng(77);
  std::normal_distribution<double> normal(0.0, 1.0);
  const PerspectiveCamera camera = Camera(-120, 40, 100, 800, 600);
  int in_front = 0;
  for (int i = 0; i < 5000; ++i) {
    const V d = V(normal(rng), normal(rng), normal(rng)).normalized();
    const std::optional<Eigen::Vector2d> p = camera.DirectionToPixel(d);
    const V forward = CentreDirection(camera);
    if (d.dot(forward) <= 0.0) {
      EXPECT_FALSE(p.has_value()) << "behind the camera: (" << d.transpose() << ")";
      continue;
    }
    if (d.dot(forward) < 1e-3) continue;  // Grazing: far outside the image.
    ASSERT_TRUE(p.has_value()) << "(" << d.transpose() << ")";
    const V back = camera.PixelToDirection(p->x(), p->y());
    ASSERT_LT((back - d).norm(), 1e-9)
        << "(" << d.transpose() << ") -> " << p->transpose() << " -> (" << back.transpose() << ")";
    ++in_front;
  }
  EXPECT_GT(in_front, 2000);
  EXPECT_FALSE(camera.DirectionToPixel(-CentreDirection(camera)).has_value());
}

TEST(PerspectiveTest, ParseAcceptsTheDocumentedForm) {
  const PerspectiveCamera camera = PerspectiveCamera::Parse("30,-10,90,1280x960");
  EXPECT_EQ(camera.yaw_deg, 30.0);
  EXPECT_EQ(camera.pitch_deg, -10.0);
  EXPECT_EQ(camera.hfov_deg, 90.0);
  EXPECT_EQ(camera.width, 1280);
  EXPECT_EQ(camera.height, 960);
  EXPECT_EQ(camera.Tag(), "yaw30_pitch-10_hfov90");

  const PerspectiveCamera other = PerspectiveCamera::Parse("-45.5,0,60.25,640X480");
  EXPECT_EQ(other.yaw_deg, -45.5);
  EXPECT_EQ(other.hfov_deg, 60.25);
  EXPECT_EQ(other.width, 640);
  EXPECT_EQ(other.height, 480);
  EXPECT_EQ(other.Tag(), "yaw-45.5_pitch0_hfov60.25");
}

TEST(PerspectiveTest, ParseRejectsBadText) {
  const std::vector<std::string> bad = {
      "",                       // Nothing.
      "30,-10,90",              // Three fields.
      "30,-10,90,1280x960,5",   // Five fields.
      "30,-10,90,1280x960,",    // A trailing empty fifth field.
      ",30,-10,90,1280x960",    // A leading empty field.
      "yaw,-10,90,1280x960",    // Non-numeric yaw.
      "30,ten,90,1280x960",     // Non-numeric pitch.
      "30,-10,9o,1280x960",     // Non-numeric hfov.
      "30,-10,90deg,1280x960",  // Trailing text after a number.
      "30,-10,,1280x960",       // Empty hfov.
      "30,-10,180,1280x960",    // hfov = 180.
      "30,-10,200,1280x960",    // hfov > 180.
      "30,-10,0,1280x960",      // hfov = 0.
      "30,-10,-60,1280x960",    // Negative hfov.
      "30,-10,90,0x0",          // Empty size.
      "30,-10,90,0x960",        // Zero width.
      "30,-10,90,1280x0",       // Zero height.
      "30,-10,90,-5x10",        // Negative width.
      "30,-10,90,1280",         // No height.
      "30,-10,90,1280x",        // Empty height.
      "30,-10,90,1280x960x2",   // Trailing text after the size.
      "30,-10,90,1280*960",     // Wrong separator.
      "30,-10,90,axb",          // Non-numeric size.
      "30,100,90,1280x960",     // Pitch beyond 90.
      "nan,0,90,1280x960",      // Not a finite yaw.
      "inf,0,90,1280x960",      // Not a finite yaw.
      "0,nan,90,1280x960",      // Not a number pitch.
      "0,0,nan,1280x960",       // Not a number hfov.
      "0,0,1e999,1280x960",     // Out of double range.
  };
  for (const std::string& text : bad) {
    EXPECT_THROW(PerspectiveCamera::Parse(text), Error) << "'" << text << "'";
  }
  EXPECT_THAT(ErrorMessage("30,-10,90"), HasSubstr("need 4 fields"));
  EXPECT_THAT(ErrorMessage("30,-10,90,1280x960,"), HasSubstr("need 4 fields"));
  EXPECT_THAT(ErrorMessage("30,-10,9o,1280x960"), HasSubstr("must be numbers"));
  EXPECT_THAT(ErrorMessage("30,-10,180,1280x960"), HasSubstr("hfov"));
  EXPECT_THAT(ErrorMessage("30,-10,90,0x0"), HasSubstr("0x0"));
  // The message names the offending text.
  EXPECT_THAT(ErrorMessage("30,-10,90,axb"), HasSubstr("'30,-10,90,axb'"));
}

TEST(PerspectiveTest, CheckRejectsOutOfRangeFields) {
  EXPECT_NO_THROW(Camera(0, 0, 90, 1, 1).Check());
  EXPECT_NO_THROW(Camera(360, -90, 179.9, 16384, 8192).Check());
  // The pixel limit (--max-pixels) applies to views as to files.
  EXPECT_THROW(Camera(0, 0, 90, 16384, 16384).Check(), Error);
  SetMaxImagePixels(int64_t{16384} * 16384);
  EXPECT_NO_THROW(Camera(0, 0, 90, 16384, 16384).Check());
  SetMaxImagePixels(kDefaultMaxImagePixels);
  EXPECT_THROW(Camera(720, 0, 90, 100, 100).Check(), Error);  // yaw beyond one turn either way
  EXPECT_THROW(Camera(1e308, 0, 90, 100, 100).Check(), Error);
  EXPECT_THROW(Camera(0, 0, 180, 100, 100).Check(), Error);
  EXPECT_THROW(Camera(0, 0, 0, 100, 100).Check(), Error);
  EXPECT_THROW(Camera(0, 0, 90, 0, 100).Check(), Error);
  EXPECT_THROW(Camera(0, 0, 90, 100, -1).Check(), Error);
  EXPECT_THROW(Camera(0, 0, 90, 16385, 100).Check(), Error);
  EXPECT_THROW(Camera(0, -90.5, 90, 100, 100).Check(), Error);
  EXPECT_THROW(Camera(std::nan(""), 0, 90, 100, 100).Check(), Error);
}

}  // namespace
}  // namespace eyelevel
