#include "eyelevel/synth/dataset.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "eyelevel/geometry/sphere.h"
#include "eyelevel/image/io.h"
#include "eyelevel/synth/camera_effects.h"
#include "eyelevel/synth/home_families.h"
#include "eyelevel/synth/path_tracer.h"
#include "eyelevel/synth/random.h"
#include "eyelevel/synth/tracer.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/progress.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

constexpr const char* kClassNames[] = {"void",   "floor",     "ceiling",  "wall",
                                       "sky",    "furniture", "object",   "vegetation",
                                       "person", "vehicle",   "structure"};

void WriteText(const fs::path& path, const std::string& text) {
  WriteAtomically(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw Error(path.string() + ": cannot write");
  });
}

// Checks the data set's metric invariant on one view: every pixel of the ground the camera
// stands on lies exactly `height_m` below the eye, depth * sin(-lat) = height. Returns the
// largest relative error; throws Error beyond 1% (a generator bug, never expected).
double CheckGroundHeight(const DepthMap& depth, const ImageU16& instances, double height_m,
                         const fs::path& where) {
  const int w = depth.width(), h = depth.height();
  double worst = 0.0;
  for (int y = h / 2; y < h; ++y) {
    const double s = std::sin(-EquirectPixelToLonLat(0, y, w, h).lat);
    for (int x = 0; x < w; ++x) {
      if (instances.at(x, y) != kGroundInstance) continue;
      worst = std::max(worst, std::abs(depth.at(x, y) * s / height_m - 1.0));
    }
  }
  if (worst > 0.01) {
    throw Error(where.string() + ": ground pixels are off the camera height by " +
                std::to_string(100 * worst) + "% (generator bug)");
  }
  return worst;
}

// The credits of a generator-3 data set: every catalogue model used, with its creator and
// license (CC-BY models require the attribution), and the HDRIs.
void WriteCredits(const fs::path& path, const SceneAssets& assets, const std::set<int>& models,
                  const std::set<std::string>& environments) {
  std::string text =
      "# Credits\n\nThis data set was made by " + std::string(kSynthGeneratorVersion) +
      " from these third-party assets (Debian packages sweethome3d-furniture and blender-data).\n\n"
      "## Furniture models (Sweet Home 3D catalogues)\n\n"
      "| model | catalogue | creator | license |\n|---|---|---|---|\n";
  for (int e : models) {
    const CatalogueEntry& entry = assets.catalogue().entries()[static_cast<size_t>(e)];
    text += "| " + entry.name + " (`" + entry.id + "`) | " + entry.catalogue.filename().string() +
            " | " + (entry.creator.empty() ? "unknown" : entry.creator) + " | " + entry.license +
            " |\n";
  }
  text += "\n## Environment maps (blender-data, datafiles/studiolights/world)\n\n";
  for (const std::string& name : environments) {
    text += "- " + name + ".exr: CC0, by Greg Zaal (HDRI Haven)\n";
  }
  WriteText(path, text);
}

}  // namespace

uint64_t SceneSeed(uint64_t base, int index) {
  Rng rng(base ^ (0x9E3779B97F4A7C15ull * static_cast<uint64_t>(index + 1)));
  return rng.Next();
}

std::string ViewFolderName(double shift_m) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "h%+.2f", shift_m == 0.0 ? 0.0 : shift_m);
  return buffer;
}

void SynthOptions::Check() const {
  if (generator != 2 && generator != 3) throw Error("--generator must be 2 or 3");
  if (families.empty()) throw Error("no scene family given");
  for (SceneFamily family : families) {
    if (IsPhotorealFamily(family) != (generator == 3)) {
      throw Error(std::string("scene family '") + FamilyName(family) +
                  "' is not made by generator " + std::to_string(generator) +
                  " (3: home, hall, yard; 2: room, corridor, park, street)");
    }
  }
  if (path_samples < 1 || path_samples > 4096) throw Error("--samples must be in 1..4096");
  if (bounces < 0 || bounces > 16) throw Error("--bounces must be in 0..16");
  if (count < 1 || count > 100000) throw Error("--count must be in 1..100000");
  if (width != 2 * height || width < 16) throw Error("--size must be 2:1, e.g. 1024x512");
  if (!(min_capture_height_m > 0.5) || !(max_capture_height_m >= min_capture_height_m) ||
      max_capture_height_m > 2.5) {
    throw Error("capture heights must satisfy 0.5 < min <= max <= 2.5 m");
  }
  for (double s : shifts_m) {
    if (!std::isfinite(s) || std::abs(s) > 0.5 || s == 0.0) {
      throw Error("--shifts must be non-zero and within +-0.5 m");
    }
  }
  if (output.empty()) throw Error("no output folder given (-o)");
  TraceOptions trace;
  trace.width = width;
  trace.height = height;
  trace.aa_samples = aa_samples;
  trace.ao_rays = ao_rays;
  trace.Check();  // --aa and --ao-rays, before any folder is made
}

