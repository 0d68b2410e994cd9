// Stereo outputs of `adapt --stereo` and `ldi render --stereo`: packing, per-eye sizes, masks,
// metadata and refusals (the ODS geometry itself is tested in render/stereo_render_test.cc).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <exiv2/exiv2.hpp>

#include "eyelevel/depth/vr_photo.h"
#include "eyelevel/image/io.h"
#include "eyelevel/ldi/ldi_io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/pipeline/adapt.h"
#include "eyelevel/pipeline/ldi_pipeline.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

constexpr int kW = 256, kH = 128;

// The analytic room seen from 1.4 m, with its depth, written into `dir`.
AdaptOptions RoomAdapt(const fs::path& dir) {
  ImageF rgb;
  DepthMap depth;
  AnalyticRoom().Render(Eigen::Vector3d(0.0, 1.4, 0.0), kW, kH, &rgb, &depth, nullptr);
  WriteColor(dir / "room.png", {rgb, ColorEncoding::kSrgb});
  WriteDepth(dir / "depth.exr", depth);
  AdaptOptions options;
  options.input = dir / "room.png";
  options.depth = dir / "depth.exr";
  options.capture_height_m = 1.4;
  options.shift_m = 0.2;
  options.inpainter = InpainterKind::kDiffusion;
  return options;
}

// XMP value of `key` in `path`, or "(absent)".
std::string XmpValue(const fs::path& path, const char* key) {
  std::unique_ptr<Exiv2::Image> image(Exiv2::ImageFactory::open(path.string()));
  image->readMetadata();
  const Exiv2::XmpData& xmp = image->xmpData();
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  return it == xmp.end() ? std::string("(absent)") : it->toString();
}

// Rows [y0, y0 + h) and columns [x0, x0 + w) of `image`.
ImageF Crop(const ImageF& image, int x0, int y0, int w, int h) {
  ImageF out(w, h, image.channels());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < image.channels(); ++c) out.at(x, y, c) = image.at(x0 + x, y0 + y, c);
    }
  }
  return out;
}

TEST(StereoPipelineTest, AdaptWritesTheLeftEyeOnTopAndTheRightBelow) {
  const TempDir temp("eyelevel_stereo_adapt_");
  AdaptOptions options = RoomAdapt(temp.path());
  options.output = temp.path() / "tb.png";
  options.hole_mask_out = temp.path() / "tb_holes.png";
  options.depth_out = temp.path() / "tb_depth.exr";
  options.ldi_out = temp.path() / "room.ldi";
  options.stereo = StereoLayout::kTopBottom;
  options.ipd_m = 0.2;  // Wide, so swapping the eyes shows clearly.
  RunAdapt(options);
  const ImageF packed = ReadColor(options.output).rgb;
  ASSERT_EQ(packed.width(), kW);
  ASSERT_EQ(packed.height(), 2 * kH);
  EXPECT_EQ(ReadMask(options.hole_mask_out).height(), 2 * kH);
  EXPECT_EQ(ReadDepth(options.depth_out).height(), 2 * kH);
  // The halves are the eyes the renderer makes from the same LDI, in order.
  StereoRenderOptions render;
  render.shift_m = 0.2;
  render.ipd_m = 0.2;
  const StereoRenderResult eyes = RenderLdiStereo(LoadLdi(options.ldi_out), render);
  const ImageF top = Crop(packed, 0, 0, kW, kH), bottom = Crop(packed, 0, kH, kW, kH);
  EXPECT_GT(Psnr(top, eyes.color[0]), 45.0);  // 8-bit quantization only.
  EXPECT_GT(Psnr(bottom, eyes.color[1]), 45.0);
  EXPECT_LT(Psnr(top, eyes.color[1]), Psnr(top, eyes.color[0]) - 10.0);
  // Metadata: the layout and eye separation, EyeLevel's heights, and no GPano.
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.StereoLayout"), "top-bottom");
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.InterpupillaryDistanceMillimeters"), "200");
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.EyeHeightMeters"), "1.6");
  EXPECT_EQ(XmpValue(options.output, "Xmp.GPano.ProjectionType"), "(absent)");
}

