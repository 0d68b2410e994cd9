// `eyelevel eval`: scores view synthesis on `eyelevel synth` data (`eval DATASET`), and with the
// subcommands `eval depth` and `eval pairs` on data from outside the generator
// (pipeline/eval_external.h).

#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "eyelevel/pipeline/eval.h"
#include "eyelevel/pipeline/eval_external.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/tools/parse.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {

struct EvalArgs {
  EvalOptions options;
  std::string shifts = "-0.25,0.25";
  std::string methods = "identity,parallax";
};

// `eval depth` / `eval pairs` options fall through to `eval` when unknown to them: refuse those of
// `eval DATASET`, which would otherwise be ignored.
void RejectDatasetOptions(const CLI::App& eval, const std::string& subcommand) {
  const std::string where = "eval " + subcommand;
  for (const CLI::Option* option : eval.get_options()) {
    if (option->count() == 0) continue;
    if (option->get_name() == "dataset") {
      throw CLI::ValidationError(where, "unexpected argument '" + option->as<std::string>() +
                                            "' (" + where + " takes one folder)");
    }
    throw CLI::ValidationError(
        where, option->get_name() + " is an option of eval DATASET, not of " + where);
  }
}

struct DepthEvalArgs {
  DepthEvalOptions options;
  std::string units;                 // Empty = from each file's name.
  std::vector<std::string> heights;  // "H" or "NAME=H", repeatable.
};

// Fills options.capture_height_m / capture_heights_m from the --capture-height-m values.
void ParseCaptureHeights(const std::vector<std::string>& values, DepthEvalOptions& options) {
  for (const std::string& value : values) {
    const size_t eq = value.rfind('=');
    const std::string name = eq == std::string::npos ? std::string() : value.substr(0, eq);
    const std::string number = eq == std::string::npos ? value : value.substr(eq + 1);
    std::vector<double> parsed;
    try {
      parsed = ParseNumberList(number, "--capture-height-m");
    } catch (const Error&) {
      // Not a number: reported below with the expected forms.
    }
    if (parsed.size() != 1 || (eq != std::string::npos && name.empty())) {
      throw Error("--capture-height-m '" + value +
                  "': expected H or NAME=H in metres, e.g. 1.30 or mp3d_render=1.30");
    }
    if (eq == std::string::npos) {
      if (options.capture_height_m) throw Error("--capture-height-m H given twice");
      options.capture_height_m = parsed[0];
    } else if (!options.capture_heights_m.emplace(name, parsed[0]).second) {
      throw Error("--capture-height-m " + name + "=H given twice");
    }
  }
}

