// The synthetic multi-height data set on disk: for each scene a folder with one sub-folder per
// camera height (rgb.png, depth.exr, labels.png, instances.png, and disocclusion.png for the
// shifted views) and meta.json. Written by `eyelevel synth`, read by `eyelevel eval` and the
// training loaders. The same options give byte-identical files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "eyelevel/image/image.h"
#include "eyelevel/synth/families.h"

namespace eyelevel {

// Version of the generator; bumped whenever the same seed would give different files.
// Generator 3 (photoreal families, path tracing, film and camera effects) is the default;
// generator 2 (procedural families, ambient occlusion and point lights) is kept byte for byte,
// to reproduce the data the shipped networks were trained on.
constexpr const char* kSynthGeneratorVersion = "eyelevel-synth 3";
constexpr const char* kSynthGeneratorVersion2 = "eyelevel-synth 2";

struct SynthOptions {
  int generator = 3;  // 3: photoreal (home, hall, yard); 2: procedural (room ... street).
  std::vector<SceneFamily> families = {SceneFamily::kHome};  // Cycled over the scenes.
  int count = 1;                                             // Number of scenes.
  uint64_t seed = 0;                                         // Base seed; scene i derives its own.
  int width = 1024;                                          // Panorama size (2:1).
  int height = 512;
  std::vector<double> shifts_m = {-0.25, -0.10, 0.10, 0.25};  // Views besides the capture.
  double min_capture_height_m = 1.2;                          // Capture height drawn in [min, max].
  double max_capture_height_m = 1.7;
  int aa_samples = 4;          // Generator 2: colour samples per pixel.
  int ao_rays = 1;             // Generator 2: ambient-occlusion rays per colour sample.
  int path_samples = 8;        // Generator 3: paths per pixel.
  int bounces = 2;             // Generator 3: diffuse bounces after direct light.
  bool camera_effects = true;  // Generator 3: film and camera effects on rgb.png.
  std::vector<std::filesystem::path> catalogues;  // Generator 3: .sh3f files; empty = defaults.
  std::vector<std::filesystem::path> hdris;       // Generator 3: HDRIs; empty = defaults.
  std::filesystem::path output;                   // Data set folder (created if missing).
  std::vector<std::filesystem::path> texture_folders;  // Photo textures; empty = defaults.

  void Check() const;
};

// The fixed evaluation set (10 scenes per family, fixed seeds, shifts +-0.10 and +-0.25): never
// used for training. `count_per_family` < 10 makes a reduced set with the same first scenes.
// Generator 3: home, hall, yard; generator 2: room, corridor, park, street.
SynthOptions BenchPreset(int count_per_family = 10, int generator = 3);

// The training set (mixed families, seeds disjoint from the bench set).
SynthOptions TrainPreset(int count = 400, int generator = 3);

// The families "mixed" stands for: home, home, hall, yard (generator 3; indoor scenes are what
// people photograph most) or room, corridor, park, street (generator 2).
std::vector<SceneFamily> MixedFamilies(int generator);

struct SynthReport {
  int scenes = 0;
  int views = 0;
  double seconds = 0.0;
};

// Generates and writes the data set. Progress on the terminal; throws Error on I/O problems.
SynthReport RunSynth(const SynthOptions& options);

// One view of a scene as stored on disk.
struct SynthViewInfo {
  std::string name;                                             // Sub-folder name, e.g. "h+0.25".
  double shift_m = 0.0;                                         // Relative to the capture height.
  double height_m = 0.0;                                        // Camera height above the ground.
  Eigen::Vector3d camera_position_m = Eigen::Vector3d::Zero();  // World frame, ground at y = 0.
};

struct SynthSceneInfo {
  std::filesystem::path folder;
  std::string generator;  // meta.json "generator", e.g. "eyelevel-synth 3".
  std::string family;
  uint64_t seed = 0;
  double capture_height_m = 0.0;
  std::vector<SynthViewInfo> views;  // The capture view (shift 0) first.

  // The view with this shift (within 1 mm), if present.
  std::optional<SynthViewInfo> View(double shift_m) const;
};

// Lists the scenes of a data set folder (sorted by folder name), reading every meta.json.
std::vector<SynthSceneInfo> ListSynthScenes(const std::filesystem::path& folder);

// The seed of scene `index` of a data set with base seed `base` (a hash of both).
uint64_t SceneSeed(uint64_t base, int index);

// Name of the view folder for a shift: "h+0.25", "h-0.10", "h+0.00".
std::string ViewFolderName(double shift_m);

}  // namespace eyelevel
