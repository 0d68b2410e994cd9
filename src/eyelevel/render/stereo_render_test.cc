#include "eyelevel/render/stereo_render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/error.h"

namespace eyelevel {
namespace {

// Pixels per radian of longitude of a W-wide panorama.
double PxPerRad(int width) { return width / (2.0 * kPi); }

TEST(OdsProjectionTest, APointAheadIsSeenAtTheTangentAngleByEachEye) {
  StereoRenderOptions options;  // IPD 64 mm.
  const double d = 2.0, r = 0.032;
  const Eigen::Vector3d ahead(0.0, 0.0, -d);
  const OdsProjection right = ProjectOds(ahead, Eye::kRight, options);
  const OdsProjection left = ProjectOds(ahead, Eye::kLeft, options);
  ASSERT_TRUE(right.valid && left.valid);
  // The right eye sees a near point to the left of where the centre sees it.
  EXPECT_NEAR(right.lon, -std::asin(r / d), 1e-12);
  EXPECT_NEAR(left.lon, std::asin(r / d), 1e-12);
  EXPECT_NEAR(right.lat, 0.0, 1e-12);
  EXPECT_NEAR(right.distance, std::sqrt(d * d - r * r), 1e-12);
  // The ray really passes through the point: origin r * right(lon) plus distance * direction.
  const Eigen::Vector3d dir = LonLatToDirection({right.lon, right.lat});
  const Eigen::Vector3d origin(r * std::cos(right.lon), 0.0, r * std::sin(right.lon));
  EXPECT_LT((origin + right.distance * dir - ahead).norm(), 1e-12);
}

TEST(OdsProjectionTest, RaysPassThroughThePointAtEveryLatitudeWithThePoleMerging) {
  StereoRenderOptions options;
  options.ipd_m = 0.2;
  for (double lat_deg : {-85.0, -70.0, -45.0, 0.0, 30.0, 62.0, 75.0, 89.0}) {
    for (double lon_deg : {-179.0, -60.0, 0.0, 100.0}) {
      const Eigen::Vector3d p = 1.7 * LonLatToDirection({DegToRad(lon_deg), DegToRad(lat_deg)});
      for (const Eye eye : {Eye::kLeft, Eye::kRight}) {
        const OdsProjection o = ProjectOds(p, eye, options);
        ASSERT_TRUE(o.valid) << lat_deg << " " << lon_deg;
        const double r = OdsEyeRadius(options, o.lat) * (eye == Eye::kRight ? 1.0 : -1.0);
        const Eigen::Vector3d origin(r * std::cos(o.lon), 0.0, r * std::sin(o.lon));
        EXPECT_LT((origin + o.distance * LonLatToDirection({o.lon, o.lat}) - p).norm(), 1e-9)
            << lat_deg << " " << lon_deg;
      }
    }
  }
}

TEST(OdsProjectionTest, TheEyeRadiusFadesToZeroTowardThePoles) {
  StereoRenderOptions options;
  EXPECT_DOUBLE_EQ(OdsEyeRadius(options, 0.0), 0.032);
  EXPECT_DOUBLE_EQ(OdsEyeRadius(options, DegToRad(-60.0)), 0.032);
  EXPECT_NEAR(OdsEyeRadius(options, DegToRad(70.0)), 0.016, 1e-12);
  EXPECT_DOUBLE_EQ(OdsEyeRadius(options, DegToRad(80.0)), 0.0);
  EXPECT_DOUBLE_EQ(OdsEyeRadius(options, DegToRad(-90.0)), 0.0);
  // Beyond the merge both eyes see the point where the centre does.
  const Eigen::Vector3d p = 3.0 * LonLatToDirection({0.4, DegToRad(82.0)});
  const OdsProjection l = ProjectOds(p, Eye::kLeft, options),
                      r = ProjectOds(p, Eye::kRight, options);
  EXPECT_NEAR(l.lon, 0.4, 1e-12);
  EXPECT_NEAR(r.lon, 0.4, 1e-12);
}

TEST(OdsProjectionTest, PointsInsideTheViewingCircleHaveNoRay) {
  StereoRenderOptions options;
  EXPECT_FALSE(ProjectOds(Eigen::Vector3d(0.01, 0.0, -0.02), Eye::kRight, options).valid);
}

// A sphere of radius d around the eye, grey with one bright meridian stripe at longitude 0 (a
// three-pixel tent): its centroid along a row locates the stripe to a small fraction of a pixel.
Ldi StripedSphere(int w, int h, double d) {
  ImageF rgb(w, h, 3, 0.1f);
  DepthMap depth(w, h, 1, static_cast<float>(d));
  for (int y = 0; y < h; ++y) {
    for (int dx = -1; dx <= 1; ++dx) {
      float* p = rgb.pixel(w / 2 + dx, y);  // Columns w/2 - 1 .. w/2 + 1.
      const float v = dx == 0 ? 0.9f : 0.5f;
      p[0] = p[1] = p[2] = v;
    }
  }
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, LabelMap());
}

// Longitude (radians) of the stripe's centroid in row y, from pixels brighter than the grey.
double StripeLon(const ImageF& image, int y) {
  double sum = 0.0, moment = 0.0;
  for (int x = 0; x < image.width(); ++x) {
    const double v = image.at(x, y, 0) - 0.1;
    if (v <= 1e-6) continue;
    sum += v;
    moment += v * x;
  }
  EXPECT_GT(sum, 0.0);
  return EquirectPixelToLonLat(moment / sum, y, image.width(), image.height()).lon;
}

TEST(StereoRenderTest, DisparityOfAPointAtDistanceDMatchesTheOdsModelWithinAQuarterPixel) {
  const int w = 1024, h = 512;
  for (double d : {0.6, 2.0, 8.0}) {
    StereoRenderOptions options;
    const StereoRenderResult out = RenderLdiStereo(StripedSphere(w, h, d), options);
    const int equator = h / 2;
    const double expected = std::asin(0.032 / d) * PxPerRad(w);       // Each eye's offset, pixels.
    const double source = EquirectPixelToLonLat(w / 2, 0, w, h).lon;  // The stripe's centre.
    const double left = (StripeLon(out.color[0], equator) - source) * PxPerRad(w);
    const double right = (StripeLon(out.color[1], equator) - source) * PxPerRad(w);
    EXPECT_NEAR(left, expected, 0.25) << "d " << d;
    EXPECT_NEAR(right, -expected, 0.25) << "d " << d;
    EXPECT_NEAR(left - right, 2.0 * expected, 0.25) << "d " << d;
    // Halfway through the merge the radius is half, and so is the offset.
    const int y70 = static_cast<int>(std::lround(h * (0.5 - 70.0 / 180.0) - 0.5));
    const double lat70 = EquirectPixelToLonLat(0, y70, w, h).lat;
    const double r70 = OdsEyeRadius(options, lat70);
    const double rho = d * std::cos(lat70);
    EXPECT_NEAR((StripeLon(out.color[1], y70) - source) * PxPerRad(w),
                -std::asin(r70 / rho) * PxPerRad(w), 0.25)
        << "d " << d;
  }
}

TEST(StereoRenderTest, ThePolesShowTheMonoRenderInBothEyes) {
  const int w = 256, h = 128;
  StereoRenderOptions options;
  options.shift_m = 0.2;
  const Ldi ldi = StripedSphere(w, h, 1.5);
  const StereoRenderResult out = RenderLdiStereo(ldi, options);
  int compared = 0;
  for (int y = 0; y < h; ++y) {
    if (std::abs(RadToDeg(EquirectPixelToLonLat(0, y, w, h).lat)) < 80.0) continue;
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(out.color[0].at(x, y, c), out.mono.color.at(x, y, c));
        ASSERT_EQ(out.color[1].at(x, y, c), out.mono.color.at(x, y, c));
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 0);
  // And the eyes differ where the stripe is, near the equator.
  EXPECT_GT(std::abs(StripeLon(out.color[0], h / 2) - StripeLon(out.color[1], h / 2)), 0.01);
}

// One layer of the analytic room seen from 1.4 m.
Ldi RoomLdi(const AnalyticRoom& room, int w, int h) {
  ImageF rgb;
  DepthMap depth;
  LabelMap labels;
  room.Render(Eigen::Vector3d(0.0, 1.4, 0.0), w, h, &rgb, &depth, &labels);
  return Ldi::FromImage(rgb, ColorEncoding::kSrgb, depth, labels);
}

TEST(StereoRenderTest, WithNoEyeSeparationBothEyesMatchTheMonoRender) {
  // The 2-D image-space rasterizer against the exact per-meridian renderer, shift included.
  const int w = 512, h = 256;
  StereoRenderOptions options;
  options.ipd_m = 0.0;
  options.shift_m = 0.15;
  const StereoRenderResult out = RenderLdiStereo(RoomLdi(AnalyticRoom(), w, h), options);
  EXPECT_GT(Psnr(out.color[0], out.mono.color), 40.0);
  EXPECT_GT(Psnr(out.color[1], out.mono.color), 40.0);
}

// The true ODS panorama of the analytic room for one eye: every pixel's ray traced from its
// place on the viewing circle around the eye centre.
ImageF TraceOds(const AnalyticRoom& room, const Eigen::Vector3d& centre, Eye eye,
                const StereoRenderOptions& options, int w, int h, double ceiling_m) {
  ImageF rgb(w, h, 3);
  const double sign = eye == Eye::kRight ? 1.0 : -1.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const LonLat ll = EquirectPixelToLonLat(x, y, w, h);
      const double r = sign * OdsEyeRadius(options, ll.lat);
      const Eigen::Vector3d origin =
          centre + Eigen::Vector3d(r * std::cos(ll.lon), 0.0, r * std::sin(ll.lon));
      const auto hit = room.Trace(origin, LonLatToDirection(ll));
      EXPECT_TRUE(hit.has_value());
      if (!hit) continue;
      // The room's shading (AnalyticRoom::Render): albedo under a soft overhead light, sRGB.
      const float shade = 0.75f + 0.25f * static_cast<float>(hit->point.y() / ceiling_m);
      const Eigen::Vector3f a = shade * room.Albedo(*hit);
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = LinearToSrgb(std::clamp(a[c], 0.0f, 1.0f));
    }
  }
  return rgb;
}