void RegisterEvalDepthCommand(CLI::App& eval) {
  auto args = std::make_shared<DepthEvalArgs>();
  CLI::App* cmd = eval.add_subcommand(
      "depth",
      "Score the depth network on panoramas with true depth: every NAME_rgb.{png,jpg,jpeg,exr,hdr} "
      "of DIR with its NAME_depth*.{exr,png,tif,tiff}. Reports AbsRel, RMSE, RMSE log and "
      "d<1.25^k of the network's depth (its own metric scale) raw and median-aligned (estimate x "
      "median(truth) / median(estimate)); every valid pixel weighs the same. Depth units come "
      "from the file name: NAME_depth.exr (float, metres), NAME_depth_mm.png (1 mm, 0 invalid; "
      "Structured3D), NAME_depth_stanford.png (1/512 m, 0 and 65535 invalid; Stanford2D3D), "
      "NAME_depth_matterport.png (1/4000 m, 0 invalid; Matterport3D), NAME_depth_relative.png "
      "(unknown units: only the median-aligned metrics are meaningful), or from --units. With a "
      "camera height, also the floor-fit scale error. Writes OUT/report.md (printed), "
      "OUT/report.json and OUT/NAME_est_depth.exr.\n"
      "Example: eyelevel eval depth ../shared/data/real-depth -o out/real-depth "
      "--capture-height-m mp3d_render=1.30");
  cmd->add_option("folder", args->options.folder, "Folder of panoramas with true depth")
      ->required();
  cmd->add_option("-o,--output", args->options.output,
                  "Report folder (created if missing; not inside the input folder)")
      ->required();
  cmd->add_option("--weights", args->options.weights,
                  "Depth network weight file (default: models/depth_net.pt)");
  cmd->add_option("--units", args->units,
                  "Units of every integer depth file, overriding the name suffixes: mm, stanford, "
                  "matterport or relative (float files are metres unless relative)")
      ->check(CLI::IsMember({"mm", "stanford", "matterport", "relative"}));
  // --max-depth and --capture-height-m are checked by the options' Check(), not by
  // CLI::PositiveNumber, whose message spells out the largest double in 300 digits.
  cmd->add_option("--max-depth", args->options.max_depth_m,
                  "True depth at or above this many metres is invalid and left out (e.g. "
                  "Matterport3D's 1e10 marker); not applied to relative depth")
      ->capture_default_str();
  cmd->add_option("--capture-height-m", args->heights,
                  "Camera height above the floor in metres, as NAME=H for one panorama "
                  "(repeatable) or H for every metric one: also estimate the depth scaled by the "
                  "floor fit (as adapt --capture-height-m) and report |fitted scale / ideal scale "
                  "- 1|, the ideal scale being median(truth) / median(network depth)")
      ->allow_extra_args(false)
      ->take_all();
  cmd->callback([args, &eval] {
    RejectDatasetOptions(eval, "depth");
    DepthEvalOptions& options = args->options;
    if (!args->units.empty()) options.units = ParseDepthConvention(args->units);
    ParseCaptureHeights(args->heights, options);
    const DepthEvalResult result = RunDepthEval(options);
    std::printf("%s", FormatDepthEvalMarkdown(result, options).c_str());
    std::fflush(stdout);
    spdlog::info("scored {} panoramas in {:.1f} s; wrote {}/report.md and report.json",
                 result.panoramas.size(), result.seconds, options.output.string());
  });
}

void RegisterEvalPairsCommand(CLI::App& eval) {
  auto options = std::make_shared<PairsEvalOptions>();
  CLI::App* cmd = eval.add_subcommand(
      "pairs",
      "Score eye-height adaptation on two-height panorama pairs: every NAME_top.png of DIR "
      "(.jpg, .jpeg, .exr, .hdr too) with its NAME_bottom.png, the bottom camera below the top "
      "one. The top image is adapted by --shift-m and scored against the bottom one (PSNR, SSIM, "
      "WS-PSNR, as eyelevel compare) for: identity (the top image itself), row-shift (the whole "
      "image moved by the number of rows that scores best against the bottom image, an oracle; "
      "rows shifted in repeat the edge row), parallax (adapt --method parallax) and ldi (adapt), "
      "on depth the network estimates from the top image. Writes OUT/report.md (printed), "
      "OUT/report.json, OUT/NAME_parallax.png and OUT/NAME_ldi.png.\n"
      "Example: eyelevel eval pairs ../shared/data/real-pairs -o out/real-pairs");
  cmd->add_option("folder", options->folder, "Folder of two-height pairs")->required();
  cmd->add_option("-o,--output", options->output,
                  "Report folder (created if missing; not inside the input folder)")
      ->required();
  cmd->add_option("--shift-m", options->shift_m,
                  "Eye shift from the top camera to the bottom one, metres (negative = down)")
      ->capture_default_str();
  cmd->add_option("--weights", options->weights,
                  "Depth network weight file (default: models/depth_net.pt)");
  cmd->add_option("--max-row-shift", options->max_row_shift,
                  "Row-shift baseline: try every whole-image shift of up to this many rows either "
                  "way")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  // Checked by PairsEvalOptions::Check (see --max-depth of eval depth).
  cmd->add_option("--capture-height-m", options->capture_height_m,
                  "Camera height of the top images above the floor, metres: scale the estimated "
                  "depth by the floor fit (as adapt --capture-height-m; a failed fit falls back to "
                  "the network's scale, with a warning); default: the network's own scale");
  cmd->callback([options, &eval] {
    RejectDatasetOptions(eval, "pairs");
    const PairsEvalResult result = RunPairsEval(*options);
    std::printf("%s", FormatPairsEvalMarkdown(result, *options).c_str());
    std::fflush(stdout);
    spdlog::info("scored {} pairs in {:.1f} s; wrote {}/report.md and report.json",
                 result.pairs.size(), result.seconds, options->output.string());
  });
}

}  // namespace

