// Speed of the LDI stages at 1024x512 on a synthetic furnished room (semantic labels and
// instances from the generator): build (edges + regions + inpainting + merge) per inpainter, and
// rendering one more eye height from a built LDI. Peak memory: run one filter at a time under
// /usr/bin/time -v.
// Run: build/bench/eyelevel_bench --benchmark_filter=Ldi
#include <benchmark/benchmark.h>

#include <memory>

#include "bench/bench_scenes.h"

#include "eyelevel/inpaint/inpainter.h"
#include "eyelevel/ldi/builder.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/memory.h"

namespace eyelevel {
namespace {

const bool kAllocatorConfigured = (ConfigureMemoryAllocator(), true);

using bench::RoomCapture;

const InpainterKind kKinds[] = {InpainterKind::kDiffusion, InpainterKind::kExemplar,
                                InpainterKind::kLearned};

// Build + inpaint + render one shifted view: what `eyelevel adapt --method ldi` computes.
void BM_LdiBuildAndRender(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const TracedView& view = RoomCapture();
  const InpainterKind kind = kKinds[state.range(0)];
  const std::unique_ptr<Inpainter> inpainter = MakeInpainter(kind, {});
  LdiBuildStats stats;
  for (auto _ : state) {
    const Ldi ldi = BuildLdi({view.rgb, ColorEncoding::kSrgb}, view.depth, &view.labels,
                             &view.instances, *inpainter, {}, &stats);
    LdiRenderOptions render;
    render.shift_m = 0.25;
    LdiRenderResult result = RenderLdi(ldi, render);
    benchmark::DoNotOptimize(result.color.data());
  }
  state.counters["edges"] = stats.edges;
  state.counters["regions"] = stats.regions;
  state.counters["inpaint_ms"] = stats.inpaint_depth_ms + stats.inpaint_color_ms;
  state.SetLabel(std::string(InpainterKindName(kind)));
}
BENCHMARK(BM_LdiBuildAndRender)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One more eye height from an LDI already built (the --sweep inner loop).
void BM_LdiRender(benchmark::State& state) {
  SetVerbosity(Verbosity::kQuiet);
  const TracedView& view = RoomCapture();
  const std::unique_ptr<Inpainter> inpainter = MakeInpainter(InpainterKind::kDiffusion, {});
  const Ldi ldi = BuildLdi({view.rgb, ColorEncoding::kSrgb}, view.depth, &view.labels,
                           &view.instances, *inpainter, {});
  double shift = -0.25;
  LdiRenderResult result;  // Reused, as `ldi render --sweep` does.
  for (auto _ : state) {
    LdiRenderOptions render;
    render.shift_m = shift;
    shift = shift > 0.25 ? -0.25 : shift + 0.01;
    RenderLdi(ldi, render, result);
    benchmark::DoNotOptimize(result.color.data());
  }
  state.counters["samples"] = static_cast<double>(ldi.num_samples());
  state.counters["layers"] = ldi.num_layers();
}
BENCHMARK(BM_LdiRender)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace eyelevel
