#include "eyelevel/synth/home_families.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include <nlohmann/json.hpp>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/synth/path_tracer.h"
#include "eyelevel/synth/tracer.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;
using Eigen::Vector3d;

const SceneAssets& Assets() {
  static const SceneAssets assets = SceneAssets::Load();
  return assets;
}

const TextureLibrary& Textures() {
  static const TextureLibrary library;
  return library;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A placed model keeps its catalogue size, turned by the yaw, standing on its base point.
TEST(HomeFamiliesTest, PlacedModelHasItsCatalogueSizeAndPose) {
  const FurnitureCatalogue& catalogue = Assets().catalogue();
  ASSERT_FALSE(catalogue.empty()) << "run scripts/setup-deps.sh (sweethome3d-furniture)";
  int bed = -1;
  for (int i = 0; i < static_cast<int>(catalogue.entries().size()); ++i) {
    const CatalogueEntry& e = catalogue.entries()[static_cast<size_t>(i)];
    if (e.category == "Bedroom" && e.name.find("Bed") == 0 && e.elevation_m == 0.0f) {
      bed = i;
      break;
    }
  }
  ASSERT_GE(bed, 0);
  const CatalogueEntry& e = catalogue.entries()[static_cast<size_t>(bed)];
  SynthScene scene;
  const Vector3d base(2.0, 0.0, -3.0);
  AddCatalogueModel(scene, catalogue, bed, base, kPi / 2, 7);
  Eigen::Vector3d lo = Vector3d::Constant(1e9), hi = Vector3d::Constant(-1e9);
  for (size_t v = 0; v < scene.vertices().size(); v += 3) {
    const Vector3d p(scene.vertices()[v], scene.vertices()[v + 1], scene.vertices()[v + 2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Turned by 90 degrees: the width now runs along z, the depth along x.
  EXPECT_NEAR(hi.x() - lo.x(), e.size_m.z(), 1e-3);
  EXPECT_NEAR(hi.z() - lo.z(), e.size_m.x(), 1e-3);
  EXPECT_NEAR(hi.y() - lo.y(), e.size_m.y(), 1e-3);
  EXPECT_NEAR(lo.y(), 0.0, 1e-4);
  EXPECT_NEAR(0.5 * (lo.x() + hi.x()), base.x(), 1e-3);
  EXPECT_NEAR(0.5 * (lo.z() + hi.z()), base.z(), 1e-3);
  for (const SceneObject& object : scene.objects()) {
    EXPECT_EQ(object.label, e.label);
    EXPECT_EQ(object.instance, 7);
  }
}

// Every photoreal family gives the same scene for the same seed, has a camera standing on the
// ground with free space around it, and labels from DESIGN.md; indoor scenes are closed.
TEST(HomeFamiliesTest, ScenesAreDeterministicClosedAndStandTheCameraOnTheGround) {
  for (const SceneFamily family : kPhotorealFamilies) {
    for (const uint64_t seed : {3u, 4u}) {
      const SynthScene a = GeneratePhotorealScene(family, seed, Textures(), Assets());
      const SynthScene b = GeneratePhotorealScene(family, seed, Textures(), Assets());
      const std::string what = std::string(FamilyName(family)) + " seed " + std::to_string(seed);
      ASSERT_EQ(a.vertices(), b.vertices()) << what;
      ASSERT_EQ(a.indices(), b.indices()) << what;
      EXPECT_FALSE(a.models_used.empty()) << what;
      EXPECT_FALSE(a.environment_name.empty()) << what;
      for (const SceneObject& o : a.objects()) {
        EXPECT_TRUE(o.label == 1 || o.label == 2 || o.label == 3 || (o.label >= 5 && o.label <= 10))
            << what << ": label " << int(o.label);
      }
      const SceneTracer tracer(a, Textures());
      for (const double h : {0.9, 1.5, 2.0}) {
        const Vector3d eye(a.camera_xz.x(), h, a.camera_xz.y());
        // Free around the camera at every height a view may be taken at.
        for (int k = 0; k < 16; ++k) {
          const double angle = kTwoPi * k / 16;
          const Vector3d dir(std::sin(angle), 0, -std::cos(angle));
          EXPECT_GT(tracer.TraceDistance(eye, dir), 0.4f) << what << " height " << h;
        }
        EXPECT_NEAR(tracer.TraceDistance(eye, Vector3d(0, -1, 0)), h, 1e-3) << what;
      }
      if (family != SceneFamily::kYard) {
        // Closed: every ray from the eye hits something (window panes included).
        const Vector3d eye(a.camera_xz.x(), 1.5, a.camera_xz.y());
        int escaped = 0;
        for (int y = 0; y < 32; ++y) {
          for (int x = 0; x < 64; ++x) {
            escaped +=
                std::isinf(tracer.TraceDistance(eye, EquirectPixelToDirection(x, y, 64, 32)));
          }
        }
        EXPECT_EQ(escaped, 0) << what;
      }
    }
  }
}

// Many seeds of every family build without a crash, with their camera on the ground (scene 201
// of the transfer experiment's data, seed 9000, once divided by zero in a wing placement).
TEST(HomeFamiliesTest, ManySeedsBuild) {
  for (const SceneFamily family : kPhotorealFamilies) {
    for (uint64_t seed = 0; seed < 16; ++seed) {
      const SynthScene scene = GeneratePhotorealScene(family, 1000 + seed, Textures(), Assets());
      EXPECT_GT(scene.num_triangles(), 100u) << FamilyName(family) << " seed " << seed;
    }
  }
  SynthOptions options;
  options.seed = 9000;
  const SynthScene scene = GeneratePhotorealScene(SceneFamily::kHome, SceneSeed(options.seed, 201),
                                                  Textures(), Assets());
  EXPECT_GT(scene.num_triangles(), 100u);
}

// Same options, same bytes: the whole generator-3 data set (path tracing, film, effects).
TEST(HomeFamiliesTest, SameSeedGivesTheSameBytes) {
  const TempDir tmp("photoreal_determinism");
  SynthOptions options;
  options.families = {SceneFamily::kHome, SceneFamily::kYard};
  options.count = 2;
  options.seed = 42;
  options.width = 64;
  options.height = 32;
  options.path_samples = 2;
  options.shifts_m = {0.25};
  options.output = tmp.path() / "a";
  RunSynth(options);
  options.output = tmp.path() / "b";
  RunSynth(options);
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(tmp.path() / "a")) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), tmp.path() / "a");
    EXPECT_EQ(ReadBytes(entry.path()), ReadBytes(tmp.path() / "b" / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 2 * 10 + 1);  // Per scene: meta.json, 4 + 5 view files; and CREDITS.md.
  const std::string credits = ReadBytes(tmp.path() / "a" / "CREDITS.md");
  EXPECT_NE(credits.find("| "), std::string::npos);
  std::ifstream in(tmp.path() / "a" / "0000_home" / "meta.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  EXPECT_EQ(meta.at("generator"), kSynthGeneratorVersion);
  EXPECT_FALSE(meta.at("models").empty());
  EXPECT_FALSE(meta.at("environment").get<std::string>().empty());
}

// Generator 2 still writes what it wrote: the procedural families with their own version.
TEST(HomeFamiliesTest, GeneratorTwoIsKeptAndFamiliesAreChecked) {
  SynthOptions options;
  options.output = "/tmp/unused";
  options.generator = 2;
  options.families = {SceneFamily::kHome};
  EXPECT_THROW(options.Check(), Error);
  options.generator = 3;
  options.families = {SceneFamily::kRoom};
  EXPECT_THROW(options.Check(), Error);
  options.families = {SceneFamily::kHall};
  EXPECT_NO_THROW(options.Check());
  EXPECT_EQ(TrainPreset(10, 2).families, MixedFamilies(2));
  EXPECT_EQ(BenchPreset(10, 2).seed, 0xBE4C4000ull);  // The generator-2 bench, unchanged.
}

TEST(HomeFamiliesTest, MissingOrCorruptAssetsAreErrorsNamingTheFile) {
  const TempDir tmp("photoreal_assets");
  auto expect_error_naming = [](const auto& load, const std::string& name) {
    try {
      load();
      ADD_FAILURE() << "no error for " << name;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  expect_error_naming([] { SceneAssets::Load({"/nonexistent/furniture.sh3f"}); },
                      "/nonexistent/furniture.sh3f");
  const fs::path bad_hdri = tmp.path() / "sky.exr";
  std::ofstream(bad_hdri) << "not an EXR file";
  expect_error_naming([&] { SceneAssets::Load({}, {bad_hdri}); }, bad_hdri.string());
  // A data set whose assets fail leaves no output folder behind.
  SynthOptions options;
  options.output = tmp.path() / "data";
  options.hdris = {bad_hdri};
  EXPECT_THROW(RunSynth(options), Error);
  EXPECT_FALSE(fs::exists(options.output));
}

}  // namespace
}  // namespace eyelevel