TEST(StereoPipelineTest, VrPhotoHoldsBothEyesInOneJpeg) {
  const TempDir temp("eyelevel_stereo_vr_");
  AdaptOptions options = RoomAdapt(temp.path());
  options.output = temp.path() / "vr.jpg";
  options.depth_out = temp.path() / "vr_depth.exr";
  options.ldi_out = temp.path() / "room.ldi";
  options.stereo = StereoLayout::kVrPhoto;
  options.ipd_m = 0.2;
  RunAdapt(options);
  const VrPhoto photo = ReadVrPhotoJpeg(options.output);
  ASSERT_EQ(photo.left.width(), kW);
  ASSERT_EQ(photo.left.height(), kH);
  StereoRenderOptions render;
  render.shift_m = 0.2;
  render.ipd_m = 0.2;
  const StereoRenderResult eyes = RenderLdiStereo(LoadLdi(options.ldi_out), render);
  // Each eye, through JPEG at quality 95, is its render; the other eye is clearly farther.
  EXPECT_GT(Psnr(photo.left, eyes.color[0]), 35.0);
  EXPECT_GT(Psnr(photo.right, eyes.color[1]), 35.0);
  EXPECT_LT(Psnr(photo.left, eyes.color[1]), Psnr(photo.left, eyes.color[0]) - 5.0);
  EXPECT_LT(Psnr(photo.right, eyes.color[0]), Psnr(photo.right, eyes.color[1]) - 5.0);
  // The left eye is a Photo Sphere of its own; the depth is packed top-bottom.
  EXPECT_EQ(XmpValue(options.output, "Xmp.GPano.ProjectionType"), "equirectangular");
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.StereoLayout"), "vr-photo");
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.InterpupillaryDistanceMillimeters"), "200");
  EXPECT_EQ(ReadDepth(options.depth_out).height(), 2 * kH);
  // Only a JPEG can be one.
  options.output = temp.path() / "vr.png";
  EXPECT_THROW(options.Check(), Error);
}

TEST(StereoPipelineTest, SideBySideSizesApplyPerEye) {
  const TempDir temp("eyelevel_stereo_sbs_");
  AdaptOptions options = RoomAdapt(temp.path());
  options.output = temp.path() / "sbs.jpg";
  options.stereo = StereoLayout::kSideBySide;
  options.width = 128;
  options.height = 64;
  RunAdapt(options);
  const ImageF packed = ReadColor(options.output).rgb;
  EXPECT_EQ(packed.width(), 256);
  EXPECT_EQ(packed.height(), 64);
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.StereoLayout"), "side-by-side");
  EXPECT_EQ(XmpValue(options.output, "Xmp.eyelevel.InterpupillaryDistanceMillimeters"), "64");
}

TEST(StereoPipelineTest, LdiRenderSweepsInStereo) {
  const TempDir temp("eyelevel_stereo_sweep_");
  AdaptOptions adapt = RoomAdapt(temp.path());
  adapt.output = temp.path() / "mono.png";
  adapt.ldi_out = temp.path() / "room.ldi";
  RunAdapt(adapt);
  LdiRenderRunOptions options;
  options.ldi = adapt.ldi_out;
  options.sweep = EyeHeightSweep::Parse("1.50:1.60:0.10");
  options.sweep_dir = temp.path() / "views";
  options.views.stereo = StereoLayout::kTopBottom;
  const LdiRenderReport report = RunLdiRender(options);
  ASSERT_EQ(report.renders, 2);
  for (const char* name : {"eye_1500mm.png", "eye_1600mm.png"}) {
    const fs::path path = options.sweep_dir / name;
    ASSERT_TRUE(fs::exists(path)) << name;
    const ImageF view = ReadColor(path).rgb;
    EXPECT_EQ(view.width(), kW);
    EXPECT_EQ(view.height(), 2 * kH);
    EXPECT_EQ(XmpValue(path, "Xmp.eyelevel.StereoLayout"), "top-bottom");
  }
}

TEST(StereoPipelineTest, StereoOptionsAreChecked) {
  AdaptOptions options;
  options.input = "a.png";
  options.output = "b.png";
  options.depth = "d.exr";
  options.stereo = StereoLayout::kTopBottom;
  EXPECT_NO_THROW(options.Check());
  options.method = AdaptMethod::kParallax;
  EXPECT_THROW(options.Check(), Error);
  options.method = AdaptMethod::kLdi;
  for (const double ipd : {0.0, -0.064, 0.6, std::nan("")}) {
    options.ipd_m = ipd;
    EXPECT_THROW(options.Check(), Error) << ipd;
  }
  options.ipd_m = kDefaultIpdM;
  options.perspectives.push_back(PerspectiveCamera::Parse("0,0,90,64x64"));
  EXPECT_THROW(options.Check(), Error);
  LdiRenderRunOptions render;
  render.ldi = "scene.ldi";
  render.shift_m = 0.1;
  render.views.output = "out.png";
  render.views.stereo = StereoLayout::kSideBySide;
  EXPECT_NO_THROW(render.Check());
  render.views.ipd_m = 0.0;
  EXPECT_THROW(render.Check(), Error);
}

}  // namespace
}  // namespace eyelevel
