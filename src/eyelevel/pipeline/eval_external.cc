#include "eyelevel/pipeline/eval_external.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "eyelevel/depth/estimator.h"
#include "eyelevel/image/decode.h"
#include "eyelevel/image/io.h"
#include "eyelevel/metrics/image_metrics.h"
#include "eyelevel/pipeline/adapt.h"
#include "eyelevel/pipeline/eval.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/progress.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

// The unit suffixes of depth file names (NAME_depth_SUFFIX.EXT); "m" is no suffix (plain
// NAME_depth.EXT is metres).
constexpr const char* kSuffixChoices = "mm, stanford, matterport, relative";

bool Contains(const std::vector<std::string>& list, const std::string& value) {
  return std::find(list.begin(), list.end(), value) != list.end();
}

bool EndsWith(const std::string& text, const std::string& end) {
  return text.size() >= end.size() && text.compare(text.size() - end.size(), end.size(), end) == 0;
}

std::string SizeText(int64_t width, int64_t height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

// "a, b and c" of the names, for messages.
std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? " and " : ", ";
    out += names[i];
  }
  return out;
}

// A number with `decimals` decimals, or "–" when it is not finite.
std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "–";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

// A number with `digits` significant digits.
std::string General(double value, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, value);
  return buffer;
}

std::string Percent(double fraction) { return Fixed(100.0 * fraction, 1) + "%"; }