TEST(StereoRenderTest, EachEyeIsCloserToTheTracedOdsPanoramaThanTheMonoViewIs) {
  // A wide eye separation makes the parallax many pixels, so a wrong sign or eye shows.
  const int w = 512, h = 256;
  AnalyticRoomOptions room_options;
  room_options.samples_per_axis = 1;  // Pixel-centre colours, like the traced truth.
  const AnalyticRoom room(room_options);
  StereoRenderOptions options;
  options.ipd_m = 0.3;
  options.shift_m = 0.1;
  const StereoRenderResult out = RenderLdiStereo(RoomLdi(room, w, h), options);
  for (const Eye eye : {Eye::kLeft, Eye::kRight}) {
    const ImageF truth_srgb =
        TraceOds(room, {0.0, 1.5, 0.0}, eye, options, w, h, room_options.ceiling_m);
    const double stereo = Psnr(out.color[static_cast<int>(eye)], truth_srgb);
    const double mono = Psnr(out.mono.color, truth_srgb);
    const double other = Psnr(out.color[1 - static_cast<int>(eye)], truth_srgb);
    EXPECT_GT(stereo, mono + 2.0) << "eye " << static_cast<int>(eye);
    EXPECT_GT(stereo, other + 2.0) << "eye " << static_cast<int>(eye);
  }
}

