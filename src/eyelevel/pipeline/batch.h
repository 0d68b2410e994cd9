// Many panoramas in one process (`eyelevel adapt a.jpg b.jpg folder/ --output-dir out/`): the
// networks are loaded once, every file gets its own line (and, on a terminal, a progress bar per
// file and overall with an ETA), a bad file is recorded and the batch goes on, and a re-run skips
// the outputs that are already done. The summary says how many were done, skipped and failed,
// and why; as JSON on request.
#pragma once

#include <filesystem>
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
  double hole_fraction = 0.0;
};

struct BatchReport {
  std::vector<BatchItem> items;
  int done = 0;
  int skipped = 0;
  int failed = 0;
  double seconds = 0.0;
};

// Runs `adapt` (its per-file input and output replaced) on every input of `batch`. Per-file
// side outputs (depth, labels, boundary, LDI, glb, masks, inspection sheets) are refused: a batch
// estimates depth and writes the panorama (and its perspective views). An output is skipped as
// done when it exists, is newer than its input and, for PNG and JPEG, its EyeLevel XMP records
// the same shift, method and stereo layout (`force` redoes it).
BatchReport RunAdaptBatch(const AdaptOptions& adapt, const BatchOptions& batch);

// The report as JSON: {"done", "skipped", "failed", "seconds", "items": [{"input", "output",
// "status": "done"|"skipped"|"failed", "error", "seconds", "hole_fraction"}]}.
nlohmann::json BatchReportJson(const BatchReport& report);

}  // namespace eyelevel
