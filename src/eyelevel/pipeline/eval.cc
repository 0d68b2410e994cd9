#include "eyelevel/pipeline/eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eyelevel/depth/estimator.h"
#include "eyelevel/image/io.h"
#include "eyelevel/ldi/discontinuities.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/pipeline/methods.h"
#include "eyelevel/synth/dataset.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/progress.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

double Capped(double psnr) { return std::min(psnr, kPsnrCapDb); }

std::string ShiftName(double shift_m) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%+.2f m", shift_m);
  return buffer;
}

nlohmann::json SumsJson(const MetricSums& s) {
  if (s.views == 0) return nullptr;
  return {{"views", s.views},
          {"ssim", s.ssim / s.views},
          {"psnr_db", s.psnr / s.views},
          {"ws_psnr_db", s.ws_psnr / s.views},
          {"flip", s.flip / s.views}};
}

std::string Row(const std::string& label, const std::string& method, const EvalCell& cell) {
  auto mean = [](double sum, int n, int decimals) {
    if (n == 0) return std::string("–");
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, sum / n);
    return std::string(buffer);
  };
  const MetricSums& f = cell.full;
  const MetricSums& d = cell.disoccluded;
  return "| " + label + " | " + method + " | " + mean(f.ssim, f.views, 4) + " | " +
         mean(f.psnr, f.views, 2) + " | " + mean(f.ws_psnr, f.views, 2) + " | " +
         mean(f.flip, f.views, 4) + " | " + mean(d.ssim, d.views, 4) + " | " +
         mean(d.psnr, d.views, 2) + " | " + mean(d.ws_psnr, d.views, 2) + " | " +
         mean(d.flip, d.views, 4) + " | " + std::to_string(f.views) + " |\n";
}

}  // namespace

void EvalOptions::Check() const {
  if (dataset.empty()) throw Error("no data set folder given");
  if (output.empty()) throw Error("no report folder given (-o)");
  if (shifts_m.empty()) throw Error("no shift given (--shift-m)");
  if (methods.empty()) throw Error("no method given (--methods)");
  for (const std::string& m : methods) FindMethod(m);
  if (depth_source != "gt" && depth_source != "estimated") {
    throw Error("--depth " + depth_source + ": expected gt or estimated");
  }
  if (depth_source == "gt" && (floor_scale || !depth_weights.empty())) {
    throw Error("--floor-scale and --depth-weights need --depth estimated");
  }
  if (max_scenes < 0) throw Error("--max-scenes must be >= 0");
  for (const double s : shifts_m) {
    if (!std::isfinite(s)) throw Error("--shift-m: shifts must be finite numbers of metres");
  }
  if (!(std::isfinite(flip.pixels_per_degree) && flip.pixels_per_degree > 0.0)) {
    throw Error("--ppd must be a positive number of pixels per degree");
  }
}

