#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "eyelevel/synth/dataset.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/tools/parse.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

struct SynthArgs {
  int generator = 3;
  std::string family;
  int samples = 8;
  int bounces = 2;
  bool no_camera_effects = false;
  std::vector<std::string> catalogues;
  std::vector<std::string> hdris;
  std::optional<int> count;
  uint64_t seed = 0;
  std::string size = "1024x512";
  std::string shifts;
  std::string preset;
  std::string output;
  int aa_samples = 4;
  int ao_rays = 1;
  std::vector<std::string> textures;
};

}  // namespace

void RegisterSynthCommand(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Generate synthetic 360-degree scenes rendered at a capture height and at shifted heights "
      "(RGB, radial depth, labels, instances, disocclusion masks), for training and evaluation");
  cmd->add_option("--generator", args->generator,
                  "3: photoreal scenes (home, hall, yard; catalogue furniture, HDRI light, path "
                  "tracing, camera effects); 2: the procedural scenes of generator 2, byte for "
                  "byte (room, corridor, park, street)")
      ->check(CLI::IsMember({2, 3}))
      ->capture_default_str();
  cmd->add_option("--family", args->family,
                  "Scene family: home, hall, yard (generator 3), room, corridor, park, street "
                  "(generator 2), or mixed (default: home, or room with --generator 2)")
      ->check(
          CLI::IsMember({"home", "hall", "yard", "room", "corridor", "park", "street", "mixed"}));
  cmd->add_option("--count", args->count,
                  "Number of scenes (with --preset bench: scenes per family, default 10)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->seed, "Base seed; the same seed gives byte-identical files")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "Panorama size WxH (2:1)")->capture_default_str();
  cmd->add_option(
      "--shifts", args->shifts,
      "Camera shifts in metres besides the capture view (default -0.25,-0.10,0.10,0.25)");
  cmd->add_option("--preset", args->preset,
                  "bench: the fixed evaluation set (10 scenes per family, fixed seeds, never for "
                  "training); train: the training set (400 mixed scenes, other seeds)")
      ->check(CLI::IsMember({"bench", "train"}));
  cmd->add_option("--samples", args->samples, "Generator 3: paths per pixel (1..4096)")
      ->capture_default_str();
  cmd->add_option("--bounces", args->bounces,
                  "Generator 3: diffuse bounces after direct light (0..16)")
      ->capture_default_str();
  cmd->add_flag("--no-camera-effects", args->no_camera_effects,
                "Generator 3: plain film (fixed exposure and white balance, no sensor noise, "
                "vignetting, aberration, seams, tripod or JPEG)");
  cmd->add_option("--catalogue", args->catalogues,
                  "Generator 3: Sweet Home 3D furniture catalogues (.sh3f; default: those of "
                  "sweethome3d-furniture)")
      ->allow_extra_args(false);
  cmd->add_option("--hdri", args->hdris,
                  "Generator 3: environment HDRIs (EXR/HDR, 2:1; default: the world maps of "
                  "blender-data)")
      ->allow_extra_args(false);
  cmd->add_option("--aa", args->aa_samples,
                  "Generator 2: anti-aliasing samples per pixel (4, 9 or 16)")
      ->capture_default_str();
  cmd->add_option("--ao-rays", args->ao_rays,
                  "Generator 2: ambient-occlusion rays per colour sample")
      ->capture_default_str();
  cmd->add_option("--textures", args->textures,
                  "Folders of photographic textures (default: the Debian wallpaper package's)")
      ->allow_extra_args(false);
  cmd->add_option("-o,--output", args->output, "Data set folder (created if missing)")->required();
  cmd->callback([args] {
    SynthOptions options;
    if (args->preset == "bench") {
      options = BenchPreset(args->count.value_or(10), args->generator);
    } else if (args->preset == "train") {
      options = TrainPreset(args->count.value_or(400), args->generator);
    } else {
      options.generator = args->generator;
      if (args->family == "mixed") {
        options.families = MixedFamilies(args->generator);
      } else if (args->family.empty()) {
        options.families = {args->generator == 2 ? SceneFamily::kRoom : SceneFamily::kHome};
      } else {
        options.families = {ParseFamily(args->family)};
      }
      options.count = args->count.value_or(1);
      options.seed = args->seed;
    }
    const PixelSize size = ParsePixelSize(args->size, "--size");
    options.width = size.width;
    options.height = size.height;
    if (!args->shifts.empty()) options.shifts_m = ParseNumberList(args->shifts, "--shifts");
    options.aa_samples = args->aa_samples;
    options.ao_rays = args->ao_rays;
    options.path_samples = args->samples;
    options.bounces = args->bounces;
    options.camera_effects = !args->no_camera_effects;
    for (const std::string& c : args->catalogues) options.catalogues.emplace_back(c);
    for (const std::string& h : args->hdris) options.hdris.emplace_back(h);
    options.output = args->output;
    for (const std::string& t : args->textures) options.texture_folders.emplace_back(t);
    const SynthReport report = RunSynth(options);
    spdlog::info("wrote {} scenes, {} views to {} in {:.1f} s ({:.2f} views/s)", report.scenes,
                 report.views, options.output.string(), report.seconds,
                 report.views / std::max(1e-9, report.seconds));
  });
}

}  // namespace eyelevel
