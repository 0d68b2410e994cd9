// Speed and size of the glTF export of an LDI at 1024x512 (a generated furnished room, the same
// capture as ldi_bench.cc): mesh construction with and without merging planar cells, and the
// whole export (mesh + PNG textures + .glb + manifest). Triangle counts are reported as counters.
// Run: build/bench/eyelevel_bench --benchmark_filter=Mesh\|Export
#include <benchmark/benchmark.h>

#include <memory>

#include "bench/bench_scenes.h"

#include "eyelevel/export/gltf_export.h"
#include "eyelevel/export/ldi_mesh.h"
#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/temp_dir.h"

namespace eyelevel {
namespace {

constexpr double kCaptureHeightM = bench::kRoomCaptureHeightM;

const Ldi& RoomLdi() {
  static const Ldi ldi = [] {
    const TracedView& view = bench::RoomCapture();
    const std::unique_ptr<Inpainter> inpainter = MakeInpainter(InpainterKind::kDiffusion, {});
    return BuildLdi({view.rgb, ColorEncoding::kSrgb}, view.depth, &view.labels, &view.instances,
                    *inpainter, {});
  }();
  return ldi;
}

// Mesh of the LDI; argument: simplification tolerance in thousandths of a degree (0 = none).
void BM_BuildLdiMesh(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const Ldi& ldi = RoomLdi();
  LdiMeshOptions options;
  options.capture_height_m = kCaptureHeightM;
  options.simplify_tolerance_deg = static_cast<double>(state.range(0)) / 1000.0;
  int64_t triangles = 0, full = 0;
  for (auto _ : state) {
    const LdiMesh mesh = BuildLdiMesh(ldi, options);
    triangles = mesh.num_triangles();
    full = mesh.full_resolution_triangles;
    benchmark::DoNotOptimize(mesh.layers.data());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["full_res_triangles"] = static_cast<double>(full);
}
BENCHMARK(BM_BuildLdiMesh)->Arg(0)->Arg(88)->Arg(352)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole `eyelevel export` after loading: mesh, PNG textures, .glb and manifest on disk.
void BM_ExportGlb(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const Ldi& ldi = RoomLdi();
  TempDir dir;
  LdiMetadata metadata;
  metadata.capture_height_m = kCaptureHeightM;
  GltfExportOptions options;
  options.output = dir.path() / "room.glb";
  GltfExportReport report;
  for (auto _ : state) report = ExportLdiGltf(ldi, metadata, options);
  state.counters["triangles"] = static_cast<double>(report.triangles);
  state.counters["MB"] = static_cast<double>(report.glb_bytes) / 1e6;
}
BENCHMARK(BM_ExportGlb)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace eyelevel
