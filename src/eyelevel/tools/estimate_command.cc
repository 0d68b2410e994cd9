// `eyelevel estimate`: depth and semantic labels of a panorama from the multitask network.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eyelevel/depth/estimator.h"
#include "eyelevel/image/io.h"
#include "eyelevel/nn/depth_inference.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/timer.h"

namespace eyelevel {
namespace {

struct EstimateArgs {
  std::vector<std::filesystem::path> inputs;
  std::string input, output, labels_out, boundary_out, models, weights;
  bool no_snap = false;
  std::optional<double> capture_height_m;
  BatchArgs batch;
};

// Estimates one panorama (a.input) into a.output and the other outputs a asks for, with
// `network` when it is loaded already (a batch), else with the one a names.
void RunEstimate(const EstimateArgs& a, std::shared_ptr<const DepthNetwork> network = nullptr) {
  ScopedTimer total("estimate");
  CheckInputFile(a.input, "input panorama");
  if (LowerExtension(a.output) != ".exr") {
    throw Error(a.output + ": depth output must be an .exr file (float metres)");
  }
  if (!a.labels_out.empty() && LowerExtension(a.labels_out) != ".png") {
    throw Error(a.labels_out + ": labels output must be a .png file");
  }
  CheckOutputPath(a.output, {a.input});
  if (!a.boundary_out.empty() && LowerExtension(a.boundary_out) != ".png") {
    throw Error(a.boundary_out + ": boundary output must be a .png file");
  }
  if (!a.labels_out.empty()) CheckOutputPath(a.labels_out, {a.input, a.output});
  if (!a.boundary_out.empty()) {
    CheckOutputPath(a.boundary_out, {a.input, a.output});
    if (a.boundary_out == a.labels_out) throw Error(a.boundary_out + ": given as two outputs");
  }
  const ColorImage color = ReadColor(a.input);
  const int w = color.rgb.width(), h = color.rgb.height();
  if (w != 2 * h) {
    throw Error(a.input + ": panorama is " + std::to_string(w) + "x" + std::to_string(h) +
                ", not 2:1 (an equirectangular 360 image is twice as wide as it is high)");
  }
  if (!network) network = LoadDepthNetwork(a.weights, a.models);
  DepthEstimateOptions options;
  options.capture_height_m = a.capture_height_m;
  options.snap_boundaries = !a.no_snap;
  if (!a.boundary_out.empty() && !network->has_boundary()) {
    throw Error(a.boundary_out + ": this depth network has no boundary head (a v1 weight file)");
  }
  const DepthEstimate e = EstimateDepth(NetworkInput(color), *network, options);
  WriteDepth(a.output, e.depth);
  if (!a.labels_out.empty()) WriteLabels(a.labels_out, e.labels);
  if (!a.boundary_out.empty()) {
    ImageU8 probability(w, h, 1);
    for (size_t i = 0; i < probability.num_pixels(); ++i) {
      probability.data()[i] =
          static_cast<uint8_t>(std::lround(std::clamp(e.boundary.data()[i], 0.0f, 1.0f) * 255.0f));
    }
    WriteLabels(a.boundary_out, probability);  // Any 8-bit single-channel PNG.
  }
  if (network->has_boundary()) {
    spdlog::info("boundary head: {} band pixels, {} snapped to one side ({} by the colour edge)",
                 e.snap.band_pixels, e.snap.snapped_pixels, e.snap.color_decided);
  }
  if (e.floor) {
    spdlog::info(
        "floor fit: camera {:.3f} (network units) above the floor, pitch {:+.1f}, roll "
        "{:+.1f} deg, {} of {} samples on the plane",
        e.floor->camera_height, e.floor->pitch_deg, e.floor->roll_deg, e.floor->inliers,
        e.floor->samples);
  }
  if (a.capture_height_m) {
    spdlog::info("depth scaled x{:.3f} so the floor is {:.2f} m below the camera", e.scale,
                 *a.capture_height_m);
  } else {
    spdlog::info(
        "depth in the network's own metric scale (pass --capture-height-m to scale it "
        "by the floor)");
  }
  spdlog::info("estimated {}x{} depth ({} network at {}x{}, {:.0f} ms) -> {}", w, h,
               network->branches(), network->input_width(), network->input_height(), e.network_ms,
               a.output);
}

// `estimate` of many panoramas: the network loads once; the depth is named by --name and the
// labels and boundary maps by the --labels-out and --boundary-out templates, all in the output
// folder.
void RunEstimateBatch(EstimateArgs& a) {
  RefuseSingleOutput(a.output);
  BatchOptions& batch = a.batch.options;
  batch.inputs = a.inputs;
  batch.Check();
  const std::vector<std::filesystem::path> files = ExpandBatchInputs(batch.inputs, batch.recursive);
  const BatchNameFields fields;
  const std::string name_template =
      batch.name_template.empty() ? "{stem}_depth.exr" : batch.name_template;
  std::shared_ptr<const DepthNetwork> network;
  // The side outputs of one item, from their templates.
  auto side_outputs = [&](const BatchItem& item) {
    EstimateArgs one = a;
    one.input = item.input.string();
    one.output = item.output.string();
    if (!a.labels_out.empty()) {
      one.labels_out =
          (batch.output_dir / BatchOutputName(item.input, a.labels_out, fields)).string();
    }
    if (!a.boundary_out.empty()) {
      one.boundary_out =
          (batch.output_dir / BatchOutputName(item.input, a.boundary_out, fields)).string();
    }
    return one;
  };
  BatchJob job;
  job.already_done = [&](const BatchItem& item) {
    const EstimateArgs one = side_outputs(item);
    std::vector<std::filesystem::path> outputs = {one.output};
    if (!one.labels_out.empty()) outputs.emplace_back(one.labels_out);
    if (!one.boundary_out.empty()) outputs.emplace_back(one.boundary_out);
    std::error_code ec;
    for (const auto& output : outputs) {
      if (!std::filesystem::is_regular_file(output, ec)) return false;
    }
    return OutputsNewerThan(item.input, outputs);
  };
  job.run = [&](BatchItem& item, const AdaptStageCallback& on_stage) {
    const EstimateArgs one = side_outputs(item);
    if (!network) {
      on_stage("load the network", 0.1);
      network = LoadDepthNetwork(a.weights, a.models);
    }
    on_stage("estimate", 0.2);
    RunEstimate(one, network);
  };
  FinishBatch(RunBatch(files, batch, name_template, fields, job), a.batch, "panoramas");
}

}  // namespace

void RegisterEstimateCommand(CLI::App& app) {
  auto a = std::make_shared<EstimateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "estimate",
      "Estimate radial depth (metres) and semantic labels of a panorama with the multitask "
      "network (equirect + cubemap branches), upsampled edge-aware to the input size.\n"
      "Example: eyelevel estimate pano.jpg -o depth.exr --labels-out labels.png "
      "--capture-height-m 1.40\n"
      "Many panoramas: eyelevel estimate a.jpg photos/ --output-dir depths/ --labels-out "
      "'{stem}_labels.png' (the network loads once; exit code 1 when any failed)");
  cmd->add_option("input", a->inputs,
                  "Equirect panorama (2:1): PNG, JPEG, WebP, TIFF, EXR or HDR; with --output-dir "
                  "any number of panoramas and folders")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Depth map to write (float EXR, radial metres; one input)");
  cmd->add_option("--labels-out", a->labels_out,
                  "Also write the semantic labels (uint8 PNG, DESIGN.md classes); in a batch a "
                  "name template like --name, e.g. {stem}_labels.png");
  cmd->add_option("--boundary-out", a->boundary_out,
                  "Also write the occlusion-boundary probability (8-bit grey PNG, 255 = 1; "
                  "network v2 only); in a batch a name template like --name");
  AddBatchOptions(cmd, a->batch,
                  "depth file name template with {stem} (input name without extension); default "
                  "{stem}_depth.exr",
                  "also take the panoramas in the subfolders of folder inputs",
                  "redo outputs that are already done (by default a panorama whose outputs all "
                  "exist and are newer than it is skipped)");
  cmd->add_flag("--no-snap", a->no_snap,
                "Network v2: keep the network's depth at its boundaries as it is, instead of "
                "snapping each blurred edge to a step on the image's edge");
  cmd->add_option("--capture-height-m", a->capture_height_m,
                  "Camera height above the floor in metres: scale the depth so the floor fitted "
                  "to the pixels labelled floor lies this far below the camera (default: the "
                  "network's own metric scale)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--models", a->models, "Folder with depth_net.pt (default: the shipped models/)");
  cmd->add_option("--weights", a->weights, "A depth network weight file (overrides --models)");
  cmd->callback([a] {
    if (IsBatch(a->batch, a->inputs, a->output)) return RunEstimateBatch(*a);
    RefuseBatchOptions(a->batch);
    if (a->output.empty()) throw Error("no output depth map given (-o)");
    a->input = a->inputs.front().string();
    RunEstimate(*a);
  });
}

}  // namespace eyelevel