std::string FormatEvalMarkdown(const EvalResult& result, const EvalOptions& options) {
  std::ostringstream md;
  md << "# EyeLevel evaluation\n\n";
  md << "Data set: `" << options.dataset.string() << "` (" << result.scenes << " scenes";
  for (size_t i = 0; i < result.generators.size(); ++i) {
    md << (i == 0 ? ", made by " : " and ") << result.generators[i];
  }
  md << "), depth: " << options.depth_source << ".\n\n";
  md << "Metrics are means over views of per-view values, on sRGB in [0, 1]. SSIM: Gaussian "
        "window sigma 1.5, wrapping across the seam. WS-PSNR: rows weighted by cos(latitude). "
        "**FLIP** (Andersson et al. 2020, LDR, "
     << options.flip.pixels_per_degree
     << " pixels per degree) stands in for the paper's LPIPS, whose pretrained weights do not "
        "exist on these machines; lower is better. PSNR of identical images is capped at "
     << kPsnrCapDb
     << " dB. *Disoccluded*: only the pixels of the target view that the capture camera cannot "
        "see (from the generator's geometry); views without such pixels are skipped.\n\n";
  if (!result.depth.empty()) {
    md << "## Estimated depth against the truth (capture views)\n\n";
    md << "| scenes | AbsRel ↓ | RMSE (m) ↓ | RMSE log ↓ | δ<1.25 ↑ | δ<1.25² ↑ | δ<1.25³ ↑ |\n";
    md << "|---|---|---|---|---|---|---|\n";
    auto depth_row = [&](const std::string& label, const DepthErrorSums& sums) {
      const DepthMetrics m = FinishDepthMetrics(sums);
      char line[256];
      std::snprintf(line, sizeof(line), "| %s | %.3f | %.3f | %.3f | %.2f%% | %.2f%% | %.2f%% |\n",
                    label.c_str(), m.abs_rel, m.rmse, m.rmse_log, 100 * m.delta1, 100 * m.delta2,
                    100 * m.delta3);
      md << line;
    };
    for (const auto& [group, sums] : result.depth) {
      if (group != "all") depth_row(group, sums);
    }
    if (result.depth.count("all")) depth_row("**all**", result.depth.at("all"));
    md << "\n**Depth edges** (the LDI's discontinuities, default options) of the estimate "
          "against those of the true depth, labels and instances, matched within "
       << kEdgeTolerancePx << " px:\n\n";
    md << "| scenes | precision ↑ | recall ↑ | F1 ↑ | predicted px | true px |\n";
    md << "|---|---|---|---|---|---|\n";
    auto edge_row = [&](const std::string& label, const EdgeMatchSums& s) {
      char line[256];
      std::snprintf(line, sizeof(line), "| %s | %.3f | %.3f | %.3f | %llu | %llu |\n",
                    label.c_str(), s.precision(), s.recall(), s.f1(),
                    static_cast<unsigned long long>(s.predicted),
                    static_cast<unsigned long long>(s.truth));
      md << line;
    };
    for (const auto& [group, sums] : result.edges) {
      if (group != "all") edge_row(group, sums);
    }
    if (result.edges.count("all")) edge_row("**all**", result.edges.at("all"));
    md << "\nDepth "
       << (options.floor_scale ? "scaled by the floor fit with each scene's true "
                                 "capture height"
                               : "in the network's own metric scale")
       << ".";
    if (!result.scale_errors.empty()) {
      std::vector<double> e = result.scale_errors;
      std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(e.size() / 2), e.end());
      char line[200];
      std::snprintf(line, sizeof(line),
                    " Floor-fit scale error, median |scale / ideal - 1| over %zu scenes: %.2f%% "
                    "(%d floor fits failed).",
                    result.scale_errors.size(), 100 * e[e.size() / 2], result.floor_failures);
      md << line;
    }
    if (!result.network_height_ratios.empty()) {
      std::vector<double> e, signed_error;
      for (const double r : result.network_height_ratios) {
        e.push_back(std::abs(r - 1.0));
        signed_error.push_back(r - 1.0);
      }
      std::sort(e.begin(), e.end());
      std::sort(signed_error.begin(), signed_error.end());
      const size_t within_10 =
          static_cast<size_t>(std::upper_bound(e.begin(), e.end(), 0.10) - e.begin());
      char line[300];
      std::snprintf(line, sizeof(line),
                    " Camera height from the floor fit of the unscaled network depth: median "
                    "error %.2f%%, within 10%% in %zu of %zu scenes, median signed error "
                    "%+.2f%% (range %+.1f%% to %+.1f%%).",
                    100 * e[e.size() / 2], within_10, e.size(),
                    100 * signed_error[signed_error.size() / 2], 100 * signed_error.front(),
                    100 * signed_error.back());
      md << line;
    }
    md << "\n\n";
  }
  for (const auto& [shift, groups] : result.cells) {
    md << "## Shift " << shift << "\n\n";
    md << "| scenes | method | SSIM ↑ | PSNR ↑ | WS-PSNR ↑ | FLIP ↓ | SSIM (disocc.) ↑ | PSNR "
          "(disocc.) ↑ | WS-PSNR (disocc.) ↑ | FLIP (disocc.) ↓ | views |\n";
    md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& [group, methods] : groups) {
      if (group == "all") continue;
      for (const std::string& m : options.methods) {
        if (methods.count(m)) md << Row(group, m, methods.at(m));
      }
    }
    if (groups.count("all")) {
      for (const std::string& m : options.methods) {
        if (groups.at("all").count(m)) md << Row("**all**", m, groups.at("all").at(m));
      }
    }
    md << "\n";
  }
  return md.str();
}