// JSON has no infinity: identical images (PSNR = inf) are written as null.
nlohmann::json Db(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

// The regular files of `folder` (symbolic links to regular files count), sorted by name; hidden
// files are left out. `what` names the folder's role in the errors.
std::vector<fs::path> FolderFiles(const fs::path& folder, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(folder, ec)) throw Error(folder.string() + ": " + what + " does not exist");
  if (!fs::is_directory(folder, ec))
    throw Error(folder.string() + ": " + what + " is not a folder");
  std::vector<fs::path> files;
  fs::directory_iterator it(folder, ec);
  if (ec) throw Error(folder.string() + ": cannot list " + what + " (" + ec.message() + ")");
  for (const fs::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::error_code status_ec;
    if (!fs::is_regular_file(entry.path(), status_ec)) continue;
    files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// Throws Error unless the report files `names` can be written into `output` without touching
// the inputs in `folder`: `output` is not `folder` nor inside it, and is a folder or missing.
void CheckReportFolder(const fs::path& output, const fs::path& folder,
                       const std::vector<std::string>& names) {
  std::error_code ec;
  if (!fs::exists(output, ec)) {
    CheckOutputPath(output, {folder}, OutputKind::kFolder);
    return;
  }
  if (!fs::is_directory(output, ec)) {
    throw Error(output.string() + ": report folder is not a folder");
  }
  for (const std::string& name : names) CheckOutputPath(output / name, {folder});
}

// Undoes what a failed run added to its report folder: the report files named at construction
// that did not exist then, and the folders (the report folder and its missing parents) that
// CreateReportFolder made, where they are empty. Dismiss() once the report is complete.
class ReportFolderGuard {
 public:
  ReportFolderGuard(const fs::path& folder, const std::vector<std::string>& names) {
    std::error_code ec;
    for (fs::path p = folder; !p.empty() && !fs::exists(fs::symlink_status(p, ec));
         p = p.parent_path()) {
      missing_folders_.push_back(p);
      if (p == p.parent_path()) break;
    }
    for (const std::string& name : names) {
      if (!fs::exists(fs::symlink_status(folder / name, ec))) new_files_.push_back(folder / name);
    }
  }
  ReportFolderGuard(const ReportFolderGuard&) = delete;
  ReportFolderGuard& operator=(const ReportFolderGuard&) = delete;
  ~ReportFolderGuard() {
    if (dismissed_) return;
    std::error_code ec;
    for (const fs::path& file : new_files_) fs::remove(file, ec);
    // Deepest first; fs::remove leaves a folder that is not empty.
    for (const fs::path& folder : missing_folders_) fs::remove(folder, ec);
  }
  void Dismiss() { dismissed_ = true; }

 private:
  std::vector<fs::path> missing_folders_, new_files_;
  bool dismissed_ = false;
};

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The reason in EstimateDepth's floor-fit error ("... floor fit failed (REASON); run ..."), or
// the whole message when it has another form.
std::string FloorFailureReason(const std::string& message) {
  const std::string open = "floor fit failed (";
  const size_t start = message.find(open);
  const size_t end = message.rfind(");");
  if (start == std::string::npos || end == std::string::npos || end < start + open.size()) {
    return message;
  }
  return message.substr(start + open.size(), end - start - open.size());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Depth files of other data sets.

std::optional<DepthConvention> ParseDepthConvention(const std::string& name) {
  if (name == "m") return DepthConvention::kMetres;
  if (name == "mm") return DepthConvention::kMillimetres;
  if (name == "stanford") return DepthConvention::kStanford;
  if (name == "matterport") return DepthConvention::kMatterport;
  if (name == "relative") return DepthConvention::kRelative;
  return std::nullopt;
}

const char* DepthConventionName(DepthConvention convention) {
  switch (convention) {
    case DepthConvention::kMetres:
      return "m";
    case DepthConvention::kMillimetres:
      return "mm";
    case DepthConvention::kStanford:
      return "stanford";
    case DepthConvention::kMatterport:
      return "matterport";
    case DepthConvention::kRelative:
      return "relative";
  }
  return "?";
}

DepthFile ReadDepthFile(const fs::path& path, std::optional<DepthConvention> convention,
                        const std::string& role, const std::string& units_hint) {
  CheckInputFile(path, role);
  const int type = DecodeImageFile(path, role).depth();
  const bool relative = convention == DepthConvention::kRelative;
  DepthFile out;
  out.relative = relative;
  out.integer = type == CV_8U || type == CV_16U;
  DepthReadOptions read;
  if (type == CV_8U && !relative) {
    throw Error(path.string() + ": " + role +
                " is an 8-bit image, not a depth map (depth maps are float EXR/TIFF or 16-bit "
                "PNG/TIFF files)");
  }
  if (out.integer) {
    if (!convention) {
      throw Error(path.string() + ": " + role + " holds 16-bit integers of unknown units" +
                  (units_hint.empty() ? "" : " (" + units_hint + ")"));
    }
    switch (*convention) {
      case DepthConvention::kMetres:
        read.units = DepthUnits::kMetres;
        break;
      case DepthConvention::kMillimetres:
        read.units = DepthUnits::kMillimetres;
        break;
      case DepthConvention::kStanford:
        read.units = DepthUnits::kStanford;
        break;
      case DepthConvention::kMatterport:
        read.scale = kMatterportMetresPerUnit;
        break;
      case DepthConvention::kRelative:
        read.scale = 1.0;
        break;
    }
  }
  // Float files: metres, or relative values, both taken as they are (ReadDepth's default).
  out.depth = ReadDepth(path, read);
  return out;
}

nlohmann::json DepthMetricsJson(const DepthMetrics& m) {
  return {{"abs_rel", m.abs_rel}, {"rmse", m.rmse},     {"rmse_log", m.rmse_log},
          {"delta1", m.delta1},   {"delta2", m.delta2}, {"delta3", m.delta3}};
}

// ---------------------------------------------------------------------------------------------
// eval depth

DepthEvalName ParseDepthEvalName(const fs::path& path) {
  DepthEvalName out;
  const std::string filename = path.filename().string();
  if (filename.empty() || filename[0] == '.') return out;
  const std::string ext = LowerExtension(path);
  const std::string stem = path.stem().string();
  if (Contains(kDepthEvalColorExtensions, ext) && EndsWith(stem, "_rgb")) {
    out.name = stem.substr(0, stem.size() - 4);
    if (out.name.empty()) throw Error(path.string() + ": no panorama name before _rgb");
    out.kind = DepthEvalName::kRgb;
    return out;
  }
  if (!Contains(kDepthEvalDepthExtensions, ext)) return out;
  const size_t at = stem.rfind("_depth");
  if (at == std::string::npos) return out;
  out.name = stem.substr(0, at);
  if (out.name.empty()) throw Error(path.string() + ": no panorama name before _depth");
  const std::string rest = stem.substr(at + 6);
  if (!rest.empty()) {
    const std::optional<DepthConvention> suffix =
        rest[0] == '_' ? ParseDepthConvention(rest.substr(1)) : std::nullopt;
    if (!suffix || *suffix == DepthConvention::kMetres) {
      throw Error(path.string() + ": unknown depth unit suffix \"" + rest +
                  "\" (name depth files " + out.name + "_depth.exr for float metres, or " +
                  out.name + "_depth_UNITS" + ext + " with UNITS one of " + kSuffixChoices + ")");
    }
    out.suffix = suffix;
  }
  out.kind = DepthEvalName::kDepth;
  return out;
}

std::vector<DepthPanoramaFiles> ListDepthPanoramas(const fs::path& folder) {
  struct Found {
    std::vector<fs::path> rgb, depth;
    std::optional<DepthConvention> suffix;
  };
  std::map<std::string, Found> found;
  for (const fs::path& file : FolderFiles(folder, "panorama folder")) {
    const DepthEvalName parsed = ParseDepthEvalName(file);
    if (parsed.kind == DepthEvalName::kRgb) found[parsed.name].rgb.push_back(file);
    if (parsed.kind == DepthEvalName::kDepth) {
      found[parsed.name].depth.push_back(file);
      found[parsed.name].suffix = parsed.suffix;
    }
  }
  std::vector<DepthPanoramaFiles> panoramas;
  for (const auto& [name, f] : found) {
    for (const auto* list : {&f.rgb, &f.depth}) {
      if (list->size() > 1) {
        throw Error((folder / name).string() + ": two " +
                    (list == &f.rgb ? "colour panoramas" : "depth maps") + " (" +
                    (*list)[0].filename().string() + " and " + (*list)[1].filename().string() +
                    "); keep one");
      }
    }
    if (f.depth.empty()) {
      throw Error(f.rgb[0].string() + ": no depth map beside it (" + name +
                  "_depth.exr in metres, " + "or " + name + "_depth_UNITS.png with UNITS one of " +
                  kSuffixChoices + ")");
    }
    if (f.rgb.empty()) {
      throw Error(f.depth[0].string() + ": no colour panorama beside it (" + name +
                  "_rgb.png, .jpg, .jpeg, .exr or .hdr)");
    }
    panoramas.push_back({name, f.rgb[0], f.depth[0], f.suffix});
  }
  if (panoramas.empty()) {
    throw Error(folder.string() +
                ": no panorama with true depth (expected NAME_rgb.png/.jpg/.jpeg/.exr/.hdr beside "
                "NAME_depth.exr/.png/.tif/.tiff)");
  }
  return panoramas;
}

void DepthEvalOptions::Check() const {
  if (folder.empty()) throw Error("no panorama folder given");
  if (output.empty()) throw Error("no report folder given (-o)");
  if (!(std::isfinite(max_depth_m) && max_depth_m > 0.0)) {
    throw Error("--max-depth must be a positive number of metres, got " + General(max_depth_m, 6));
  }
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
  for (const auto& [name, height] : capture_heights_m) {
    if (name.empty()) throw Error("--capture-height-m NAME=H: the panorama name is empty");
    CheckHeight(height, "--capture-height-m " + name);
  }
}

namespace {

constexpr const char* kUnitsHint =
    "name it NAME_depth_UNITS.png with UNITS one of mm, stanford, matterport, relative, or pass "
    "--units";

// A panorama's truth and the header sizes of both files, checked before any network runs.
struct DepthEvalInput {
  DepthPanoramaFiles files;
  DepthFile truth;
  DepthConvention convention = DepthConvention::kMetres;
  int64_t rgb_width = 0, rgb_height = 0;
};

DepthEvalInput LoadDepthEvalInput(const DepthPanoramaFiles& files,
                                  std::optional<DepthConvention> units, double max_depth_m) {
  DepthEvalInput in;
  in.files = files;
  CheckInputFile(files.rgb, "colour panorama");
  const ImageHeader rgb = ReadImageHeader(files.rgb, "colour panorama");
  in.rgb_width = rgb.width;
  in.rgb_height = rgb.height;
  if (rgb.width != 2 * rgb.height) {
    throw Error(files.rgb.string() + ": panorama is " + SizeText(rgb.width, rgb.height) +
                ", not 2:1 (an equirectangular 360 image is twice as wide as it is high)");
  }
  // Decoded (and dropped) now, so that a file cut short fails before the network runs.
  DecodeImageFile(files.rgb, "colour panorama");
  const std::optional<DepthConvention> convention = units ? units : files.suffix;
  in.truth = ReadDepthFile(files.depth, convention, "true depth map", kUnitsHint);
  in.convention = in.truth.relative                            ? DepthConvention::kRelative
                  : in.truth.integer && convention.has_value() ? *convention
                                                               : DepthConvention::kMetres;
  const DepthMap& d = in.truth.depth;
  if (static_cast<int64_t>(d.width()) * rgb.height !=
      static_cast<int64_t>(d.height()) * rgb.width) {
    throw Error(files.depth.string() + " is " + SizeText(d.width(), d.height()) + " but " +
                files.rgb.string() + " is " + SizeText(rgb.width, rgb.height) +
                ": different aspect ratios");
  }
  // The pixels CompareDepth can use (finite, > 0 and, for metric truth, below --max-depth).
  const bool any_valid = std::any_of(d.values().begin(), d.values().end(), [&](float v) {
    return std::isfinite(v) && v > 0.0f && (in.truth.relative || v < max_depth_m);
  });
  if (!any_valid) {
    throw Error(files.depth.string() + ": no pixel of the true depth is valid (finite, > 0" +
                (in.truth.relative ? std::string()
                                   : " and below --max-depth " + General(max_depth_m, 6) + " m") +
                ")" +
                (in.truth.integer ? std::string(" with its integer codes read as ") +
                                        DepthConventionName(in.convention) + " units"
                                  : std::string()));
  }
  return in;
}

// One metric row of the depth table.
std::string DepthRow(const std::string& panorama, const std::string& reference,
                     const std::string& row, const std::string& scale, const DepthMetrics& m,
                     const std::string& rmse, const std::string& pixels) {
  return "| " + panorama + " | " + reference + " | " + row + " | " + scale + " | " +
         Fixed(m.abs_rel, 3) + " | " + rmse + " | " + Fixed(m.rmse_log, 3) + " | " +
         Percent(m.delta1) + " | " + Percent(m.delta2) + " | " + Percent(m.delta3) + " | " +
         pixels + " |\n";
}

// Means of the metric rows over panoramas; `rmse_count` counts the RMSE values summed.
struct DepthMeans {
  DepthMetrics sum;
  int count = 0;
  double rmse_sum = 0.0;
  int rmse_count = 0;
  void Add(const DepthMetrics& m, bool metric) {
    sum.abs_rel += m.abs_rel;
    sum.rmse_log += m.rmse_log;
    sum.delta1 += m.delta1;
    sum.delta2 += m.delta2;
    sum.delta3 += m.delta3;
    ++count;
    if (metric) {
      rmse_sum += m.rmse;
      ++rmse_count;
    }
  }
  DepthMetrics Mean() const {
    DepthMetrics m;
    if (count == 0) return m;
    m.abs_rel = sum.abs_rel / count;
    m.rmse_log = sum.rmse_log / count;
    m.delta1 = sum.delta1 / count;
    m.delta2 = sum.delta2 / count;
    m.delta3 = sum.delta3 / count;
    m.rmse = rmse_count > 0 ? rmse_sum / rmse_count : std::nan("");
    return m;
  }
  nlohmann::json Json() const {
    if (count == 0) return nullptr;
    const DepthMetrics m = Mean();
    nlohmann::json j = DepthMetricsJson(m);
    j["rmse"] = rmse_count > 0 ? nlohmann::json(m.rmse) : nlohmann::json(nullptr);
    j["panoramas"] = count;
    j["rmse_panoramas"] = rmse_count;
    return j;
  }
};

struct DepthEvalMeans {
  DepthMeans raw, aligned, floor_scaled;
};

DepthEvalMeans ComputeDepthMeans(const DepthEvalResult& result) {
  DepthEvalMeans means;
  for (const DepthEvalPanorama& p : result.panoramas) {
    if (!p.relative) means.raw.Add(p.comparison.raw, true);
    means.aligned.Add(p.comparison.aligned, !p.relative);
    if (p.floor && p.floor->scaled) means.floor_scaled.Add(p.floor->scaled->raw, true);
  }
  return means;
}

nlohmann::json DepthComparisonJson(const DepthComparison& c) {
  return {{"pixels", c.valid_pixels},
          {"selected_pixels", c.selected_pixels},
          {"median_estimate", c.median_a},
          {"median_truth", c.median_b},
          {"max_truth", c.max_b},
          {"scale", c.scale},
          {"resized", c.resized},
          {"raw", DepthMetricsJson(c.raw)},
          {"aligned", DepthMetricsJson(c.aligned)}};
}

}  // namespace

std::string FormatDepthEvalMarkdown(const DepthEvalResult& result,
                                    const DepthEvalOptions& options) {
  std::ostringstream md;
  md << "# EyeLevel depth evaluation\n\n";
  md << "Panoramas: `" << options.folder.string() << "` (" << result.panoramas.size()
     << "); depth network: `"
     << (options.weights.empty() ? std::string("models/depth_net.pt") : options.weights.string())
     << "`, its own metric scale unless the row says floor-scaled. Median alignment: estimate x "
        "median(truth) / median(estimate) over the valid pixels (the *scale* column). Every valid "
        "pixel weighs the same (plain means, not weighted by solid angle); a pixel is valid where "
        "both depths are finite and > 0 and, for metric truth, the truth is below "
     << General(options.max_depth_m, 6)
     << " m. Relative truth (unknown units): the raw row is not meaningful and the RMSE is in the "
        "file's units.\n\n";
  md << "| panorama | reference | row | scale | AbsRel ↓ | RMSE ↓ | RMSE log ↓ | δ<1.25 ↑ | "
        "δ<1.25² ↑ | δ<1.25³ ↑ | pixels |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const DepthEvalPanorama& p : result.panoramas) {
    const std::string reference =
        p.relative ? std::string("relative units")
                   : std::string("metric (") + DepthConventionName(p.convention) + ")";
    const std::string unit = p.relative ? "" : " m";
    const DepthComparison& c = p.comparison;
    const std::string pixels = std::to_string(c.valid_pixels);
    md << DepthRow(p.files.name, reference, p.relative ? "raw (not meaningful)" : "raw", "1", c.raw,
                   General(c.raw.rmse, 4) + unit, pixels);
    md << DepthRow(p.files.name, reference, "median-aligned", General(c.scale, 4), c.aligned,
                   General(c.aligned.rmse, 4) + unit, pixels);
    if (p.floor && p.floor->scaled) {
      const DepthComparison& s = *p.floor->scaled;
      md << DepthRow(p.files.name, reference,
                     "floor-scaled (" + General(p.floor->capture_height_m, 4) + " m)",
                     General(*p.floor->fitted_scale, 4), s.raw, General(s.raw.rmse, 4) + unit,
                     std::to_string(s.valid_pixels));
    }
  }
  const DepthEvalMeans means = ComputeDepthMeans(result);
  const auto mean_row = [&](const std::string& row, const DepthMeans& m) {
    if (m.count == 0) return;
    const DepthMetrics mean = m.Mean();
    const std::string rmse =
        m.rmse_count == 0 ? std::string("–")
        : m.rmse_count < m.count
            ? General(mean.rmse, 4) + " m (" + std::to_string(m.rmse_count) + " metric)"
            : General(mean.rmse, 4) + " m";
    md << DepthRow("**mean**",
                   std::to_string(m.count) + (m.count == 1 ? " panorama" : " panoramas"), row, "",
                   mean, rmse, "");
  };
  mean_row("raw (metric only)", means.raw);
  mean_row("median-aligned", means.aligned);
  mean_row("floor-scaled", means.floor_scaled);
  md << "\nMeans are over panoramas (each counts once); the raw and floor-scaled means take the "
        "metric panoramas only, the RMSE mean too.\n";

  bool any_floor = false;
  for (const DepthEvalPanorama& p : result.panoramas) any_floor = any_floor || p.floor;
  if (any_floor) {
    md << "\n## Floor-fit scale\n\n";
    md << "With the camera height known, the depth is scaled so the floor fitted to the pixels "
          "labelled floor lies that far below the camera (as `adapt --capture-height-m`). "
          "Error = |fitted scale / ideal scale − 1|, the ideal scale being median(truth) / "
          "median(network depth) over the valid pixels (the raw row's median-alignment "
          "scale).\n\n";
    md << "| panorama | camera height | fitted scale | ideal scale | scale error |\n";
    md << "|---|---|---|---|---|\n";
    for (const DepthEvalPanorama& p : result.panoramas) {
      if (!p.floor) continue;
      const FloorScaleResult& f = *p.floor;
      md << "| " << p.files.name << " | " << General(f.capture_height_m, 4) << " m | ";
      if (f.fitted_scale) {
        md << General(*f.fitted_scale, 4) << " | " << General(f.ideal_scale, 4) << " | "
           << Percent(*f.scale_error) << " |\n";
      } else {
        md << "– | " << General(f.ideal_scale, 4) << " | floor fit failed: " << f.failure << " |\n";
      }
    }
  }
  return md.str();
}

DepthEvalResult RunDepthEval(const DepthEvalOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const std::vector<DepthPanoramaFiles> panoramas = ListDepthPanoramas(options.folder);
  for (const auto& [name, height] : options.capture_heights_m) {
    const bool known = std::any_of(panoramas.begin(), panoramas.end(),
                                   [&](const DepthPanoramaFiles& p) { return p.name == name; });
    if (!known) {
      std::vector<std::string> names;
      for (const DepthPanoramaFiles& p : panoramas) names.push_back(p.name);
      throw Error("--capture-height-m " + name + "=" + General(height, 6) + ": no panorama " +
                  name + " in " + options.folder.string() + " (it holds " + JoinNames(names) + ")");
    }
  }
  std::vector<std::string> outputs = {"report.md", "report.json"};
  for (const DepthPanoramaFiles& p : panoramas) outputs.push_back(p.name + "_est_depth.exr");
  CheckReportFolder(options.output, options.folder, outputs);

  // Read and check every truth before the network runs.
  std::vector<DepthEvalInput> inputs;
  for (const DepthPanoramaFiles& p : panoramas) {
    inputs.push_back(LoadDepthEvalInput(p, options.units, options.max_depth_m));
    const auto per_name = options.capture_heights_m.find(p.name);
    if (per_name != options.capture_heights_m.end() && inputs.back().truth.relative) {
      throw Error("--capture-height-m " + p.name + "=" + General(per_name->second, 6) + ": " +
                  p.depth.string() +
                  " is relative depth, so the floor-fit scale cannot be checked against it");
    }
  }

  if (options.capture_height_m) {
    // H is for the metric panoramas without a NAME=H of their own.
    const bool used = std::any_of(inputs.begin(), inputs.end(), [&](const DepthEvalInput& in) {
      return !in.truth.relative && !options.capture_heights_m.count(in.files.name);
    });
    const bool all_relative = std::all_of(
        inputs.begin(), inputs.end(), [](const DepthEvalInput& in) { return in.truth.relative; });
    if (!used) {
      throw Error("--capture-height-m " + General(*options.capture_height_m, 6) + ": " +
                  (all_relative ? "every panorama in " + options.folder.string() +
                                      " has relative depth, so there is no floor-fit scale to "
                                      "check (a camera height applies to metric depth only)"
                                : "every metric panorama in " + options.folder.string() +
                                      " has its own NAME=H, so H applies to none"));
    }
  }

  const std::shared_ptr<const DepthNetwork> network = LoadDepthNetwork(options.weights);
  ReportFolderGuard guard(options.output, outputs);
  CreateReportFolder(options.output);
  DepthEvalResult result;
  Progress progress("eval depth", static_cast<int64_t>(inputs.size()));
  for (DepthEvalInput& in : inputs) {
    DepthEvalPanorama p;
    p.files = in.files;
    p.convention = in.convention;
    p.relative = in.truth.relative;
    p.rgb_width = static_cast<int>(in.rgb_width);
    p.rgb_height = static_cast<int>(in.rgb_height);
    p.depth_width = in.truth.depth.width();
    p.depth_height = in.truth.depth.height();
    const DepthMap& truth = in.truth.depth;

    // The network's depth in its own scale, scored raw and median-aligned.
    const ImageF srgb = NetworkInput(ReadColor(in.files.rgb));
    const DepthEstimate estimate = EstimateDepth(srgb, *network, {});
    p.estimate = options.output / (in.files.name + "_est_depth.exr");
    WriteDepth(p.estimate, estimate.depth);
    DepthCompareOptions compare;
    if (!p.relative) compare.max_depth = options.max_depth_m;
    const std::optional<DepthComparison> c = CompareDepth(estimate.depth, truth, compare);
    if (!c) {
      throw Error(in.files.depth.string() +
                  ": no pixel where the true and the estimated depth are both finite and > 0" +
                  (p.relative ? std::string() : " with the truth below --max-depth"));
    }
    p.comparison = *c;

    // The floor fit's scale, where the camera height is known.
    std::optional<double> height;
    if (const auto it = options.capture_heights_m.find(in.files.name);
        it != options.capture_heights_m.end()) {
      height = it->second;
    } else if (!p.relative) {
      height = options.capture_height_m;
    }
    if (height) {
      FloorScaleResult f;
      f.capture_height_m = *height;
      f.ideal_scale = c->scale;
      // The scale `adapt --capture-height-m` would apply, from the same estimate's floor fit
      // (scaling commutes with the upsampling, so the network need not run again).
      if (estimate.floor) {
        f.fitted_scale = estimate.floor->Scale(*height);
        f.scale_error = std::abs(*f.fitted_scale / f.ideal_scale - 1.0);
        f.scaled = CompareDepth(ScaleDepth(estimate.depth, *f.fitted_scale), truth, compare);
      } else {
        f.failure = estimate.floor_failure;
        spdlog::warn("{}: floor fit failed: {}", in.files.rgb.string(), f.failure);
      }
      p.floor = f;
    }
    result.panoramas.push_back(std::move(p));
    progress.Advance();
  }
  result.seconds = Seconds(start);

  // report.json: the same numbers, machine-readable.
  nlohmann::json json = {
      {"mode", "depth"},
      {"folder", options.folder.string()},
      {"weights", options.weights.empty() ? nlohmann::json(nullptr)
                                          : nlohmann::json(options.weights.string())},
      {"units", options.units ? nlohmann::json(DepthConventionName(*options.units))
                              : nlohmann::json(nullptr)},
      {"max_depth_m", options.max_depth_m},
      {"weighting", "equal per pixel"},
      {"alignment", "estimate x median(truth) / median(estimate)"},
      {"seconds", result.seconds}};
  json["panoramas"] = nlohmann::json::array();
  for (const DepthEvalPanorama& p : result.panoramas) {
    nlohmann::json j = DepthComparisonJson(p.comparison);
    j["name"] = p.files.name;
    j["rgb"] = p.files.rgb.string();
    j["depth"] = p.files.depth.string();
    j["estimate"] = p.estimate.string();
    j["convention"] = DepthConventionName(p.convention);
    j["relative"] = p.relative;
    j["raw_meaningful"] = !p.relative;
    j["rmse_units"] = p.relative ? "relative" : "m";
    j["rgb_size"] = {p.rgb_width, p.rgb_height};
    j["depth_size"] = {p.depth_width, p.depth_height};
    j["max_depth_m"] = p.relative ? nlohmann::json(nullptr) : nlohmann::json(options.max_depth_m);
    nlohmann::json floor = nullptr;
    if (p.floor) {
      const FloorScaleResult& f = *p.floor;
      floor = {{"capture_height_m", f.capture_height_m},
               {"ideal_scale", f.ideal_scale},
               {"fitted_scale", f.fitted_scale ? nlohmann::json(*f.fitted_scale) : nullptr},
               {"scale_error", f.scale_error ? nlohmann::json(*f.scale_error) : nullptr},
               {"failure", f.failure.empty() ? nlohmann::json(nullptr) : nlohmann::json(f.failure)},
               {"scaled", f.scaled ? DepthComparisonJson(*f.scaled) : nullptr}};
    }
    j["floor"] = floor;
    json["panoramas"].push_back(j);
  }
  const DepthEvalMeans means = ComputeDepthMeans(result);
  json["mean"] = {{"raw", means.raw.Json()},
                  {"aligned", means.aligned.Json()},
                  {"floor_scaled", means.floor_scaled.Json()}};
  WriteReportFiles(options.output, {{"report.json", json.dump(2) + "\n"},
                                    {"report.md", FormatDepthEvalMarkdown(result, options)}});
  guard.Dismiss();
  return result;
}

// ---------------------------------------------------------------------------------------------
// eval pairs

std::vector<ImagePairFiles> ListImagePairs(const fs::path& folder) {
  struct Found {
    std::vector<fs::path> top, bottom;
  };
  std::map<std::string, Found> found;
  for (const fs::path& file : FolderFiles(folder, "pair folder")) {
    if (!Contains(kDepthEvalColorExtensions, LowerExtension(file))) continue;
    const std::string stem = file.stem().string();
    for (const auto& [end, top] :
         {std::pair{std::string("_top"), true}, std::pair{std::string("_bottom"), false}}) {
      if (!EndsWith(stem, end)) continue;
      const std::string name = stem.substr(0, stem.size() - end.size());
      if (name.empty()) throw Error(file.string() + ": no pair name before " + end);
      (top ? found[name].top : found[name].bottom).push_back(file);
    }
  }
  std::vector<ImagePairFiles> pairs;
  for (const auto& [name, f] : found) {
    for (const auto* list : {&f.top, &f.bottom}) {
      if (list->size() > 1) {
        throw Error((folder / name).string() + ": two " + (list == &f.top ? "top" : "bottom") +
                    " images (" + (*list)[0].filename().string() + " and " +
                    (*list)[1].filename().string() + "); keep one");
      }
    }
    if (f.bottom.empty()) {
      throw Error(f.top[0].string() + ": no " + name + "_bottom image beside it (pairs are " +
                  "NAME_top.png and NAME_bottom.png)");
    }
    if (f.top.empty()) {
      throw Error(f.bottom[0].string() + ": no " + name + "_top image beside it (pairs are " +
                  "NAME_top.png and NAME_bottom.png)");
    }
    pairs.push_back({name, f.top[0], f.bottom[0]});
  }
  if (pairs.empty()) {
    throw Error(folder.string() +
                ": no two-height pair (expected NAME_top.png beside NAME_bottom.png; .jpg, .jpeg, "
                ".exr and .hdr also count)");
  }
  return pairs;
}

ImageF ShiftRows(const ImageF& image, int rows) {
  ImageF out(image.width(), image.height(), image.channels());
  const size_t row_values = static_cast<size_t>(image.width()) * image.channels();
  for (int y = 0; y < image.height(); ++y) {
    const int from = std::clamp(y - rows, 0, image.height() - 1);
    std::copy_n(image.pixel(0, from), row_values, out.pixel(0, y));
  }
  return out;
}

int BestRowShift(const ImageF& image, const ImageF& reference, int max_rows) {
  EL_CHECK(image.SameShape(reference));
  EL_CHECK_GE(max_rows, 0);
  // Every shift of H - 1 rows or more gives the same image (all the edge row): trying them would
  // only cost time (a huge --max-row-shift on a large panorama), and ties keep the smaller one.
  max_rows = std::min(max_rows, std::max(0, image.height() - 1));
  // The best PSNR is the least mean squared error; candidates in the order 0, -1, 1, -2, 2, ...
  // so that a tie keeps the earlier one.
  int best = 0;
  double best_mse = MeanSquaredError(image, reference);
  for (int k = 1; k <= max_rows; ++k) {
    for (const int s : {-k, k}) {
      const double mse = MeanSquaredError(ShiftRows(image, s), reference);
      if (mse < best_mse) {
        best_mse = mse;
        best = s;
      }
    }
  }
  return best;
}

void PairsEvalOptions::Check() const {
  if (folder.empty()) throw Error("no pair folder given");
  if (output.empty()) throw Error("no report folder given (-o)");
  CheckEyeShift(shift_m);
  if (max_row_shift < 0) throw Error("--max-row-shift must be >= 0");
  if (capture_height_m) CheckHeight(*capture_height_m, "--capture-height-m");
}

namespace {

// The fewest rows of a pair: what adapt accepts.
constexpr int kMinPairHeight = kMinPanoramaRows;

// The PSNR of identical images is infinite: capped in means, as in `eyelevel eval`.
double Capped(double psnr_db) { return std::min(psnr_db, kPsnrCapDb); }

// Mean scores of one method over pairs.
struct PairMeans {
  double psnr = 0.0, ssim = 0.0, ws_psnr = 0.0;
  int count = 0;
};

PairMeans MethodMeans(const PairsEvalResult& result, const std::string& method) {
  PairMeans m;
  for (const PairResult& p : result.pairs) {
    const CompareResult& s = p.scores.at(method);
    m.psnr += Capped(s.psnr_db);
    m.ssim += s.ssim;
    m.ws_psnr += Capped(s.ws_psnr_db.value_or(0.0));
    ++m.count;
  }
  if (m.count > 0) {
    m.psnr /= m.count;
    m.ssim /= m.count;
    m.ws_psnr /= m.count;
  }
  return m;
}

std::string Signed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%+.*f", decimals, value);
  return buffer;
}

}  // namespace

std::string FormatPairsEvalMarkdown(const PairsEvalResult& result,
                                    const PairsEvalOptions& options) {
  std::ostringstream md;
  md << "# EyeLevel two-height pairs\n\n";
  md << "Pairs: `" << options.folder.string() << "` (" << result.pairs.size()
     << "); each top image is adapted by " << Signed(options.shift_m, 2)
     << " m and scored against the bottom image. Depth: estimated by the network `"
     << (options.weights.empty() ? std::string("models/depth_net.pt") : options.weights.string())
     << "` from the top image, "
     << (options.capture_height_m ? "scaled by the floor fit with a camera height of " +
                                        General(*options.capture_height_m, 4) + " m"
                                  : std::string("in its own metric scale"))
     << ". *identity*: the top image itself. *row-shift*: the whole top image moved by the "
        "number of rows (within ±"
     << options.max_row_shift
     << ", positive = down, the rows shifted in repeat the edge row) that gives the best PSNR "
        "against the bottom image: an oracle. *parallax*, *ldi*: `eyelevel adapt --method "
        "parallax` and `eyelevel adapt` (LDI, learned inpainting). Metrics as `eyelevel "
        "compare`: sRGB in [0, 1]; SSIM with a Gaussian window (σ = 1.5) wrapping across the "
        "seam; WS-PSNR rows weighted by cos(latitude); PSNR capped at "
     << kPsnrCapDb << " dB in means.\n\n";
  md << "| pair | method | PSNR ↑ | SSIM ↑ | WS-PSNR ↑ | note |\n";
  md << "|---|---|---|---|---|---|\n";
  for (const PairResult& p : result.pairs) {
    for (const std::string& method : kPairMethods) {
      const CompareResult& s = p.scores.at(method);
      std::string note;
      if (method == "row-shift") note = Signed(p.row_shift, 0) + " rows";
      if (method == "parallax" || method == "ldi") note = "depth: " + p.depth_scale;
      md << "| " << p.files.name << " | " << method << " | " << Fixed(s.psnr_db, 2) << " | "
         << Fixed(s.ssim, 4) << " | " << Fixed(s.ws_psnr_db.value_or(std::nan("")), 2) << " | "
         << note << " |\n";
    }
  }
  for (const std::string& method : kPairMethods) {
    const PairMeans m = MethodMeans(result, method);
    md << "| **mean** | " << method << " | " << Fixed(m.psnr, 2) << " | " << Fixed(m.ssim, 4)
       << " | " << Fixed(m.ws_psnr, 2) << " | " << m.count << " pairs |\n";
  }

  md << "\n## Differences\n\n";
  md << "| pair | ldi − parallax: PSNR | SSIM | WS-PSNR | ldi − row-shift: PSNR | SSIM | WS-PSNR "
        "|\n";
  md << "|---|---|---|---|---|---|---|\n";
  const auto diff_cells = [](double psnr, double ssim, double ws) {
    return Signed(psnr, 2) + " dB | " + Signed(ssim, 4) + " | " + Signed(ws, 2) + " dB";
  };
  for (const PairResult& p : result.pairs) {
    const CompareResult& ldi = p.scores.at("ldi");
    md << "| " << p.files.name;
    for (const char* other : {"parallax", "row-shift"}) {
      const CompareResult& o = p.scores.at(other);
      md << " | "
         << diff_cells(Capped(ldi.psnr_db) - Capped(o.psnr_db), ldi.ssim - o.ssim,
                       Capped(ldi.ws_psnr_db.value_or(0.0)) - Capped(o.ws_psnr_db.value_or(0.0)));
    }
    md << " |\n";
  }
  const PairMeans ldi = MethodMeans(result, "ldi");
  md << "| **mean**";
  for (const char* other : {"parallax", "row-shift"}) {
    const PairMeans o = MethodMeans(result, other);
    md << " | " << diff_cells(ldi.psnr - o.psnr, ldi.ssim - o.ssim, ldi.ws_psnr - o.ws_psnr);
  }
  md << " |\n";
  return md.str();
}

PairsEvalResult RunPairsEval(const PairsEvalOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const std::vector<ImagePairFiles> pairs = ListImagePairs(options.folder);
  std::vector<std::string> outputs = {"report.md", "report.json"};
  for (const ImagePairFiles& p : pairs) {
    outputs.push_back(p.name + "_parallax.png");
    outputs.push_back(p.name + "_ldi.png");
  }
  CheckReportFolder(options.output, options.folder, outputs);
  // Check every pair's sizes and pixels, and the network's weights, before the network runs.
  for (const ImagePairFiles& p : pairs) {
    CheckInputFile(p.top, "top image");
    CheckInputFile(p.bottom, "bottom image");
    const ImageHeader top = ReadImageHeader(p.top, "top image");
    const ImageHeader bottom = ReadImageHeader(p.bottom, "bottom image");
    if (top.width != 2 * top.height) {
      throw Error(p.top.string() + ": panorama is " + SizeText(top.width, top.height) +
                  ", not 2:1 (an equirectangular 360 image is twice as wide as it is high)");
    }
    if (top.height < kMinPairHeight) {
      throw Error(p.top.string() + ": panorama is " + SizeText(top.width, top.height) +
                  ", too small to adapt (at least " + SizeText(2 * kMinPairHeight, kMinPairHeight) +
                  ")");
    }
    if (top.width != bottom.width || top.height != bottom.height) {
      throw Error(p.top.string() + " is " + SizeText(top.width, top.height) + " but " +
                  p.bottom.string() + " is " + SizeText(bottom.width, bottom.height));
    }
    // Decoded (and dropped) now, so that a file cut short fails before the network runs.
    DecodeImageFile(p.top, "top image");
    DecodeImageFile(p.bottom, "bottom image");
  }
  LoadDepthNetwork(options.weights);
  ReportFolderGuard guard(options.output, outputs);
  CreateReportFolder(options.output);

  PairsEvalResult result;
  Progress progress("eval pairs", static_cast<int64_t>(pairs.size()));
  for (const ImagePairFiles& files : pairs) {
    PairResult pair;
    pair.files = files;
    const ImageF top = ReadDisplayImage(files.top);
    const ImageF bottom = ReadDisplayImage(files.bottom);
    pair.scores["identity"] = CompareImages(top, bottom);
    pair.row_shift = BestRowShift(top, bottom, options.max_row_shift);
    pair.scores["row-shift"] = CompareImages(ShiftRows(top, pair.row_shift), bottom);

    // The two adapt methods, on the depth the network estimates from the top image.
    std::optional<double> capture_height = options.capture_height_m;
    pair.depth_scale = capture_height ? "floor fit" : "network";
    for (const AdaptMethod method : {AdaptMethod::kParallax, AdaptMethod::kLdi}) {
      const std::string name = method == AdaptMethod::kLdi ? "ldi" : "parallax";
      AdaptOptions adapt;
      adapt.input = files.top;
      adapt.output = options.output / (files.name + "_" + name + ".png");
      adapt.shift_m = options.shift_m;
      adapt.method = method;
      adapt.depth_weights = options.weights;
      adapt.capture_height_m = capture_height;
      try {
        RunAdapt(adapt);
      } catch (const OutOfMemoryError&) {
        throw;
      } catch (const Error& e) {
        // As `eyelevel eval --floor-scale`: a failed floor fit falls back to the network's scale.
        const std::string message = e.what();
        if (!capture_height || message.find("floor fit failed") == std::string::npos) throw;
        const std::string reason = FloorFailureReason(message);
        spdlog::warn("{}: floor fit failed: {}; using the network's scale", files.top.string(),
                     reason);
        pair.depth_scale = "floor fit failed: " + reason + "; network";
        capture_height.reset();
        adapt.capture_height_m.reset();
        RunAdapt(adapt);
      }
      pair.scores[name] = CompareImages(ReadDisplayImage(adapt.output), bottom);
    }
    result.pairs.push_back(std::move(pair));
    progress.Advance();
  }
  result.seconds = Seconds(start);

  nlohmann::json json = {
      {"mode", "pairs"},
      {"folder", options.folder.string()},
      {"shift_m", options.shift_m},
      {"weights", options.weights.empty() ? nlohmann::json(nullptr)
                                          : nlohmann::json(options.weights.string())},
      {"capture_height_m",
       options.capture_height_m ? nlohmann::json(*options.capture_height_m) : nullptr},
      {"max_row_shift", options.max_row_shift},
      {"methods", kPairMethods},
      {"psnr_cap_db", kPsnrCapDb},
      {"seconds", result.seconds}};
  json["pairs"] = nlohmann::json::array();
  for (const PairResult& p : result.pairs) {
    nlohmann::json j = {
        {"name", p.files.name},
        {"top", p.files.top.string()},
        {"bottom", p.files.bottom.string()},
        {"row_shift", p.row_shift},
        {"depth_scale", p.depth_scale},
        {"parallax_image", (options.output / (p.files.name + "_parallax.png")).string()},
        {"ldi_image", (options.output / (p.files.name + "_ldi.png")).string()}};
    for (const std::string& method : kPairMethods) {
      const CompareResult& s = p.scores.at(method);
      j["scores"][method] = {{"psnr_db", Db(s.psnr_db)},
                             {"ssim", s.ssim},
                             {"ws_psnr_db", s.ws_psnr_db ? Db(*s.ws_psnr_db) : nullptr}};
    }
    json["pairs"].push_back(j);
  }
  for (const std::string& method : kPairMethods) {
    const PairMeans m = MethodMeans(result, method);
    json["mean"][method] = {{"psnr_db", m.psnr}, {"ssim", m.ssim}, {"ws_psnr_db", m.ws_psnr}};
  }
  WriteReportFiles(options.output, {{"report.json", json.dump(2) + "\n"},
                                    {"report.md", FormatPairsEvalMarkdown(result, options)}});
  guard.Dismiss();
  return result;
}

}  // namespace eyelevel
