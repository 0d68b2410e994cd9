// Output formats of `adapt`: 16-bit PNG and TIFF when the input has more than 8 bits per
// channel, WebP and TIFF with their Photo Sphere XMP.
#include <gtest/gtest.h>

#include <filesystem>

#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/image/decode.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/pipeline/adapt.h"
#include "eyelevel/synth/analytic_room.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

TEST(AdaptFormatsTest, SixteenBitInputGivesSixteenBitPngAndTiff) {
  const TempDir temp("eyelevel_formats_");
  const fs::path& dir = temp.path();
  ImageF rgb;
  DepthMap depth;
  AnalyticRoom().Render(Eigen::Vector3d(0.0, 1.4, 0.0), 128, 64, &rgb, &depth, nullptr);
  WriteColor(dir / "in16.png", {rgb, ColorEncoding::kSrgb}, true);
  WriteColor(dir / "in8.png", {rgb, ColorEncoding::kSrgb});
  WriteDepth(dir / "depth.exr", depth);
  AdaptOptions options;
  options.depth = dir / "depth.exr";
  options.shift_m = 0.1;
  options.method = AdaptMethod::kParallax;
  const auto bits_of = [&](const char* input, const char* output) {
    options.input = dir / input;
    options.output = dir / output;
    RunAdapt(options);
    return ReadImageHeader(options.output, "output").bits;
  };
  EXPECT_EQ(bits_of("in16.png", "a.png"), 16);
  EXPECT_EQ(bits_of("in16.png", "a.tif"), 16);
  EXPECT_EQ(bits_of("in16.png", "a.jpg"), 8);  // JPEG has 8 bits.
  EXPECT_EQ(bits_of("in16.png", "a.webp"), 8);
  EXPECT_EQ(bits_of("in8.png", "b.png"), 8);
  EXPECT_EQ(bits_of("in8.png", "b.tiff"), 8);
  // The 16-bit output keeps what 8 bits would round away: it is closer to the float render.
  options.input = dir / "in16.png";
  options.output = dir / "float.exr";
  RunAdapt(options);
  const ImageF reference = ConvertEncoding(ReadColor(dir / "float.exr"), ColorEncoding::kSrgb).rgb;
  EXPECT_GT(Psnr(ReadColor(dir / "a.png").rgb, reference),
            Psnr(ReadColor(dir / "b.png").rgb, reference) + 3.0);
  // WebP and TIFF panoramas carry the Photo Sphere XMP too.
  for (const char* name : {"a.webp", "a.tif"}) {
    const std::optional<PanoPose> pose = ReadPanoPose(dir / name);
    ASSERT_TRUE(pose.has_value()) << name;
    EXPECT_EQ(pose->projection_type, "equirectangular") << name;
    const std::optional<EyeLevelRecord> record = ReadEyeLevelRecord(dir / name);
    ASSERT_TRUE(record.has_value()) << name;
    EXPECT_DOUBLE_EQ(*record->shift_m, 0.1) << name;
  }
}

}  // namespace
}  // namespace eyelevel
