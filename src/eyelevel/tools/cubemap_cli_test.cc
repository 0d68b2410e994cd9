// End-to-end tests of the cubemap outputs (`adapt` / `ldi render --cubemap c3x2|faces`): the
// layout agrees with ffmpeg's v360 filter on the same panorama, the six face files are the c3x2
// image cut apart, the extras follow the layout, and the metadata says what the file is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>

#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/geometry/cubemap.h"
#include "eyelevel/image/io.h"
#include "eyelevel/tools/cli_test_support.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

// PSNR of two sRGB images of the same size, in dB (values in [0, 1]).
double Psnr(const ImageF& a, const ImageF& b) {
  EXPECT_EQ(a.width(), b.width());
  EXPECT_EQ(a.height(), b.height());
  EXPECT_EQ(a.channels(), b.channels());
  if (a.values().size() != b.values().size()) return 0.0;
  double sum = 0.0;
  for (size_t i = 0; i < a.values().size(); ++i) {
    const double d = a.values()[i] - b.values()[i];
    sum += d * d;
  }
  const double mse = sum / static_cast<double>(a.values().size());
  return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : std::numeric_limits<double>::infinity();
}

// Pixel (x, y) of face `face` inside a c3x2 image of faces n pixels wide.
const float* C3x2Pixel(const ImageF& cube, CubeFace face, int n, int x, int y) {
  return cube.pixel(C3x2Column(face) * n + x, C3x2Row(face) * n + y);
}

// Runs ffmpeg's v360 (equirect to c3x2, bilinear) on `in` with the extra filter options `extra`.
void RunFfmpegV360(const std::string& in, const std::string& out, const std::string& extra) {
  const std::string command = "ffmpeg -v error -nostdin -y -i '" + in +
                              "' -vf v360=e:c3x2:interp=linear" + extra + " -frames:v 1 '" + out +
                              "'";
  ASSERT_EQ(std::system(command.c_str()), 0)
      << command << " failed (ffmpeg is installed by scripts/setup-deps.sh)";
}

class CubemapCliTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    WriteRoom("room.png", "room.exr", 512, 256);
    fixtures_.insert({"room.png", "room.exr"});
  }
  // `adapt` of the room with a 10 cm shift, the parallax method (fast; every method writes its
  // outputs the same way) and `extra` options.
  RunResult Adapt(const std::string& extra) {
    return RunEyelevel("adapt " + Path("room.png") + " --depth " + Path("room.exr") +
                       " --shift-m 0.1 --method parallax -q " + extra);
  }
};

TEST_F(CubemapCliTest, C3x2AgreesWithFfmpegV360AndTheFacesAreItsParts) {
  ASSERT_EQ(Adapt("-o " + Path("eq.png")).exit_code, 0);
  const RunResult cube = Adapt("--cubemap c3x2 -o " + Path("cube.png") + " --hole-mask-out " +
                               Path("holes.png") + " --depth-out " + Path("depth.exr"));
  ASSERT_EQ(cube.exit_code, 0) << cube.output;
  const RunResult faces = Adapt("--cubemap faces -o " + Path("face.png"));
  ASSERT_EQ(faces.exit_code, 0) << faces.output;

  // Our c3x2 against ffmpeg's c3x2 of the same equirect output: the same layout, face order,
  // orientation and pixel centres, so they differ only by rounding (both bilinear).
  RunFfmpegV360(Path("eq.png"), Path("ffmpeg.png"), "");
  const ImageF ours = ReadColor(Path("cube.png")).rgb;
  const ImageF theirs = ReadColor(Path("ffmpeg.png")).rgb;
  ASSERT_EQ(ours.width(), 384);  // Faces of a quarter of the panorama's width.
  ASSERT_EQ(ours.height(), 256);
  const double agreement = Psnr(ours, theirs);
  EXPECT_GT(agreement, 40.0);
  // The check can tell layouts apart: ffmpeg with the left and right faces swapped, or every
  // face turned a quarter, is far away.
  RunFfmpegV360(Path("eq.png"), Path("swapped.png"), ":out_forder=lrudfb");
  RunFfmpegV360(Path("eq.png"), Path("turned.png"), ":out_frot=111111");
  EXPECT_LT(Psnr(ours, ReadColor(Path("swapped.png")).rgb), agreement - 15.0);
  EXPECT_LT(Psnr(ours, ReadColor(Path("turned.png")).rgb), agreement - 15.0);

  // Six faces, named r l u d f b, each exactly its square of the c3x2 image.
  for (const CubeFace face : kCubeFaces) {
    const fs::path path = Path(std::string("face_") + CubeFaceName(face) + ".png");
    ASSERT_TRUE(fs::exists(path)) << path;
    const ImageF f = ReadColor(path).rgb;
    ASSERT_EQ(f.width(), 128);
    ASSERT_EQ(f.height(), 128);
    double worst = 0.0;
    for (int y = 0; y < 128; ++y) {
      for (int x = 0; x < 128; ++x) {
        for (int c = 0; c < 3; ++c) {
          worst = std::max<double>(
              worst, std::abs(f.pixel(x, y)[c] - C3x2Pixel(ours, face, 128, x, y)[c]));
        }
      }
    }
    EXPECT_EQ(worst, 0.0) << CubeFaceName(face);
    const std::optional<EyeLevelRecord> record = ReadEyeLevelRecord(path);
    ASSERT_TRUE(record);
    EXPECT_EQ(record->cubemap_layout, "faces");
  }
  EXPECT_FALSE(fs::exists(Path("face.png")));

  // The extras follow the layout; the depth of the down face is the floor, 1.5 m below the
  // shifted eye at its centre.
  const ImageU8 holes = ReadMask(Path("holes.png"));
  EXPECT_EQ(holes.width(), 384);
  EXPECT_EQ(holes.height(), 256);
  const DepthMap depth = ReadDepth(Path("depth.exr"));
  ASSERT_EQ(depth.width(), 384);
  const float down =
      depth.at(C3x2Column(CubeFace::kDown) * 128 + 64, C3x2Row(CubeFace::kDown) * 128 + 64);
  EXPECT_NEAR(down, 1.5, 0.02);

  // What the file is: a cubemap, so no GPano (a Photo Sphere viewer would wrap it as an
  // equirect), but the EyeLevel record with its layout.
  const std::optional<EyeLevelRecord> record = ReadEyeLevelRecord(Path("cube.png"));
  ASSERT_TRUE(record);
  EXPECT_EQ(record->cubemap_layout, "c3x2");
  EXPECT_NEAR(*record->shift_m, 0.1, 1e-9);
  const std::optional<PanoPose> pose = ReadPanoPose(Path("cube.png"));
  EXPECT_TRUE(!pose || pose->projection_type.empty());
  const std::optional<EyeLevelRecord> equirect = ReadEyeLevelRecord(Path("eq.png"));
  ASSERT_TRUE(equirect);
  EXPECT_EQ(equirect->cubemap_layout, "");
}

