#include "eyelevel/pipeline/batch.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <new>
#include <system_error>

#include <nlohmann/json.hpp>

#include "eyelevel/depth/pano_pose.h"
#include "eyelevel/util/fs.h"
#include "eyelevel/util/log.h"

namespace eyelevel {
namespace {
namespace fs = std::filesystem;

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string DurationText(double seconds) {
  if (seconds < 60.0) return fmt::format("{:.0f} s", seconds);
  if (seconds < 3600.0)
    return fmt::format("{:.0f} min {:02.0f} s", std::floor(seconds / 60.0),
                       std::fmod(seconds, 60.0));
  return fmt::format("{:.0f} h {:02.0f} min", std::floor(seconds / 3600.0),
                     std::fmod(seconds, 3600.0) / 60.0);
}

// The batch's progress on a terminal: one line redrawn in place, with the current file's stage
// and bar, and the batch's bar with the time spent and an ETA; silent when stderr is not a
// terminal or the log is quiet (each file's result line is logged either way).
class BatchDisplay {
 public:
  explicit BatchDisplay(int total)
      : total_(total),
        enabled_(isatty(STDERR_FILENO) && GetVerbosity() != Verbosity::kQuiet),
        start_(std::chrono::steady_clock::now()) {}

  void Begin(int index, const fs::path& input) {
    index_ = index;
    name_ = input.filename().string();
    Stage("start", 0.0);
  }

  void Stage(std::string_view stage, double fraction) {
    if (!enabled_) return;
    const double overall = (index_ + std::clamp(fraction, 0.0, 1.0)) / std::max(1, total_);
    const double elapsed = SecondsSince(start_);
    std::string eta = "ETA -";
    if (overall > 0.02) eta = "ETA " + DurationText(elapsed / overall * (1.0 - overall));
    std::fprintf(stderr, "\r\033[K[%d/%d] %s %s %s | all %s %3.0f%% %s, %s", index_ + 1, total_,
                 name_.c_str(), Bar(fraction, 10).c_str(), std::string(stage).c_str(),
                 Bar(overall, 20).c_str(), 100.0 * overall, DurationText(elapsed).c_str(),
                 eta.c_str());
    std::fflush(stderr);
  }