void RegisterEvalCommand(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Score view-synthesis methods on a data set from `eyelevel synth` against the true views: "
      "SSIM, PSNR, WS-PSNR and FLIP, per family and overall, on all and on disoccluded pixels; "
      "writes report.json and report.md.\n"
      "On data from outside the generator: `eval depth DIR` (panoramas with true depth) and "
      "`eval pairs DIR` (two-height pairs); see their --help. A data set folder named depth or "
      "pairs must be written as ./depth or ./pairs.\n"
      "Forms: eyelevel eval DATASET -o OUT [OPTIONS] | eval depth DIR -o OUT [OPTIONS] | eval "
      "pairs DIR -o OUT [OPTIONS]");
  cmd->require_subcommand(0, 1);
  // Not ->required(): `eval depth DIR` would then take "depth" as the data set (CLI11 fills a
  // required positional before it looks for subcommands); checked in the callback instead.
  CLI::Option* dataset = cmd->add_option(
      "dataset", args->options.dataset,
      "Data set folder from eyelevel synth (required unless a subcommand is given)");
  cmd->add_option("--shift-m", args->shifts, "Shifts to score, in metres, comma-separated")
      ->capture_default_str();
  cmd->add_option("--methods", args->methods,
                  "Methods, comma-separated: identity, parallax, ldi, ldi-exemplar, ldi-diffusion")
      ->capture_default_str();
  cmd->add_option("--depth", args->options.depth_source,
                  "Depth given to the methods: gt (ground-truth depth, labels and instances) or "
                  "estimated (the depth network's depth and labels from the capture image; the "
                  "report adds depth metrics against the truth)")
      ->check(CLI::IsMember({"gt", "estimated"}))
      ->capture_default_str();
  cmd->add_option("--depth-weights", args->options.depth_weights,
                  "With --depth estimated: the depth network weight file (default: "
                  "models/depth_net.pt)");
  cmd->add_flag("--floor-scale", args->options.floor_scale,
                "With --depth estimated: scale the depth by the floor fit with each scene's true "
                "capture height (like adapt --capture-height-m) and report the scale error");
  cmd->add_option("--max-scenes", args->options.max_scenes,
                  "Score at most this many scenes, balanced over families (0 = all)")
      ->capture_default_str();
  cmd->add_option("--ppd", args->options.flip.pixels_per_degree,
                  "FLIP observer: pixels per degree of visual angle")
      ->capture_default_str();
  CLI::Option* output = cmd->add_option("-o,--output", args->options.output,
                                        "Report folder (created if missing; required)");
  RegisterEvalDepthCommand(*cmd);
  RegisterEvalPairsCommand(*cmd);
  cmd->callback([args, cmd, dataset, output] {
    if (!cmd->get_subcommands().empty()) return;  // `eval depth` / `eval pairs` ran.
    if (dataset->count() == 0) throw CLI::RequiredError(dataset->get_name());
    if (output->count() == 0) throw CLI::RequiredError(output->get_name());
    EvalOptions& options = args->options;
    options.shifts_m = ParseNumberList(args->shifts, "--shift-m");
    options.methods = SplitCommas(args->methods);
    const EvalResult result = RunEval(options);
    spdlog::info("scored {} scenes in {:.1f} s; wrote {}/report.md and report.json", result.scenes,
                 result.seconds, options.output.string());
  });
}

}  // namespace eyelevel
