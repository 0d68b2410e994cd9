// `eyelevel compare`: image quality of A against reference B, or with --depth the depth metrics
// of depth map A against reference depth B (raw and median-aligned).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "eyelevel/image/io.h"
#include "eyelevel/metrics/depth_compare.h"
#include "eyelevel/pipeline/compare.h"
#include "eyelevel/pipeline/eval_external.h"
#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"

namespace eyelevel {
namespace {

// The --units-a / --units-b names: io.h's DepthUnits names, and "relative" for depth known only up
// to scale (the file's numbers are taken as they are, whatever their type).
constexpr const char* kRelativeUnits = "relative";

// A reference depth this many times its median is flagged in the text output.
constexpr double kFarFactor = 1000.0;

struct CompareArgs {
  CompareOptions options;
  bool json = false;
  bool depth = false;               // Depth mode: A and B are depth maps.
  std::string units_a = "mm";       // Units of A's integer depth files, or "relative".
  std::string units_b = "mm";       // Units of B's integer depth files, or "relative".
  std::optional<double> max_depth;  // Only B depths below this count (B's units).
};

// JSON has no infinity: identical images (PSNR = inf) are written as null with a flag.
nlohmann::json Db(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

std::string SizeText(const DepthMap& depth) {
  return std::to_string(depth.width()) + "x" + std::to_string(depth.height());
}

// Reads a depth map for `compare --depth`: `units` is a DepthConvention name (eval_external.h).
DepthMap ReadCompareDepth(const std::filesystem::path& path, const std::string& role,
                          const std::string& units) {
  const std::optional<DepthConvention> convention = ParseDepthConvention(units);
  if (!convention) throw Error("unknown depth units \"" + units + "\"");
  return ReadDepthFile(path, convention, role).depth;
}

void PrintMetricsRow(const char* name, const DepthMetrics& m, const char* note) {
  std::printf("%-9s %8.4f %10.4f %9.4f %8.2f%% %8.2f%% %8.2f%%%s\n", name, m.abs_rel, m.rmse,
              m.rmse_log, 100.0 * m.delta1, 100.0 * m.delta2, 100.0 * m.delta3, note);
}

// `compare --depth`: depth map A against reference depth B, raw and median-aligned.
void RunDepthCompare(const CompareArgs& args) {
  const CompareOptions& o = args.options;
  const DepthMap a = ReadCompareDepth(o.a, "depth map under test", args.units_a);
  const DepthMap b = ReadCompareDepth(o.b, "reference depth map", args.units_b);
  if (static_cast<int64_t>(a.width()) * b.height() !=
      static_cast<int64_t>(a.height()) * b.width()) {
    throw Error(o.a.string() + " is " + SizeText(a) + " but " + o.b.string() + " is " +
                SizeText(b) + ": different aspect ratios, so A cannot be resized to B");
  }
  DepthCompareOptions options;
  options.max_depth = args.max_depth;
  ImageU8 mask;
  if (!o.mask.empty()) {
    CheckInputFile(o.mask, "mask");
    mask = ReadMask(o.mask);
    if (mask.width() != b.width() || mask.height() != b.height()) {
      throw Error(o.mask.string() + ": mask is " + std::to_string(mask.width()) + "x" +
                  std::to_string(mask.height()) + ", the reference depth is " + SizeText(b));
    }
    options.mask.mask = &mask;
  }
  const std::optional<DepthComparison> c = CompareDepth(a, b, options);
  if (!c) {
    std::string where = "no pixel where both depths are finite and > 0";
    if (!o.mask.empty()) where += " inside the mask";
    if (args.max_depth) where += " with the reference below --max-depth";
    throw Error(o.a.string() + " and " + o.b.string() + ": " + where);
  }

  const bool a_relative = args.units_a == kRelativeUnits;
  const bool b_relative = args.units_b == kRelativeUnits;
  const bool raw_meaningful = !a_relative && !b_relative;
  if (args.json) {
    nlohmann::json out = {{"mode", "depth"},
                          {"a", o.a.string()},
                          {"b", o.b.string()},
                          {"units_a", args.units_a},
                          {"units_b", args.units_b},
                          {"rmse_units", b_relative ? "relative" : "m"},
                          {"raw_meaningful", raw_meaningful},
                          {"a_size", {a.width(), a.height()}},
                          {"b_size", {b.width(), b.height()}},
                          {"resized", c->resized},
                          {"weighting", "equal per pixel"},
                          {"max_depth", args.max_depth ? nlohmann::json(*args.max_depth) : nullptr},
                          {"pixels", c->valid_pixels},
                          {"selected_pixels", c->selected_pixels},
                          {"median_a", c->median_a},
                          {"median_b", c->median_b},
                          {"max_b", c->max_b},
                          {"scale", c->scale},
                          {"raw", DepthMetricsJson(c->raw)},
                          {"aligned", DepthMetricsJson(c->aligned)}};
    if (!o.mask.empty()) out["mask"] = o.mask.string();
    std::printf("%s\n", out.dump(2).c_str());
    return;
  }

  const auto units_text = [](bool relative) { return relative ? "relative units" : "metres"; };
  std::printf("A (under test)  %s  %s, %s\n", o.a.c_str(), SizeText(a).c_str(),
              units_text(a_relative));
  std::printf("B (reference)   %s  %s, %s\n", o.b.c_str(), SizeText(b).c_str(),
              units_text(b_relative));
  if (c->resized) {
    std::printf("A resized from %s to %s (ResizeDepth: bilinear, nearest across depth edges)\n",
                SizeText(a).c_str(), SizeText(b).c_str());
  }
  std::printf(
      "pixels          %zu valid of %zu selected (both finite and > 0%s%s; each weighs "
      "the same)\n",
      c->valid_pixels, c->selected_pixels, o.mask.empty() ? "" : ", in the mask",
      args.max_depth ? ", B below --max-depth" : "");
  std::printf("median scale    %.6g (median B %.6g / median A %.6g)\n\n", c->scale, c->median_b,
              c->median_a);
  std::printf("%-9s %8s %10s %9s %9s %9s %9s\n", "", "AbsRel", b_relative ? "RMSE (B)" : "RMSE (m)",
              "RMSE log", "d<1.25", "d<1.25^2", "d<1.25^3");
  PrintMetricsRow("raw", c->raw, raw_meaningful ? "" : "  (not meaningful)");
  PrintMetricsRow("aligned", c->aligned, "");
  if (c->max_b > kFarFactor * c->median_b) {
    std::printf(
        "note: B reaches %.6g, over %.0f x its median: an invalid-depth code? It dominates the "
        "RMSE; --max-depth leaves it out\n",
        c->max_b, kFarFactor);
  }
  if (!raw_meaningful) {
    std::printf("note: %s in relative units: only the median-aligned row is meaningful%s\n",
                a_relative && b_relative ? "A and B are"
                : a_relative             ? "A is"
                                         : "B is",
                b_relative ? " (its RMSE is in B's units)" : "");
  }
}

}  // namespace

void RegisterCompareCommand(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Score image A against reference B: PSNR, WS-PSNR (2:1 panoramas: rows weighted by "
      "cos(latitude)) and SSIM (Gaussian window, sigma 1.5), on sRGB values in [0,1].\n"
      "With --depth: score depth map A (e.g. from eyelevel estimate) against reference depth B: "
      "AbsRel, RMSE (B's units), RMSE log, d<1.25, d<1.25^2, d<1.25^3 over the pixels where both "
      "are finite and > 0, raw and after median alignment (A x median(B) / median(A) over those "
      "pixels). Every valid pixel weighs the same (plain mean; equirect pixels are not weighted "
      "by solid angle).\n"
      "Example: eyelevel compare --depth est.exr truth.png --units-b relative");
  cmd->add_option("a", args->options.a,
                  "Image under test (with --depth: depth map under test, float EXR in metres or "
                  "16-bit PNG)")
      ->required();
  cmd->add_option("b", args->options.b,
                  "Reference image, same size (with --depth: reference depth map; A is resized to "
                  "its size with the edge-aware depth resize if the sizes differ, same aspect "
                  "ratio)")
      ->required();
  cmd->add_option("--mask", args->options.mask,
                  "Restrict the metrics to the mask's non-zero pixels (PNG, the size of B)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  CLI::Option* depth =
      cmd->add_flag("--depth", args->depth,
                    "Compare depth maps instead of images: A (under test) against B (reference)");
  const std::string units_help =
      " depth units: mm (1 mm per unit, 0 invalid; default), stanford (1/512 m, 0 and 65535 "
      "invalid), matterport (1/4000 m, 0 invalid) or m for 16-bit files (float files are "
      "metres); relative: depth known only up to scale, the file's values taken as they are "
      "(only the median-aligned metrics are meaningful)";
  const auto units = CLI::IsMember({"mm", "stanford", "matterport", "m", kRelativeUnits});
  cmd->add_option("--units-a", args->units_a, "A's" + units_help)->check(units)->needs(depth);
  cmd->add_option("--units-b", args->units_b, "B's" + units_help)->check(units)->needs(depth);
  cmd->add_option("--max-depth", args->max_depth,
                  "Only pixels whose reference depth is below this count, in B's units (metres "
                  "unless relative; default: no limit). Use it to drop far 'invalid' markers "
                  "such as 1e10")
      ->check(CLI::PositiveNumber)
      ->needs(depth);
  cmd->callback([args] {
    if (args->depth) {
      RunDepthCompare(*args);
      return;
    }
    const CompareResult r = RunCompare(args->options);
    if (args->json) {
      nlohmann::json out = {{"a", args->options.a.string()},
                            {"b", args->options.b.string()},
                            {"psnr_db", Db(r.psnr_db)},
                            {"ws_psnr_db", r.ws_psnr_db ? Db(*r.ws_psnr_db) : nullptr},
                            {"ssim", r.ssim},
                            {"pixels", r.pixels},
                            {"identical", std::isinf(r.psnr_db)}};
      if (!args->options.mask.empty()) out["mask"] = args->options.mask.string();
      std::printf("%s\n", out.dump(2).c_str());
      return;
    }
    std::printf("PSNR     %.3f dB\n", r.psnr_db);
    if (r.ws_psnr_db) std::printf("WS-PSNR  %.3f dB\n", *r.ws_psnr_db);
    std::printf("SSIM     %.5f\n", r.ssim);
    std::printf("pixels   %zu%s\n", r.pixels, args->options.mask.empty() ? "" : " (masked)");
  });
}

}  // namespace eyelevel