  // Clears the line before a log line is printed.
  void Clear() {
    if (!enabled_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }

 private:
  static std::string Bar(double fraction, int width) {
    const int filled = static_cast<int>(std::clamp(fraction, 0.0, 1.0) * width);
    return "[" + std::string(filled, '#') + std::string(width - filled, '.') + "]";
  }

  int total_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
  int index_ = 0;
  std::string name_;
};

// Whether `output` is a finished result of `input` with these options (see RunAdaptBatch).
bool AlreadyDone(const fs::path& input, const fs::path& output, const AdaptOptions& options,
                 const std::string& method) {
  std::error_code ec;
  const std::vector<fs::path> files = PanoramaFiles(output, options.cubemap);
  for (const fs::path& file : files) {
    if (!fs::is_regular_file(file, ec)) return false;
  }
  if (!OutputsNewerThan(input, files)) return false;
  const std::string ext = LowerExtension(output);
  if (ext == ".exr") return true;  // No metadata to compare: newer is all we know.
  // The last file is written last: when it is complete, so are the others.
  const std::optional<EyeLevelRecord> record = ReadEyeLevelRecord(files.back());
  if (!record || std::abs(*record->shift_m - options.shift_m) > 1e-9) return false;
  if (record->method != method) return false;
  const std::string cubemap = options.cubemap ? CubemapLayoutName(*options.cubemap) : "";
  if (record->cubemap_layout != cubemap) return false;
  const std::string layout = options.stereo ? StereoLayoutName(*options.stereo) : "";
  if (record->stereo_layout != layout) return false;
  if (options.stereo && (!record->ipd_m || std::abs(*record->ipd_m - options.ipd_m) > 1e-9)) {
    return false;
  }
  return true;
}

// The item's error, prefixed with its input unless the message names the input already.
std::string NamingTheInput(const BatchItem& item) {
  if (item.error.find(item.input.string()) != std::string::npos) return item.error;
  return item.input.string() + ": " + item.error;
}

const char* StatusName(BatchItem::Status status) {
  switch (status) {
    case BatchItem::Status::kDone:
      return "done";
    case BatchItem::Status::kSkipped:
      return "skipped";
    case BatchItem::Status::kFailed:
      return "failed";
  }
  return "failed";
}

}  // namespace

std::vector<fs::path> ExpandBatchInputs(const std::vector<fs::path>& inputs, bool recursive) {
  std::vector<fs::path> files;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (!fs::exists(input, ec)) throw Error(input.string() + ": input does not exist");
    if (!fs::is_directory(input, ec)) {
      files.push_back(input);
      continue;
    }
    std::vector<fs::path> found;
    auto take = [&](const fs::directory_entry& entry) {
      const std::string name = entry.path().filename().string();
      if (name.empty() || name[0] == '.' || !entry.is_regular_file(ec)) return;
      const std::string ext = LowerExtension(entry.path());
      if (std::find(kBatchInputExtensions.begin(), kBatchInputExtensions.end(), ext) !=
          kBatchInputExtensions.end()) {
        found.push_back(entry.path());
      }
    };
    try {
      if (recursive) {
        for (const auto& entry : fs::recursive_directory_iterator(input)) take(entry);
      } else {
        for (const auto& entry : fs::directory_iterator(input)) take(entry);
      }
    } catch (const fs::filesystem_error& e) {
      throw Error(input.string() + ": cannot list the folder: " + e.code().message());
    }
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  if (files.empty()) {
    throw Error("no panorama found in the inputs (a folder gives its " +
                std::string(".png, .jpg, .jpeg, .webp, .tif, .tiff, .exr and .hdr files)"));
  }
  return files;
}

std::string DefaultBatchNameTemplate(const BatchNameFields& fields) {
  return fields.eye_height_m ? "{stem}_eye{eye_mm}mm.{ext}" : "{stem}_shift{shift_mm}mm.{ext}";
}

std::string BatchOutputName(const fs::path& input, const std::string& name_template,
                            const BatchNameFields& fields) {
  const std::string in_ext = LowerExtension(input);
  std::string ext = "png";
  if (in_ext != ".hdr" && std::find(kBatchInputExtensions.begin(), kBatchInputExtensions.end(),
                                    in_ext) != kBatchInputExtensions.end()) {
    ext = input.extension().string().substr(1);
  } else if (in_ext == ".hdr") {
    ext = "exr";
  }
  std::string name;
  for (size_t i = 0; i < name_template.size(); ++i) {
    const char c = name_template[i];
    if (c != '{') {
      if (c == '}') throw Error("--name '" + name_template + "': unmatched '}'");
      name += c;
      continue;
    }
    const size_t close = name_template.find('}', i);
    if (close == std::string::npos) throw Error("--name '" + name_template + "': unclosed '{'");
    const std::string field = name_template.substr(i + 1, close - i - 1);
    if (field == "stem") {
      name += input.stem().string();
    } else if (field == "ext") {
      name += ext;
    } else if (field == "shift_mm") {
      name += fmt::format("{:+d}", static_cast<int>(std::lround(fields.shift_m * 1000.0)));
    } else if (field == "eye_mm") {
      if (!fields.eye_height_m) {
        throw Error("--name '" + name_template +
                    "': {eye_mm} needs the eye height (--capture-height-m and --eye-height-m)");
      }
      name += std::to_string(std::lround(*fields.eye_height_m * 1000.0));
    } else {
      throw Error("--name '" + name_template + "': unknown placeholder {" + field +
                  "} (valid: {stem}, {ext}, {shift_mm}, {eye_mm})");
    }
    i = close;
  }
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos) {
    throw Error("--name '" + name_template + "' gives '" + name + "' for " + input.string() +
                ", not a file name");
  }
  return name;
}

void BatchOptions::Check() const {
  if (inputs.empty()) throw Error("no input panorama given");
  if (output_dir.empty()) throw Error("a batch needs --output-dir");
  std::error_code ec;
  if (!fs::is_directory(output_dir, ec)) {
    throw Error(output_dir.string() + ": output folder does not exist");
  }
}

BatchReport RunBatch(const std::vector<fs::path>& files, const BatchOptions& batch,
                     const std::string& name_template, const BatchNameFields& fields,
                     const BatchJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  BatchReport report;
  report.items.resize(files.size());
  std::map<fs::path, size_t> claimed;  // Output -> the item that writes it.
  for (size_t i = 0; i < files.size(); ++i) {
    BatchItem& item = report.items[i];
    item.input = files[i];
    try {
      item.output = batch.output_dir / BatchOutputName(files[i], name_template, fields);
      const auto [it, fresh] = claimed.emplace(fs::absolute(item.output).lexically_normal(), i);
      if (!fresh) {
        throw Error(item.output.string() + ": also the output of " +
                    report.items[it->second].input.string() +
                    " (use {ext} or a --name that tells them apart)");
      }
    } catch (const Error& e) {
      item.status = BatchItem::Status::kFailed;
      item.error = e.what();
    }
  }

  BatchDisplay display(static_cast<int>(files.size()));
  for (size_t i = 0; i < report.items.size(); ++i) {
    BatchItem& item = report.items[i];
    const std::string tag = fmt::format("[{}/{}]", i + 1, report.items.size());
    if (!item.error.empty()) {
      display.Clear();
      spdlog::error("{} {}", tag, NamingTheInput(item));
      continue;
    }
    if (!batch.force && job.already_done && job.already_done(item)) {
      item.status = BatchItem::Status::kSkipped;
      display.Clear();
      spdlog::info("{} {}: already done ({}; --force redoes it)", tag, item.input.string(),
                   item.output.string());
      continue;
    }
    const auto item_start = std::chrono::steady_clock::now();
    display.Begin(static_cast<int>(i), item.input);
    try {
      job.run(item,
              [&](std::string_view stage, double fraction) { display.Stage(stage, fraction); });
      item.status = BatchItem::Status::kDone;
    } catch (const std::bad_alloc&) {
      item.status = BatchItem::Status::kFailed;
      item.error = item.input.string() + ": out of memory";
    } catch (const std::exception& e) {
      // eyelevel::Error carries the one-line message; anything else is reported the same way
      // so one bad file never ends the batch.
      item.status = BatchItem::Status::kFailed;
      item.error = e.what();
    }
    item.seconds = SecondsSince(item_start);
    display.Clear();
    if (item.status != BatchItem::Status::kDone) {
      spdlog::error("{} {}", tag, NamingTheInput(item));
    } else if (item.hole_fraction) {
      spdlog::info("{} {} -> {} ({:.2f} s, {:.2f}% disoccluded)", tag, item.input.string(),
                   item.output.string(), item.seconds, 100.0 * *item.hole_fraction);
    } else {
      spdlog::info("{} {} -> {} ({:.2f} s)", tag, item.input.string(), item.output.string(),
                   item.seconds);
    }
  }
  display.Clear();
  for (const BatchItem& item : report.items) {
    report.done += item.status == BatchItem::Status::kDone;
    report.skipped += item.status == BatchItem::Status::kSkipped;
    report.failed += item.status == BatchItem::Status::kFailed;
  }
  report.seconds = SecondsSince(t0);
  return report;
}

bool OutputsNewerThan(const fs::path& input, const std::vector<fs::path>& outputs) {
  std::error_code ec;
  const auto in_time = fs::last_write_time(input, ec);
  if (ec) return false;
  for (const fs::path& output : outputs) {
    const auto out_time = fs::last_write_time(output, ec);
    if (ec || out_time < in_time) return false;
  }
  return true;
}

fs::path BatchInputPath(const fs::path& input, const std::string& path_template,
                        const std::string& option) {
  std::string path;
  bool has_stem = false;
  for (size_t i = 0; i < path_template.size(); ++i) {
    if (path_template[i] != '{') {
      path += path_template[i];
      continue;
    }
    const size_t close = path_template.find('}', i);
    if (close == std::string::npos || path_template.compare(i, close - i + 1, "{stem}") != 0) {
      throw Error(option + " '" + path_template + "': a batch takes {stem} only in it");
    }
    path += input.stem().string();
    has_stem = true;
    i = close;
  }
  if (!has_stem) {
    throw Error(option + " '" + path_template +
                "' names one file for every panorama of the batch; give a path with {stem}, "
                "e.g. depths/{stem}_depth.exr");
  }
  return path;
}

std::vector<fs::path> ExpandLdiInputs(const std::vector<fs::path>& inputs, bool recursive) {
  std::vector<fs::path> folders;
  std::error_code ec;
  auto is_ldi = [&](const fs::path& folder) {
    return fs::is_regular_file(folder / "manifest.json", ec);
  };
  for (const fs::path& input : inputs) {
    if (!fs::exists(input, ec)) throw Error(input.string() + ": input does not exist");
    if (!fs::is_directory(input, ec)) {
      throw Error(input.string() + ": not an LDI folder (a batch of exports takes LDI folders)");
    }
    if (is_ldi(input)) {
      folders.push_back(input);
      continue;
    }
    std::vector<fs::path> found;
    // Takes an LDI folder, and says whether to look inside a folder that is not one.
    auto take = [&](const fs::directory_entry& entry) {
      const std::string name = entry.path().filename().string();
      if (name.empty() || name[0] == '.' || !entry.is_directory(ec)) return false;
      if (is_ldi(entry.path())) {
        found.push_back(entry.path());
        return false;
      }
      return true;
    };
    try {
      if (recursive) {
        for (auto it = fs::recursive_directory_iterator(input);
             it != fs::recursive_directory_iterator(); ++it) {
          if (!take(*it) && it->is_directory(ec)) it.disable_recursion_pending();
        }
      } else {
        for (const auto& entry : fs::directory_iterator(input)) take(entry);
      }
    } catch (const fs::filesystem_error& e) {
      throw Error(input.string() + ": cannot list the folder: " + e.code().message());
    }
    std::sort(found.begin(), found.end());
    folders.insert(folders.end(), found.begin(), found.end());
  }
  if (folders.empty()) throw Error("no LDI folder (with a manifest.json) found in the inputs");
  return folders;
}

BatchReport RunAdaptBatch(const AdaptOptions& adapt, const BatchOptions& batch) {
  batch.Check();
  if (!adapt.depth.empty() || !adapt.labels.empty() || !adapt.boundary.empty() ||
      !adapt.labels_out.empty() || !adapt.estimated_depth_out.empty() ||
      !adapt.hole_mask_out.empty() || !adapt.depth_out.empty() || !adapt.ldi_out.empty() ||
      !adapt.export_glb.empty() || !adapt.inspect_out.empty()) {
    throw Error(
        "a batch estimates depth and writes panoramas (and --perspective views) only: "
        "--depth, --labels, --boundary and the per-file outputs (--labels-out, "
        "--estimated-depth-out, --hole-mask-out, --depth-out, --ldi-out, --export-glb, "
        "--inspect-out) take one panorama");
  }
  const std::vector<fs::path> files = ExpandBatchInputs(batch.inputs, batch.recursive);
  BatchNameFields fields;
  fields.shift_m = adapt.shift_m;
  if (adapt.capture_height_m) fields.eye_height_m = *adapt.capture_height_m + adapt.shift_m;
  const std::string name_template =
      batch.name_template.empty() ? DefaultBatchNameTemplate(fields) : batch.name_template;
  const std::string method = adapt.method == AdaptMethod::kParallax
                                 ? "parallax"
                                 : "ldi (" + std::string(InpainterKindName(adapt.inpainter)) + ")";
  AdaptModels models;
  BatchJob job;
  job.already_done = [&](const BatchItem& item) {
    return AlreadyDone(item.input, item.output, adapt, method);
  };
  job.run = [&](BatchItem& item, const AdaptStageCallback& on_stage) {
    AdaptOptions options = adapt;
    options.input = item.input;
    options.output = item.output;
    item.hole_fraction = RunAdapt(options, &models, on_stage).hole_fraction;
  };
  return RunBatch(files, batch, name_template, fields, job);
}

nlohmann::json BatchReportJson(const BatchReport& report) {
  nlohmann::json items = nlohmann::json::array();
  for (const BatchItem& item : report.items) {
    nlohmann::json j = {{"input", item.input.string()},
                        {"output", item.output.string()},
                        {"status", StatusName(item.status)},
                        {"seconds", item.seconds}};
    if (!item.error.empty()) j["error"] = item.error;
    if (item.status == BatchItem::Status::kDone && item.hole_fraction) {
      j["hole_fraction"] = *item.hole_fraction;
    }
    items.push_back(std::move(j));
  }
  return {{"done", report.done},
          {"skipped", report.skipped},
          {"failed", report.failed},
          {"seconds", report.seconds},
          {"items", std::move(items)}};
}

}  // namespace eyelevel
