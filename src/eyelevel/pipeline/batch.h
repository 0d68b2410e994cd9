// Many panoramas in one process (`eyelevel adapt a.jpg b.jpg folder/ --output-dir out/`): the
// networks are loaded once, every file gets its own line (and, on a terminal, a progress bar per
// file and overall with an ETA), a bad file is recorded and the batch goes on, and a re-run skips
// the outputs that are already done. The summary says how many were done, skipped and failed,
// and why; as JSON on request.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "eyelevel/pipeline/adapt.h"

namespace eyelevel {

// File extensions a batch takes from a folder (lower case): the panorama formats ReadColor reads.
inline const std::vector<std::string> kBatchInputExtensions = {".png", ".jpg",  ".jpeg", ".webp",
                                                               ".tif", ".tiff", ".exr",  ".hdr"};

// The files of `inputs`: files as given (any extension: a wrong one fails as that item), and
// the panoramas (kBatchInputExtensions) of folders, sorted by path, in subfolders too when
// `recursive`. Hidden files (".name") in folders are left out. Throws Error for an input that
// does not exist, and when nothing is found.
std::vector<std::filesystem::path> ExpandBatchInputs(
    const std::vector<std::filesystem::path>& inputs, bool recursive);

// What an output name template may use: {stem} (the input's name without extension), {ext}
// (the output format: the input's, exr for .hdr, png for any other), {shift_mm} (the eye shift in
// signed millimetres, e.g. +250) and {eye_mm} (the eye height in millimetres; only with a known
// capture height).
struct BatchNameFields {
  double shift_m = 0.0;
  std::optional<double> eye_height_m;
};

// The default template: "{stem}_eye{eye_mm}mm.{ext}" when the eye height is known, else
// "{stem}_shift{shift_mm}mm.{ext}".
std::string DefaultBatchNameTemplate(const BatchNameFields& fields);

// Fills `name_template` for `input`. Throws Error for an unknown or unavailable placeholder, an
// unclosed brace, or a result that is not a plain file name (empty, with a '/', "." or "..").
std::string BatchOutputName(const std::filesystem::path& input, const std::string& name_template,
                            const BatchNameFields& fields);

struct BatchOptions {
  std::vector<std::filesystem::path> inputs;  // Files and folders.
  bool recursive = false;                     // Also the subfolders of folder inputs.
  std::filesystem::path output_dir;           // Must exist.
  std::string name_template;                  // Empty = DefaultBatchNameTemplate.
  bool force = false;                         // Redo outputs that are already done.

  // Throws Error when the options cannot describe a batch.
  void Check() const;
};

struct BatchItem {
  enum class Status { kDone, kSkipped, kFailed };
  std::filesystem::path input;
  std::filesystem::path output;  // Empty when the name could not be made.
  Status status = Status::kFailed;
  std::string error;  // Why it failed (the one-line message).
  double seconds = 0.0;
  std::optional<double> hole_fraction;  // adapt: the share of output pixels disoccluded.
};

struct BatchReport {
  std::vector<BatchItem> items;
  int done = 0;
  int skipped = 0;
  int failed = 0;
  double seconds = 0.0;
};

// What a batch does to each file (RunBatch): `run` makes item.output from item.input, reporting
// its stages to `on_stage`, and throws on failure (it may fill item.hole_fraction);
// `already_done` says whether item.output already holds a finished result of item.input (then
// the item is skipped unless BatchOptions::force).
struct BatchJob {
  std::function<void(BatchItem& item, const AdaptStageCallback& on_stage)> run;
  std::function<bool(const BatchItem& item)> already_done;
};

// Runs `job` on each of `files` in order, with each output named in batch.output_dir by
// `name_template` (BatchOutputName with `fields`). Two inputs that would write the same output
// fail; a failing item is logged and recorded, and the batch goes on; each finished item gets a
// line, and a terminal a progress bar per file and overall with an ETA.
BatchReport RunBatch(const std::vector<std::filesystem::path>& files, const BatchOptions& batch,
                     const std::string& name_template, const BatchNameFields& fields,
                     const BatchJob& job);

// Whether every one of `outputs` exists and was modified no earlier than `input` (a folder
// counts by its own time).
bool OutputsNewerThan(const std::filesystem::path& input,
                      const std::vector<std::filesystem::path>& outputs);

// A per-file input of a batch given as a path template, e.g. `--depth 'depths/{stem}.exr'`:
// {stem} is replaced by the panorama's name without extension. Throws Error naming `option`
// when the template has no {stem} (every panorama would read the same file) or another
// placeholder.
std::filesystem::path BatchInputPath(const std::filesystem::path& input,
                                     const std::string& path_template, const std::string& option);

// The LDI folders of `inputs` (an `export` batch): a folder that holds an LDI (its manifest) as
// given, and the LDI folders inside any other folder, sorted, in deeper subfolders too when
// `recursive`. Throws Error for an input that does not exist or is not a folder, and when no
// LDI is found.
std::vector<std::filesystem::path> ExpandLdiInputs(const std::vector<std::filesystem::path>& inputs,
                                                   bool recursive);

// Runs `adapt` (its per-file input and output replaced) on every input of `batch`. Per-file
// side outputs (depth, labels, boundary, LDI, glb, masks, inspection sheets) are refused: a batch
// estimates depth and writes the panorama (and its perspective views). An output is skipped as
// done when it exists, is newer than its input and, for PNG and JPEG, its EyeLevel XMP records
// the same shift, method and stereo layout (`force` redoes it).
BatchReport RunAdaptBatch(const AdaptOptions& adapt, const BatchOptions& batch);

// The report as JSON: {"done", "skipped", "failed", "seconds", "items": [{"input", "output",
// "status": "done"|"skipped"|"failed", "error", "seconds", "hole_fraction" (adapt)}]}.
nlohmann::json BatchReportJson(const BatchReport& report);

}  // namespace eyelevel