std::vector<SceneFamily> MixedFamilies(int generator) {
  if (generator == 2) {
    return {SceneFamily::kRoom, SceneFamily::kCorridor, SceneFamily::kPark, SceneFamily::kStreet};
  }
  return {SceneFamily::kHome, SceneFamily::kHome, SceneFamily::kHall, SceneFamily::kYard};
}

SynthOptions BenchPreset(int count_per_family, int generator) {
  SynthOptions options;
  options.generator = generator;
  if (generator == 2) {
    options.families = MixedFamilies(2);
  } else {
    options.families = {SceneFamily::kHome, SceneFamily::kHall, SceneFamily::kYard};
  }
  options.count = static_cast<int>(options.families.size()) * count_per_family;
  options.seed = generator == 2 ? 0xBE4C4000ull : 0xBE4C4300ull;
  options.shifts_m = {-0.25, -0.10, 0.10, 0.25};
  return options;
}

SynthOptions TrainPreset(int count, int generator) {
  SynthOptions options = BenchPreset(10, generator);
  options.families = MixedFamilies(generator);
  options.count = count;
  options.seed = generator == 2 ? 0x7A41E000ull : 0x7A41E300ull;
  return options;
}

std::optional<SynthViewInfo> SynthSceneInfo::View(double shift_m) const {
  for (const SynthViewInfo& v : views) {
    if (std::abs(v.shift_m - shift_m) < 1e-3) return v;
  }
  return std::nullopt;
}