TEST_F(CubemapCliTest, FaceSizeAndLdiRender) {
  ASSERT_EQ(RunEyelevel("ldi build " + Path("pano.png") + " --depth " + Path("depth.exr") +
                        " --inpaint diffusion --capture-height-m 1.4 -q -o " + Path("room.ldi"))
                .exit_code,
            0);
  const RunResult r = RunEyelevel("ldi render " + Path("room.ldi") +
                                  " --eye-height-m 1.6 --cubemap faces --face-size 40 -q -o " +
                                  Path("view.jpg") + " --depth-out " + Path("d.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const CubeFace face : kCubeFaces) {
    const std::string name(1, CubeFaceName(face));
    const ImageF f = ReadColor(Path("view_" + name + ".jpg")).rgb;
    EXPECT_EQ(f.width(), 40);
    EXPECT_EQ(f.height(), 40);
    EXPECT_EQ(ReadDepth(Path("d_" + name + ".exr")).width(), 40);
  }
  // A sweep writes one c3x2 frame per eye height.
  const RunResult sweep = RunEyelevel("ldi render " + Path("room.ldi") +
                                      " --sweep 1.5:1.6:0.1 --cubemap c3x2 -q -o " + Path("sweep"));
  ASSERT_EQ(sweep.exit_code, 0) << sweep.output;
  int frames = 0;
  for (const auto& entry : fs::directory_iterator(Path("sweep"))) {
    const ImageF frame = ReadColor(entry.path()).rgb;
    EXPECT_EQ(frame.width(), 96) << entry.path();
    EXPECT_EQ(frame.height(), 64) << entry.path();
    ++frames;
  }
  EXPECT_EQ(frames, 2);
}

TEST_F(CubemapCliTest, OptionsThatCannotApplyAreOneLineErrors) {
  const std::string in =
      Path("pano.png") + " --depth " + Path("depth.exr") + " --shift-m 0.1 -o " + Path("out.png");
  ExpectAdaptError(in + " --cubemap c3x2 --size 256x128", "with --cubemap, use --face-size");
  ExpectAdaptError(in + " --cubemap c3x2 --stereo top-bottom",
                   "--cubemap and --stereo cannot be combined");
  ExpectAdaptError(in + " --cubemap c3x2 --face-size 100000", "--face-size must be in 1..16384");
  // What the command line itself cannot parse is a usage error (exit code 2).
  for (const std::string bad : {" --cubemap cube", " --face-size 64"}) {
    const RunResult r = RunEyelevel("adapt " + in + bad);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(bad.substr(1, bad.find(' ', 1) - 1)), std::string::npos) << r.output;
    EXPECT_EQ(CountLines(r.output), 1) << r.output;
  }
  // A face file that would overwrite an input is refused before any work.
  fs::copy_file(Path("pano.png"), Path("out_f.png"));
  fixtures_.insert("out_f.png");
  const RunResult r =
      RunEyelevel("adapt " + Path("out_f.png") + " --depth " + Path("depth.exr") +
                  " --shift-m 0.1 --method parallax --cubemap faces -o " + Path("out.png"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(CountLines(r.output), 1) << r.output;
  EXPECT_TRUE(ExtraFiles().empty()) << "left behind: " << ExtraFiles().front();
}

}  // namespace
}  // namespace eyelevel
