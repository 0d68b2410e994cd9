#include "eyelevel/pipeline/ldi_pipeline.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "eyelevel/ldi/discontinuities.h"
#include "eyelevel/ldi/ldi_io.h"
#include "eyelevel/render/ldi_render.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/progress.h"
#include "eyelevel/util/timer.h"

namespace eyelevel {
namespace fs = std::filesystem;
namespace {

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// "eye_1410mm": the sweep view name of an eye height.
std::string SweepName(double eye_height_m) {
  char text[32];
  std::snprintf(text, sizeof(text), "eye_%04ldmm", std::lround(eye_height_m * 1000.0));
  return text;
}

}  // namespace

void LdiBuildRunOptions::Check() const {
  if (input.empty()) throw Error("no input panorama given");
  if (depth.empty()) throw Error("no depth map given (--depth)");
  if (output.empty()) throw Error("no output LDI folder given (-o)");
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
  build.Check();
}

LdiBuildReport RunLdiBuild(const LdiBuildRunOptions& options, const Inpainter* given) {
  const auto t0 = std::chrono::steady_clock::now();
  options.Check();
  CheckInputFile(options.input, "input panorama");
  CheckInputFile(options.depth, "depth map");
  const std::vector<fs::path> inputs_given{options.input, options.depth, options.labels,
                                           options.boundary};
  CheckOutputPath(options.output, inputs_given, OutputKind::kFolder);
  CheckLdiOutput(options.output);
  if (!options.edges_out.empty()) {
    if (LowerExtension(options.edges_out) != ".png") {
      throw Error(options.edges_out.string() + ": the edge map must be a .png file");
    }
    CheckOutputPath(options.edges_out, inputs_given);
  }
  AdaptInputs inputs = LoadAdaptInputs(options.input, options.depth, options.depth_read);
  inputs.labels =
      LoadAdaptLabels(options.labels, inputs.color.rgb.width(), inputs.color.rgb.height());
  inputs.boundary =
      LoadBoundaryMap(options.boundary, inputs.color.rgb.width(), inputs.color.rgb.height());
  const ImageF* boundary = inputs.boundary.empty() ? nullptr : &inputs.boundary;
  std::unique_ptr<Inpainter> loaded;
  if (!given) {
    InpainterOptions inpainter_options;
    inpainter_options.models_dir = options.models_dir;
    loaded = MakeInpainter(options.inpainter, inpainter_options);
  }
  const Inpainter* inpainter = given ? given : loaded.get();
  LdiBuildReport report;
  const Ldi ldi = [&] {
    ScopedTimer timer("build LDI (" + std::string(inpainter->name()) + ")");
    return BuildLdi(inputs.color, inputs.depth, inputs.labels.empty() ? nullptr : &inputs.labels,
                    nullptr, *inpainter, options.build, &report.stats, boundary);
  }();
  LdiMetadata meta;
  meta.source = options.input.string();
  meta.capture_height_m = options.capture_height_m;
  meta.inpainter = std::string(inpainter->name());
  meta.max_shift_m = options.build.max_shift_m;
  {
    ScopedTimer timer("save LDI");
    SaveLdi(options.output, ldi, meta);
  }
  if (!options.edges_out.empty()) {
    const Discontinuities disc =
        FindDiscontinuities(inputs.depth, inputs.labels.empty() ? nullptr : &inputs.labels, nullptr,
                            options.build.discontinuities, boundary);
    const int w = ldi.width(), h = ldi.height();
    ImageU8 map(w, h, 1, 0);
    for (size_t i = static_cast<size_t>(w) * h; i < ldi.num_samples(); ++i) {
      map.at(ldi.sample(i).x, ldi.sample(i).y) = 64;
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (disc.edge_id.at(x, y) >= 0) {
          map.at(x, y) = 255;
        } else if (disc.cuts.at(x, y) != 0 && map.at(x, y) == 0) {
          map.at(x, y) = 128;
        }
      }
    }
    WriteLabels(options.edges_out, map);
  }
  report.layers = ldi.num_layers();
  report.samples = ldi.num_samples();
  report.seconds = SecondsSince(t0);
  return report;
}

EyeHeightSweep EyeHeightSweep::Parse(const std::string& text) {
  EyeHeightSweep sweep;
  double values[3];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf:%lf%c", &values[0], &values[1], &values[2], &tail) != 3) {
    throw Error("--sweep must be FIRST:LAST:STEP in metres (e.g. 1.41:1.90:0.01), got '" + text +
                "'");
  }
  sweep.first_m = values[0];
  sweep.last_m = values[1];
  sweep.step_m = values[2];
  if (!(sweep.first_m > 0.0) || !(sweep.last_m >= sweep.first_m) || !(sweep.step_m > 0.0)) {
    throw Error("--sweep " + text + ": needs 0 < FIRST <= LAST and STEP > 0");
  }
  if ((sweep.last_m - sweep.first_m) / sweep.step_m > 10000.0) {
    throw Error("--sweep " + text + ": more than 10000 views");
  }
  return sweep;
}

std::vector<double> EyeHeightSweep::Heights() const {
  std::vector<double> heights;
  const int n = static_cast<int>(std::floor((last_m - first_m) / step_m + 1e-9));
  for (int i = 0; i <= n; ++i) heights.push_back(first_m + i * step_m);
  return heights;
}

