// File-system helpers shared by every writer: atomic output and input/output path checks.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace eyelevel {

// Writes a file atomically: `write` is called with a temporary path in the same folder that keeps
// the final extension (so format-by-extension writers work), and the temporary file is renamed to
// `path` only if `write` returns normally. On failure the temporary file is removed and the
// error propagates; `path` is never left half-written. The temporary
// (".STEM.eyelevel-tmp<pid>-<n>.EXT") is removed on SIGINT / SIGTERM (temp_files.h), and those
// of killed processes are removed by the next write into the folder. When `path` is a symbolic
// link, the file it points to is replaced and the link kept. Throws Error if the folder is
// missing or `path` names something other than a regular file (a folder, a FIFO, a device).
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmp_path)>& write);

// The temporary folder of ReplaceFolderAtomically, handed to its writer. Files the writer puts in
// it should be named through File(), which registers them for removal on a signal.
class StagingFolder {
 public:
  virtual ~StagingFolder() = default;
  // The temporary folder itself.
  virtual const std::filesystem::path& path() const = 0;
  // path() / name, registered for removal on SIGINT / SIGTERM until the folder is in place.
  virtual std::filesystem::path File(const std::string& name) = 0;
};

// Writes the folder `path` atomically: `write` fills a temporary sibling folder
// ("NAME.eyelevel-tmp<pid>"), which then replaces `path`. An existing `path` is replaced only if
// `is_replaceable(path)` returns normally (it throws Error to refuse, saying why); a symbolic link
// or a non-folder at `path` is always refused. The replacement renames the old folder aside
// ("NAME.eyelevel-old<pid>"), renames the new one in, then deletes the old one, with SIGINT /
// SIGTERM held off between the renames; a run killed in between is repaired by the next call for
// the same `path` (the old folder is restored if the new one never arrived). On failure the
// temporary folder is removed and `path` is untouched.
void ReplaceFolderAtomically(
    const std::filesystem::path& path,
    const std::function<void(const std::filesystem::path&)>& is_replaceable,
    const std::function<void(StagingFolder& staging)>& write);

// Throws Error unless `path` names an existing regular file; `what` names its role ("input
// panorama", "depth map") in the message.
void CheckInputFile(const std::filesystem::path& path, const std::string& what);

// What an output path is meant to become.
enum class OutputKind { kFile, kFolder };

// Throws Error if the folder of an output file does not exist (an output folder's parent is left
// to its writer, which may create it); if `output` is the same file as any of
// `inputs` or lies inside an input folder, or an output folder holds an input (outputs never
// overwrite inputs); or if `output` exists
// and is not what `kind` says (a FIFO, device or folder given as an output file; a file given as
// an output folder).
void CheckOutputPath(const std::filesystem::path& output,
                     const std::vector<std::filesystem::path>& inputs,
                     OutputKind kind = OutputKind::kFile);

// Lower-case extension of `path` including the dot (".png"), or "" when there is none.
std::string LowerExtension(const std::filesystem::path& path);

// Keeps the header and the rows whose first comma-separated value is <= last_step of a training
// curve CSV (a resumed run rewrites the rest); a missing file is left alone.
void TrimCurveAfterStep(const std::filesystem::path& csv, int64_t last_step);

}  // namespace eyelevel
