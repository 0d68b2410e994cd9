// Speed of the synthetic data generator.
//   Generator 2: one 1024x512 view (4 AA samples, shadows, ambient occlusion) per family, and
//   whole scenes written to disk (views per second).
//   Generator 3: one path-traced view (8 paths per pixel, 2 bounces, next-event estimation,
//   denoising) per photoreal family at 512x256 and 1024x512, and the film + camera effects; and
//   whole photoreal scenes written to disk (views per second, scene building included).
// Run: build/bench/eyelevel_bench --benchmark_filter=Synth
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "eyelevel/synth/camera_effects.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/synth/families.h"
#include "eyelevel/synth/home_families.h"
#include "eyelevel/synth/path_tracer.h"
#include "eyelevel/synth/tracer.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/memory.h"

namespace eyelevel {
namespace {

const bool kAllocatorConfigured = (ConfigureMemoryAllocator(), true);

void BM_SynthRenderView(benchmark::State& state) {
  const SceneFamily family = kAllFamilies[state.range(0)];
  static const TextureLibrary textures = TextureLibrary::Load(TextureLibrary::DefaultFolders());
  const SynthScene scene = GenerateScene(family, 11, textures);
  const SceneTracer tracer(scene, textures);
  TraceOptions options;
  const Eigen::Vector3d eye(scene.camera_xz.x(), 1.5, scene.camera_xz.y());
  for (auto _ : state) {
    TracedView view = tracer.Render(eye, options);
    benchmark::DoNotOptimize(view.rgb.data());
  }
  state.SetLabel(FamilyName(family));
}
BENCHMARK(BM_SynthRenderView)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// Whole scenes: generate, trace 5 views (capture + 4 shifts), disocclusion masks, write PNG/EXR.
void BM_SynthScenesToDisk(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("eyelevel_synth_bench_" + std::to_string(getpid()));
  int views = 0;
  for (auto _ : state) {
    SynthOptions options;
    options.generator = 2;
    options.families = MixedFamilies(2);
    options.count = 4;
    options.output = dir;
    views += RunSynth(options).views;
  }
  std::filesystem::remove_all(dir);
  state.counters["views_per_s"] = benchmark::Counter(views, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthScenesToDisk)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

const SceneAssets& Assets() {
  static const SceneAssets assets = SceneAssets::Load();
  return assets;
}

// Args: family index into kPhotorealFamilies, panorama width.
void BM_SynthPathTraceView(benchmark::State& state) {
  const SceneFamily family = kPhotorealFamilies[state.range(0)];
  static const TextureLibrary textures = TextureLibrary::Load(TextureLibrary::DefaultFolders());
  const SynthScene scene = GeneratePhotorealScene(family, 11, textures, Assets());
  const SceneTracer tracer(scene, textures);
  const PathTracer path(tracer);
  PathTraceOptions options;
  options.width = static_cast<int>(state.range(1));
  options.height = options.width / 2;
  const Eigen::Vector3d eye(scene.camera_xz.x(), 1.5, scene.camera_xz.y());
  for (auto _ : state) {
    PathTracedView view = path.Render(eye, options);
    benchmark::DoNotOptimize(view.radiance.data());
  }
  state.counters["views_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = static_cast<double>(scene.num_triangles());
  state.SetLabel(FamilyName(family));
}
BENCHMARK(BM_SynthPathTraceView)
    ->ArgsProduct({{0, 1, 2}, {512, 1024}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Film and camera effects of one 1024x512 view (all effects on, JPEG included).
void BM_SynthCameraEffects(benchmark::State& state) {
  ImageF radiance(1024, 512, 3);
  for (size_t i = 0; i < radiance.values().size(); ++i) {
    radiance.values()[i] = 0.05f + 0.5f * static_cast<float>(i % 977) / 977.0f;
  }
  CameraEffects effects;
  effects.shot_noise = effects.read_noise = 0.002f;
  effects.vignetting = 0.3f;
  effects.aberration = 0.003f;
  effects.seam_width_deg = 4.0f;
  effects.seam_blur_px = 1.5f;
  effects.seam_shift_x_px = 1.0f;
  effects.tripod_mode = 1;
  effects.tripod_radius_deg = 15.0f;
  effects.jpeg_quality = 80;
  for (auto _ : state) {
    ImageF rgb = ApplyCameraEffects(DevelopFilm(radiance, FilmOptions{}), effects);
    benchmark::DoNotOptimize(rgb.data());
  }
}
BENCHMARK(BM_SynthCameraEffects)->Unit(benchmark::kMillisecond)->UseRealTime();

// Whole photoreal scenes (home, home, hall, yard) at 512x256, capture + 4 shifted views.
void BM_SynthPhotorealScenesToDisk(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("eyelevel_synth3_bench_" + std::to_string(getpid()));
  int views = 0;
  for (auto _ : state) {
    SynthOptions options;
    options.families = MixedFamilies(3);
    options.count = 4;
    options.width = 512;
    options.height = 256;
    options.output = dir;
    views += RunSynth(options).views;
  }
  std::filesystem::remove_all(dir);
  state.counters["views_per_s"] = benchmark::Counter(views, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthPhotorealScenesToDisk)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace
}  // namespace eyelevel