SynthReport RunSynth(const SynthOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  // Generator 3: the catalogue and HDRIs, and the credits of what the scenes use (read
  // before the output folder is made, so that a missing asset leaves nothing behind).
  std::optional<SceneAssets> assets;
  if (options.generator == 3) assets = SceneAssets::Load(options.catalogues, options.hdris);
  std::error_code ec;
  fs::create_directories(options.output, ec);
  if (!fs::is_directory(options.output)) {
    throw Error(options.output.string() + ": cannot create the output folder");
  }
  const TextureLibrary textures = TextureLibrary::Load(
      options.texture_folders.empty() ? TextureLibrary::DefaultFolders() : options.texture_folders);
  spdlog::debug("texture library: {} photographic textures", textures.num_photos());
  TraceOptions trace;
  trace.width = options.width;
  trace.height = options.height;
  trace.aa_samples = options.aa_samples;
  trace.ao_rays = options.ao_rays;

  std::set<int> models_used;
  std::set<std::string> environments_used;
  PathTraceOptions path_options;
  path_options.width = options.width;
  path_options.height = options.height;
  path_options.samples = options.path_samples;
  path_options.bounces = options.bounces;

  const int views_per_scene = 1 + static_cast<int>(options.shifts_m.size());
  Progress progress("synth", static_cast<int64_t>(options.count) * views_per_scene);
  SynthReport report;
  for (int i = 0; i < options.count; ++i) {
    const SceneFamily family = options.families[i % options.families.size()];
    const uint64_t seed = SceneSeed(options.seed, i);
    const SynthScene scene = assets ? GeneratePhotorealScene(family, seed, textures, *assets)
                                    : GenerateScene(family, seed, textures);
    Rng height_rng(seed ^ 0x4E1647ull);
    const double h0 =
        height_rng.Uniform(options.min_capture_height_m, options.max_capture_height_m);
    char folder_name[64];
    std::snprintf(folder_name, sizeof(folder_name), "%04d_%s", i, FamilyName(family));
    const fs::path folder = options.output / folder_name;
    fs::create_directories(folder, ec);

    const SceneTracer tracer(scene, textures);
    std::optional<PathTracer> path;
    // One camera per scene: film and lens effects are the same in every view (the sensor noise
    // is drawn anew for each shot).
    Rng look_rng(seed ^ 0x10C4F11Bull);
    FilmOptions film = RandomFilm(look_rng);
    CameraEffects effects = RandomCameraEffects(look_rng);
    if (!options.camera_effects) {
      film = FilmOptions{};
      effects = CameraEffects{};
    }
    if (assets) {
      path.emplace(tracer);
      path_options.seed = static_cast<uint32_t>(seed ^ (seed >> 32));
      models_used.insert(scene.models_used.begin(), scene.models_used.end());
      if (!scene.environment_name.empty()) environments_used.insert(scene.environment_name);
    }
    const Eigen::Vector3d capture(scene.camera_xz.x(), h0, scene.camera_xz.y());
    nlohmann::json views = nlohmann::json::array();
    std::vector<double> shifts = {0.0};
    shifts.insert(shifts.end(), options.shifts_m.begin(), options.shifts_m.end());
    for (size_t v = 0; v < shifts.size(); ++v) {
      const double shift = shifts[v];
      const Eigen::Vector3d eye = capture + Eigen::Vector3d(0, shift, 0);
      TracedView view;
      if (path) {
        PathTracedView traced = path->Render(eye, path_options);
        // Exposure metered on the capture view and kept for the shifted ones.
        if (v == 0) film.fixed_scale = ExposureScale(traced.radiance, film);
        ImageF rgb = DevelopFilm(traced.radiance, film);
        CameraEffects shot = effects;
        shot.seed = effects.seed + v;
        view.rgb = ApplyCameraEffects(rgb, shot);
        view.depth = std::move(traced.depth);
        view.labels = std::move(traced.labels);
        view.instances = std::move(traced.instances);
      } else {
        view = tracer.Render(eye, trace);
      }
      const fs::path dir = folder / ViewFolderName(shift);
      const double ground_error = CheckGroundHeight(view.depth, view.instances, h0 + shift, dir);
      fs::create_directories(dir, ec);
      WriteColor(dir / "rgb.png", {view.rgb, ColorEncoding::kSrgb});
      WriteDepth(dir / "depth.exr", view.depth);
      WriteLabels(dir / "labels.png", view.labels);
      WriteInstances(dir / "instances.png", view.instances);
      if (shift != 0.0)
        WriteMask(dir / "disocclusion.png", tracer.Disocclusion(eye, view.depth, capture));
      views.push_back({{"name", ViewFolderName(shift)},
                       {"shift_m", shift},
                       {"height_m", h0 + shift},
                       {"camera_position_m", {eye.x(), eye.y(), eye.z()}},
                       {"ground_height_max_rel_error", ground_error}});
      ++report.views;
      progress.Advance();
    }
    nlohmann::json classes = nlohmann::json::object();
    for (int c = 0; c < 11; ++c) classes[std::to_string(c)] = kClassNames[c];
    nlohmann::json meta = {
        {"generator", options.generator == 3 ? kSynthGeneratorVersion : kSynthGeneratorVersion2},
        {"family", FamilyName(family)},
        {"seed", seed},
        {"index", i},
        {"capture_height_m", h0},
        {"camera_position_m", {scene.camera_xz.x(), h0, scene.camera_xz.y()}},
        {"size", {options.width, options.height}}};
    if (assets) {
      nlohmann::json models = nlohmann::json::array();
      for (int e : std::set<int>(scene.models_used.begin(), scene.models_used.end())) {
        const CatalogueEntry& entry = assets->catalogue().entries()[static_cast<size_t>(e)];
        models.push_back({{"id", entry.id}, {"label", entry.label}});
      }
      meta["light_transport"] = {{"method", "path tracing, next-event estimation"},
                                 {"samples", options.path_samples},
                                 {"bounces", options.bounces}};
      meta["environment"] = scene.environment_name;
      meta["models"] = models;
      meta["film"] = {{"exposure_ev", film.exposure_ev},
                      {"white_balance",
                       {film.white_balance.x(), film.white_balance.y(), film.white_balance.z()}}};
      meta["camera_effects"] = effects.Describe();
    } else {
      meta["aa_samples"] = options.aa_samples;
    }
    meta["triangles"] = scene.num_triangles();
    meta["ground_instance"] = kGroundInstance;
    meta["depth"] = "radial distance from the camera centre, metres, float EXR; +inf = sky";
    meta["classes"] = classes;
    meta["views"] = views;
    WriteText(folder / "meta.json", meta.dump(2) + "\n");
    ++report.scenes;
  }
  if (assets) WriteCredits(options.output / "CREDITS.md", *assets, models_used, environments_used);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

std::vector<SynthSceneInfo> ListSynthScenes(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw Error(folder.string() + ": data set folder does not exist");
  std::vector<fs::path> metas;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_directory() && fs::exists(entry.path() / "meta.json")) {
      metas.push_back(entry.path() / "meta.json");
    }
  }
  std::sort(metas.begin(), metas.end());
  std::vector<SynthSceneInfo> scenes;
  for (const fs::path& meta_path : metas) {
    std::ifstream in(meta_path);
    nlohmann::json meta;
    try {
      in >> meta;
      SynthSceneInfo info;
      info.folder = meta_path.parent_path();
      info.generator = meta.value("generator", std::string(kSynthGeneratorVersion2));
      info.family = meta.at("family").get<std::string>();
      info.seed = meta.at("seed").get<uint64_t>();
      info.capture_height_m = meta.at("capture_height_m").get<double>();
      for (const auto& v : meta.at("views")) {
        const auto& position = v.at("camera_position_m");
        info.views.push_back(
            {v.at("name").get<std::string>(), v.at("shift_m").get<double>(),
             v.at("height_m").get<double>(),
             Eigen::Vector3d(position.at(0).get<double>(), position.at(1).get<double>(),
                             position.at(2).get<double>())});
      }
      scenes.push_back(std::move(info));
    } catch (const nlohmann::json::exception& e) {
      throw Error(meta_path.string() + ": not a valid scene description (" + e.what() + ")");
    }
  }
  if (scenes.empty())
    throw Error(folder.string() + ": no scene (no */meta.json) in the data set folder");
  return scenes;
}

}  // namespace eyelevel
