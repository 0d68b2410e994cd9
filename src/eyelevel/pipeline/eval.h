// `eyelevel eval`: scores view-synthesis methods on the synthetic multi-height data set against
// the true views, like the paper's Table 1 (SSIM, PSNR, and FLIP in place of LPIPS, plus
// WS-PSNR), per family and overall, on the whole panorama and on the disoccluded pixels only.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "eyelevel/metrics/depth_metrics.h"
#include "eyelevel/metrics/edge_metrics.h"
#include "eyelevel/metrics/flip.h"

namespace eyelevel {

// PSNR of identical images is infinite; every eval mode caps it at this many dB so means stay
// finite (and says so in the report).
inline constexpr double kPsnrCapDb = 100.0;

// Distance within which a predicted depth edge pixel matches a true one.
inline constexpr int kEdgeTolerancePx = 2;

struct EvalOptions {
  std::filesystem::path dataset;                 // Folder written by `eyelevel synth`.
  std::vector<double> shifts_m = {-0.25, 0.25};  // Shifts to score (views must exist).
  std::vector<std::string> methods = {"identity", "parallax"};
  // "gt" (the generator's depth, labels and instances) or "estimated" (the depth network's depth
  // and labels from the capture image alone).
  std::string depth_source = "gt";
  std::filesystem::path depth_weights;  // Estimated: this weight file (empty = models/).
  // Estimated: scale the depth by the floor fit with each scene's true capture height (as
  // `--capture-height-m`); otherwise the network's own metric scale is used.
  bool floor_scale = false;
  std::filesystem::path output;  // Report folder (created if missing).
  int max_scenes = 0;            // 0 = all scenes.
  FlipOptions flip;

  void Check() const;
};

// Sums of per-view metric values, for means.
struct MetricSums {
  int views = 0;
  double ssim = 0.0, psnr = 0.0, ws_psnr = 0.0, flip = 0.0;
  void Add(double s, double p, double w, double f) {
    ++views;
    ssim += s;
    psnr += p;
    ws_psnr += w;
    flip += f;
  }
};

// Results of one method at one shift over one group of scenes (a family or all).
struct EvalCell {
  MetricSums full;         // Whole panorama.
  MetricSums disoccluded;  // Disoccluded pixels only (views that have some).
};

struct EvalResult {
  std::vector<std::string> generators;  // Distinct meta.json "generator" values of the scenes.
  // [shift name]["family" or "all"][method]
  std::map<std::string, std::map<std::string, std::map<std::string, EvalCell>>> cells;
  // Estimated depth only: errors of the depth given to the methods against the truth on the
  // capture views, per family and "all".
  std::map<std::string, DepthErrorSums> depth;
  // Estimated depth only: the LDI's depth edges found in the estimate against those found in the
  // truth, matched within kEdgeTolerancePx, per family and "all".
  std::map<std::string, EdgeMatchSums> edges;
  // Estimated depth with floor_scale: |fitted scale / ideal scale - 1| per scene, where the ideal
  // scale is the median of truth / raw network depth over the valid pixels.
  std::vector<double> scale_errors;
  int floor_failures = 0;  // Scenes whose floor fit failed (network scale used there).
  // With floor_scale: camera height the floor fit finds in the unscaled network depth / the true
  // one, per scene (how metric the network's own scale is: > 1 = the network sees a larger scene).
  std::vector<double> network_height_ratios;
  int scenes = 0;
  double seconds = 0.0;
};

// Runs the evaluation and writes report.json and report.md into options.output.
EvalResult RunEval(const EvalOptions& options);

// The Markdown report (exposed for tests).
std::string FormatEvalMarkdown(const EvalResult& result, const EvalOptions& options);

// Creates the report folder `folder` (and its parents) if missing; throws Error when it cannot.
void CreateReportFolder(const std::filesystem::path& folder);

// Writes each (file name, text) of `files` into `folder` atomically, creating the folder (and its
// parents) if missing; the report writer of every eval mode. Throws Error when it cannot.
void WriteReportFiles(const std::filesystem::path& folder,
                      const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace eyelevel