void LdiRenderRunOptions::Check() const {
  if (ldi.empty()) throw Error("no LDI folder given");
  const int given = shift_m.has_value() + eye_height_m.has_value() + sweep.has_value();
  if (given != 1) {
    throw Error("give exactly one of --shift-m, --eye-height-m or --sweep");
  }
  if (sweep) {
    if (sweep_dir.empty()) throw Error("--sweep needs an output folder (-o DIR)");
    if (sweep_format != "png" && sweep_format != "jpg" && sweep_format != "exr") {
      throw Error("--format must be png, jpg or exr");
    }
    if (!views.hole_mask_out.empty() || !views.depth_out.empty()) {
      throw Error("--hole-mask-out and --depth-out apply to single renders, not --sweep");
    }
  } else if (views.output.empty()) {
    throw Error("no output panorama given (-o)");
  }
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
  if (eye_height_m) CheckHeight(*eye_height_m, "--eye-height-m");
  if (shift_m) CheckEyeShift(*shift_m);
  if ((views.width == 0) != (views.height == 0) || views.width != 2 * views.height) {
    if (views.width != 0) throw Error("--size must be WxH and 2:1");
  }
  for (const PerspectiveCamera& camera : views.perspectives) camera.Check();
  if (views.stereo) {
    CheckStereoOutputs(*views.stereo, views.ipd_m, views.perspectives,
                       sweep ? "." + sweep_format : LowerExtension(views.output));
  }
  CheckCubemapOutputs(views.cubemap, views.face_size, views.width, views.stereo);
}

LdiRenderReport RunLdiRender(const LdiRenderRunOptions& options) {
  options.Check();
  LdiRenderReport report;
  auto t0 = std::chrono::steady_clock::now();
  LdiMetadata meta;
  const Ldi ldi = LoadLdi(options.ldi, &meta);
  report.load_seconds = SecondsSince(t0);
  const std::optional<double> capture =
      options.capture_height_m ? options.capture_height_m : meta.capture_height_m;
  if ((options.eye_height_m || options.sweep) && !capture) {
    throw Error(options.ldi.string() +
                ": the capture height is unknown; pass --capture-height-m (or build the LDI with "
                "it)");
  }
  // (shift, outputs) of every render.
  std::vector<std::pair<double, ViewOutputs>> jobs;
  if (options.sweep) {
    CheckOutputPath(options.sweep_dir, {options.ldi}, OutputKind::kFolder);
    for (const double eye : options.sweep->Heights()) CheckEyeShift(eye - *capture);
    std::error_code ec;
    fs::create_directories(options.sweep_dir, ec);
    if (!fs::is_directory(options.sweep_dir)) {
      throw Error(options.sweep_dir.string() + ": cannot create the output folder");
    }
    for (const double eye : options.sweep->Heights()) {
      ViewOutputs v = options.views;
      v.output = options.sweep_dir / (SweepName(eye) + "." + options.sweep_format);
      jobs.emplace_back(eye - *capture, v);
    }
  } else {
    const double shift = options.shift_m ? *options.shift_m : *options.eye_height_m - *capture;
    CheckEyeShift(shift);
    jobs.emplace_back(shift, options.views);
  }
  // Every panorama carries Photo Sphere XMP, and the source's EXIF, ICC and pose when the file
  // the LDI was built from is still there.
  PanoOutputMetadata pano;
  std::error_code ec;
  if (!meta.source.empty() && fs::is_regular_file(meta.source, ec)) {
    pano.source = meta.source;
    pano.pose = ReadPanoPoseIfAny(meta.source);
  }
  pano.capture_height_m = capture;
  pano.method = "ldi (" + meta.inpainter + ")";
  if (options.views.stereo) {
    pano.stereo_layout = StereoLayoutName(*options.views.stereo);
    pano.ipd_m = options.views.ipd_m;
  }
  for (auto& [shift, v] : jobs) {
    v.metadata = pano;
    v.metadata->shift_m = shift;
    if (capture) v.metadata->eye_height_m = *capture + shift;
  }
  for (const auto& [shift, v] : jobs) {
    if (std::abs(shift) > meta.max_shift_m + 1e-9 && meta.max_shift_m > 0.0) {
      spdlog::warn(
          "shift {:+.3f} m is beyond the {:.2f} m the LDI's hidden layers were built for: "
          "expect holes filled by interpolation",
          shift, meta.max_shift_m);
      break;
    }
  }
  Progress progress("ldi render", static_cast<int64_t>(jobs.size()));
  LdiRenderResult result;  // Every height renders into the same buffers.
  for (const auto& [shift, v] : jobs) {
    for (const fs::path* out : {&v.output, &v.hole_mask_out, &v.depth_out}) {
      if (out->empty()) continue;
      for (const fs::path& file : PanoramaFiles(*out, v.cubemap))
        CheckOutputPath(file, {options.ldi});
    }
    if (v.stereo) {
      StereoRenderOptions render;
      render.shift_m = shift;
      render.ipd_m = v.ipd_m;
      t0 = std::chrono::steady_clock::now();
      const StereoRenderResult stereo = RenderLdiStereo(ldi, render);
      report.render_seconds += SecondsSince(t0);
      ++report.renders;
      ViewOutputs packed = v;
      packed.width = packed.height = 0;  // PackStereoView resizes each eye.
      WriteAdaptedView(PackStereoView(stereo, *v.stereo, v.width, v.height), ldi.encoding(), packed,
                       &report.written);
      progress.Advance();
      continue;
    }
    LdiRenderOptions render;
    render.shift_m = shift;
    t0 = std::chrono::steady_clock::now();
    RenderLdi(ldi, render, result);
    report.render_seconds += SecondsSince(t0);
    ++report.renders;
    AdaptedView view{std::move(result.color), std::move(result.depth), std::move(result.hole_mask)};
    WriteAdaptedView(view, ldi.encoding(), v, &report.written);
    result.color = std::move(view.color);
    result.depth = std::move(view.depth);
    result.hole_mask = std::move(view.hole_mask);
    progress.Advance();
  }
  return report;
}

}  // namespace eyelevel