TEST(StereoRenderTest, PackedLayoutsPutTheLeftEyeFirst) {
  ImageU8 left(4, 2, 1, 1), right(4, 2, 1, 2);
  const ImageU8 tb = PackStereo(left, right, StereoLayout::kTopBottom);
  ASSERT_EQ(tb.width(), 4);
  ASSERT_EQ(tb.height(), 4);
  EXPECT_EQ(tb.at(3, 1), 1);
  EXPECT_EQ(tb.at(0, 2), 2);
  const ImageU8 sbs = PackStereo(left, right, StereoLayout::kSideBySide);
  ASSERT_EQ(sbs.width(), 8);
  ASSERT_EQ(sbs.height(), 2);
  EXPECT_EQ(sbs.at(3, 1), 1);
  EXPECT_EQ(sbs.at(4, 0), 2);
  EXPECT_EQ(ParseStereoLayout("top-bottom"), StereoLayout::kTopBottom);
  EXPECT_EQ(ParseStereoLayout("side-by-side"), StereoLayout::kSideBySide);
  EXPECT_EQ(ParseStereoLayout("vr-photo"), StereoLayout::kVrPhoto);
  EXPECT_STREQ(StereoLayoutName(StereoLayout::kVrPhoto), "vr-photo");
  EXPECT_THROW(ParseStereoLayout("anaglyph"), Error);
}

TEST(StereoRenderTest, OutOfRangeOptionsAreRefused) {
  const Ldi ldi = StripedSphere(16, 8, 2.0);
  StereoRenderOptions bad;
  bad.ipd_m = -0.01;
  EXPECT_THROW(RenderLdiStereo(ldi, bad), Error);
  bad = {};
  bad.merge_start_deg = 85.0;
  bad.merge_end_deg = 80.0;
  EXPECT_THROW(RenderLdiStereo(ldi, bad), Error);
  bad = {};
  bad.shift_m = std::nan("");
  EXPECT_THROW(RenderLdiStereo(ldi, bad), Error);
}

}  // namespace
}  // namespace eyelevel