EvalResult RunEval(const EvalOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  std::vector<SynthSceneInfo> scenes = ListSynthScenes(options.dataset);
  if (options.max_scenes > 0 && static_cast<int>(scenes.size()) > options.max_scenes) {
    // Keep the families balanced: take scenes round-robin over families in folder order.
    std::map<std::string, std::vector<SynthSceneInfo>> by_family;
    for (auto& s : scenes) by_family[s.family].push_back(s);
    std::vector<SynthSceneInfo> chosen;
    for (size_t k = 0; static_cast<int>(chosen.size()) < options.max_scenes; ++k) {
      bool any = false;
      for (auto& [family, list] : by_family) {
        if (k < list.size() && static_cast<int>(chosen.size()) < options.max_scenes) {
          chosen.push_back(list[k]);
          any = true;
        }
      }
      if (!any) break;
    }
    scenes = std::move(chosen);
  }
  std::vector<ViewSynthesisMethod> methods;
  for (const std::string& m : options.methods) methods.push_back(FindMethod(m));

  EvalResult result;
  result.scenes = static_cast<int>(scenes.size());
  for (const SynthSceneInfo& s : scenes) {
    if (std::find(result.generators.begin(), result.generators.end(), s.generator) ==
        result.generators.end()) {
      result.generators.push_back(s.generator);
    }
  }
  const std::shared_ptr<const DepthNetwork> network =
      options.depth_source == "estimated" ? LoadDepthNetwork(options.depth_weights) : nullptr;
  Progress progress("eval", static_cast<int64_t>(scenes.size() * options.shifts_m.size()));
  SsimOptions ssim_options;
  ssim_options.wrap_columns = true;
  for (const SynthSceneInfo& scene : scenes) {
    const auto capture = scene.View(0.0);
    if (!capture) throw Error(scene.folder.string() + ": no capture view (h+0.00)");
    const fs::path capture_dir = scene.folder / capture->name;
    const ImageF rgb =
        ConvertEncoding(ReadColor(capture_dir / "rgb.png"), ColorEncoding::kSrgb).rgb;
    DepthMap depth = ReadDepth(capture_dir / "depth.exr");
    LabelMap labels = ReadLabels(capture_dir / "labels.png");
    ImageU16 instances = fs::exists(capture_dir / "instances.png")
                             ? ReadInstances(capture_dir / "instances.png")
                             : ImageU16();
    ImageF boundary;  // Network v2's occlusion-boundary map (estimated depth only).
    if (network) {
      // What a user of `adapt` without --depth gets: network depth and labels, no instances.
      DepthEstimateOptions estimate;
      if (options.floor_scale) estimate.capture_height_m = scene.capture_height_m;
      DepthEstimate e;
      try {
        e = EstimateDepth(rgb, *network, estimate);
      } catch (const Error& error) {
        if (!options.floor_scale) throw;
        spdlog::warn("{}: {}; using the network's scale", scene.folder.string(), error.what());
        ++result.floor_failures;
        e = EstimateDepth(rgb, *network, {});
      }
      if (options.floor_scale && e.scale_source == "floor fit") {
        // Ideal scale: median of truth / raw prediction.
        std::vector<double> ratios;
        for (size_t i = 0; i < depth.num_pixels(); ++i) {
          const double t = depth.data()[i], p = e.depth.data()[i] / e.scale;
          if (std::isfinite(t) && t > 0 && std::isfinite(p) && p > 0) ratios.push_back(t / p);
        }
        if (!ratios.empty()) {
          std::nth_element(ratios.begin(),
                           ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2),
                           ratios.end());
          result.scale_errors.push_back(std::abs(e.scale / ratios[ratios.size() / 2] - 1.0));
        }
        // scale = true height / fitted height of the unscaled depth.
        result.network_height_ratios.push_back(1.0 / e.scale);
      }
      // The depth edges the LDI would cut, from the estimate and from the truth.
      const DiscontinuityOptions edge_options;
      const auto edge_mask = [](const Discontinuities& disc) {
        ImageU8 mask(disc.cuts.width(), disc.cuts.height(), 1);
        for (size_t i = 0; i < mask.num_pixels(); ++i) mask.data()[i] = disc.cuts.data()[i] != 0;
        return mask;
      };
      const EdgeMatchSums edges =
          MatchEdges(edge_mask(FindDiscontinuities(e.depth, &e.labels, nullptr, edge_options,
                                                   e.boundary.empty() ? nullptr : &e.boundary)),
                     edge_mask(FindDiscontinuities(
                         depth, &labels, instances.empty() ? nullptr : &instances, edge_options)),
                     kEdgeTolerancePx);
      for (const std::string& group : {scene.family, std::string("all")}) {
        result.depth[group].Add(e.depth, depth);
        result.edges[group].Add(edges);
      }
      depth = std::move(e.depth);
      labels = std::move(e.labels);
      boundary = std::move(e.boundary);
      instances = ImageU16();
    }
    for (double shift : options.shifts_m) {
      const auto target_view = scene.View(shift);
      if (!target_view) {
        throw Error(scene.folder.string() + ": no view at shift " + ShiftName(shift) +
                    " (generate it with eyelevel synth --shifts)");
      }
      const fs::path target_dir = scene.folder / target_view->name;
      const ImageF truth =
          ConvertEncoding(ReadColor(target_dir / "rgb.png"), ColorEncoding::kSrgb).rgb;
      const ImageU8 disoccluded = ReadMask(target_dir / "disocclusion.png");
      if (disoccluded.width() != truth.width() || disoccluded.height() != truth.height() ||
          truth.width() != rgb.width() || truth.height() != rgb.height()) {
        throw Error(target_dir.string() + ": view, capture and disocclusion mask sizes differ");
      }
      size_t num_disoccluded = 0;
      for (uint8_t m : disoccluded.values()) num_disoccluded += m;
      const MetricMask mask{num_disoccluded > 0 ? &disoccluded : nullptr};
      const MethodInput input{&rgb, &depth, &labels, &instances, &boundary, shift};
      for (size_t m = 0; m < methods.size(); ++m) {
        ImageF out = methods[m](input);
        for (float& v : out.values()) v = std::clamp(v, 0.0f, 1.0f);
        // The SSIM and FLIP maps are computed once and averaged over all pixels and over the
        // disoccluded ones.
        const ImageF ssim_map = SsimMap(out, truth, ssim_options);
        const ImageF flip_map = FlipMap(out, truth, options.flip);
        double ssim = 0.0, flip = 0.0, ssim_d = 0.0, flip_d = 0.0;
        for (size_t i = 0; i < ssim_map.num_pixels(); ++i) {
          ssim += ssim_map.data()[i];
          flip += flip_map.data()[i];
          if (!disoccluded.data()[i]) continue;
          ssim_d += ssim_map.data()[i];
          flip_d += flip_map.data()[i];
        }
        const double pixels = static_cast<double>(ssim_map.num_pixels());
        ssim /= pixels;
        flip /= pixels;
        const double psnr = Capped(Psnr(out, truth));
        const double ws = Capped(WsPsnr(out, truth));
        for (const std::string& group : {scene.family, std::string("all")}) {
          result.cells[ShiftName(shift)][group][options.methods[m]].full.Add(ssim, psnr, ws, flip);
        }
        if (num_disoccluded > 0) {
          ssim_d /= static_cast<double>(num_disoccluded);
          flip_d /= static_cast<double>(num_disoccluded);
          const double psnr_d = Capped(Psnr(out, truth, mask));
          const double ws_d = Capped(WsPsnr(out, truth, mask));
          for (const std::string& group : {scene.family, std::string("all")}) {
            result.cells[ShiftName(shift)][group][options.methods[m]].disoccluded.Add(
                ssim_d, psnr_d, ws_d, flip_d);
          }
        }
      }
      progress.Advance();
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // report.json: the same numbers, machine-readable.
  nlohmann::json json = {
      {"dataset", options.dataset.string()},
      {"scenes", result.scenes},
      {"depth", options.depth_source},
      {"floor_scale", options.floor_scale},
      {"methods", options.methods},
      {"perceptual_metric", "FLIP (LDR, Andersson et al. 2020) in place of LPIPS"},
      {"flip_pixels_per_degree", options.flip.pixels_per_degree},
      {"psnr_cap_db", kPsnrCapDb},
      {"seconds", result.seconds}};
  for (const auto& [shift, groups] : result.cells) {
    for (const auto& [group, methods_map] : groups) {
      for (const auto& [method, cell] : methods_map) {
        json["results"][shift][group][method] = {{"full", SumsJson(cell.full)},
                                                 {"disoccluded", SumsJson(cell.disoccluded)}};
      }
    }
  }
  for (const auto& [group, sums] : result.depth) {
    const DepthMetrics m = FinishDepthMetrics(sums);
    json["depth_metrics"][group] = {{"abs_rel", m.abs_rel},   {"rmse_m", m.rmse},
                                    {"rmse_log", m.rmse_log}, {"delta1", m.delta1},
                                    {"delta2", m.delta2},     {"delta3", m.delta3},
                                    {"pixels", m.pixels}};
  }
  for (const auto& [group, s] : result.edges) {
    json["depth_edges"][group] = {
        {"precision", s.precision()},  {"recall", s.recall()}, {"f1", s.f1()},
        {"predicted_px", s.predicted}, {"true_px", s.truth},   {"tolerance_px", kEdgeTolerancePx}};
  }
  if (!result.scale_errors.empty()) {
    json["floor_scale_errors"] = result.scale_errors;
    json["network_height_ratios"] = result.network_height_ratios;
    json["floor_failures"] = result.floor_failures;
  }
  WriteReportFiles(options.output, {{"report.json", json.dump(2) + "\n"},
                                    {"report.md", FormatEvalMarkdown(result, options)}});
  return result;
}

void CreateReportFolder(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) fs::create_directories(folder, ec);
  if (!fs::is_directory(folder, ec)) {
    throw Error(folder.string() + ": cannot create the report folder");
  }
}

void WriteReportFiles(const fs::path& folder,
                      const std::vector<std::pair<std::string, std::string>>& files) {
  CreateReportFolder(folder);
  for (const auto& [name, text] : files) {
    WriteAtomically(folder / name, [&](const fs::path& tmp) {
      std::ofstream out(tmp, std::ios::binary);
      out << text;
      if (!out) throw Error((folder / name).string() + ": cannot write");
    });
  }
}

}  // namespace eyelevel
