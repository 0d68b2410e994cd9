#include "eyelevel/util/fs.h"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include "eyelevel/util/error.h"
#include "eyelevel/util/temp_files.h"

namespace eyelevel {
namespace fs = std::filesystem;

namespace {

fs::path ParentOrCurrent(const fs::path& path) {
  const fs::path parent = path.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

constexpr const char* kTempFileMarker = ".eyelevel-tmp";    // .STEM.eyelevel-tmp<pid>-<n>.EXT
constexpr const char* kTempFolderMarker = ".eyelevel-tmp";  // NAME.eyelevel-tmp<pid>
constexpr const char* kOldFolderMarker = ".eyelevel-old";   // NAME.eyelevel-old<pid>

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

// True when `path` is `folder` or lies below it (both resolved through symbolic links).
bool IsInside(const fs::path& path, const fs::path& folder) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  const fs::path f = fs::weakly_canonical(fs::absolute(folder, ec), ec);
  if (ec || f.empty()) return false;
  auto pi = p.begin();
  for (auto fi = f.begin(); fi != f.end(); ++fi, ++pi) {
    if (fi->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *fi) return false;
  }
  return true;
}

// What a non-regular file is, for messages.
std::string KindOf(const fs::file_status& status) {
  switch (status.type()) {
    case fs::file_type::directory:
      return "a folder";
    case fs::file_type::fifo:
      return "a FIFO";
    case fs::file_type::socket:
      return "a socket";
    case fs::file_type::block:
    case fs::file_type::character:
      return "a device";
    default:
      return "not a regular file";
  }
}

// Removes, once per folder and process, the temporaries that processes which no longer exist
// left in `folder` (killed with SIGKILL, or by a power cut): files named
// ".*.eyelevel-tmp<pid>-<n>*" and folders "*.eyelevel-tmp<pid>". A folder renamed aside
// ("NAME.eyelevel-old<pid>") is put back as NAME when NAME is missing (the run died between
// its two renames), else removed.
void SweepStaleTemporaries(const fs::path& folder) {
  static std::mutex mutex;
  static std::set<std::string> swept;
  std::error_code ec;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (!swept.insert(fs::weakly_canonical(folder, ec).string()).second) return;
  }
  const int self = getpid();
  const auto stale = [self](int pid) { return pid != 0 && pid != self && !ProcessAlive(pid); };
  // The pid of a folder name that ends in exactly `marker` + digits, else 0.
  const auto folder_pid = [](const std::string& name, const std::string& marker) {
    const int pid = TempOwnerPid(name, marker);
    const bool exact =
        pid != 0 && name.size() == name.rfind(marker) + marker.size() + std::to_string(pid).size();
    return exact ? pid : 0;
  };
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path entry = it->path();
    const std::string name = entry.filename().string();
    std::error_code entry_ec;
    if (it->is_symlink(entry_ec)) continue;
    if (it->is_directory(entry_ec)) {
      if (const int pid = folder_pid(name, kOldFolderMarker); stale(pid)) {
        const fs::path original = folder / name.substr(0, name.rfind(kOldFolderMarker));
        if (!fs::exists(fs::symlink_status(original, entry_ec))) {
          fs::rename(entry, original, entry_ec);
          spdlog::warn("{}: restored, an interrupted run of process {} had moved it aside",
                       original.string(), pid);
        } else {
          fs::remove_all(entry, entry_ec);
        }
      } else if (stale(folder_pid(name, kTempFolderMarker))) {
        fs::remove_all(entry, entry_ec);
        spdlog::debug("removed {}, left by an interrupted run", entry.string());
      }
    } else if (it->is_regular_file(entry_ec) && name.size() > 1 && name[0] == '.' &&
               stale(TempOwnerPid(name, kTempFileMarker))) {
      fs::remove(entry, entry_ec);
      spdlog::debug("removed {}, left by an interrupted run", entry.string());
    }
  }
}

// Blocks the signals that clean up temporaries for the lifetime of the object (on this thread).
class HoldCleanupSignals {
 public:
  HoldCleanupSignals() {
    sigset_t set;
    sigemptyset(&set);
    for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaddset(&set, s);
    pthread_sigmask(SIG_BLOCK, &set, &previous_);
  }
  ~HoldCleanupSignals() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  HoldCleanupSignals(const HoldCleanupSignals&) = delete;
  HoldCleanupSignals& operator=(const HoldCleanupSignals&) = delete;

 private:
  sigset_t previous_;
};

// The staging folder of ReplaceFolderAtomically: registers itself and its files for removal on a
// signal until Forget().
class Staging final : public StagingFolder {
 public:
  explicit Staging(fs::path path) : path_(std::move(path)) {
    self_ = std::make_unique<ScopedTempPath>(path_, /*is_folder=*/true);
  }
  const fs::path& path() const override { return path_; }
  fs::path File(const std::string& name) override {
    fs::path file = path_ / name;
    files_.push_back(std::make_unique<ScopedTempPath>(file, /*is_folder=*/false));
    return file;
  }
  void Forget() {
    files_.clear();
    self_.reset();
  }

 private:
  fs::path path_;
  std::unique_ptr<ScopedTempPath> self_;
  std::vector<std::unique_ptr<ScopedTempPath>> files_;
};

// Throws Error unless the folder that will hold `path` exists.
void CheckOutputFolder(const fs::path& path) {
  const fs::path folder = ParentOrCurrent(path);
  std::error_code ec;
  if (fs::is_directory(folder, ec)) return;
  throw Error(path.string() + ": output folder " + folder.string() +
              (fs::exists(folder, ec) ? " is not a folder" : " does not exist"));
}

}  // namespace

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  std::error_code ec;
  // A symbolic link keeps pointing where it did: the file it names is the one replaced.
  fs::path target = path;
  if (fs::is_symlink(fs::symlink_status(path, ec))) {
    target = fs::weakly_canonical(fs::absolute(path), ec);
    if (ec || !fs::exists(target, ec)) {
      throw Error(path.string() + ": is a symbolic link to a missing file");
    }
  }
  CheckOutputFolder(target);
  const fs::file_status status = fs::status(target, ec);
  if (fs::exists(status) && !fs::is_regular_file(status)) {
    throw Error(path.string() + ": cannot write: it is " + KindOf(status));
  }
  const fs::path folder = ParentOrCurrent(target);
  SweepStaleTemporaries(folder);
  static std::atomic<int> counter{0};
  const fs::path tmp =
      folder / ("." + target.stem().string() + kTempFileMarker + std::to_string(getpid()) + "-" +
                std::to_string(counter++) + target.extension().string());
  const ScopedTempPath registered(tmp, /*is_folder=*/false);
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string() + ": cannot write (" + ec.message() + ")");
  }
}

void ReplaceFolderAtomically(const fs::path& path,
                             const std::function<void(const fs::path&)>& is_replaceable,
                             const std::function<void(StagingFolder&)>& write) {
  if (path.empty()) throw Error("output folder path is empty");
  const fs::path parent = ParentOrCurrent(path);
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw Error(path.string() + ": output folder " + parent.string() + " does not exist");
  }
  const fs::path name = path.filename().empty() ? path.parent_path().filename() : path.filename();
  const fs::path target = parent / name;
  SweepStaleTemporaries(parent);
  const fs::file_status existing = fs::symlink_status(target, ec);
  if (fs::exists(existing)) {
    if (fs::is_symlink(existing)) {
      throw Error("refusing to replace " + path.string() + ": it is a symbolic link");
    }
    if (!fs::is_directory(existing)) {
      throw Error("refusing to replace " + path.string() + ": it exists and is " +
                  (fs::is_regular_file(existing) ? std::string("a file") : KindOf(existing)));
    }
    is_replaceable(target);
  }
  const std::string pid = std::to_string(getpid());
  const fs::path tmp = parent / (name.string() + kTempFolderMarker + pid);
  const fs::path aside = parent / (name.string() + kOldFolderMarker + pid);
  fs::remove_all(tmp, ec);  // Ours by name: a leftover of this very process id.
  Staging staging(tmp);
  if (!fs::create_directory(tmp, ec)) {
    throw Error("cannot create " + tmp.string() + ": " + (ec ? ec.message() : "it exists"));
  }
  try {
    write(staging);
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
  {
    const HoldCleanupSignals hold;
    const bool had_old = fs::exists(fs::symlink_status(target, ec));
    if (had_old) {
      fs::rename(target, aside, ec);
      if (ec) {
        fs::remove_all(tmp, ec);
        throw Error("cannot replace " + path.string() + ": " + ec.message());
      }
    }
    fs::rename(tmp, target, ec);
    if (ec) {
      const std::string why = ec.message();
      if (had_old) fs::rename(aside, target, ec);
      fs::remove_all(tmp, ec);
      throw Error("cannot write " + path.string() + ": " + why);
    }
    staging.Forget();
  }
  fs::remove_all(aside, ec);
}

void CheckInputFile(const fs::path& path, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error(path.string() + ": " + what + " does not exist");
  if (!fs::is_regular_file(path, ec)) throw Error(path.string() + ": " + what + " is not a file");
  if (access(path.c_str(), R_OK) != 0)
    throw Error(path.string() + ": " + what + " is not readable");
}

void CheckOutputPath(const fs::path& output, const std::vector<fs::path>& inputs, OutputKind kind) {
  if (kind == OutputKind::kFile) CheckOutputFolder(output);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    if (SameFile(output, input)) {
      throw Error(output.string() + ": output path is the same file as input " + input.string());
    }
    std::error_code ec;
    if (fs::is_directory(input, ec) && IsInside(output, input)) {
      throw Error(output.string() + ": output path is inside the input folder " + input.string());
    }
    if (kind == OutputKind::kFolder && IsInside(input, output)) {
      throw Error(output.string() + ": output folder holds the input " + input.string());
    }
  }
  std::error_code ec;
  const fs::file_status status = fs::status(output, ec);
  if (!fs::exists(status)) return;
  if (kind == OutputKind::kFile && !fs::is_regular_file(status)) {
    throw Error(output.string() + ": cannot write the output there: it is " + KindOf(status));
  }
  if (kind == OutputKind::kFolder && !fs::is_directory(status)) {
    throw Error(output.string() + ": cannot write the output folder there: it is " +
                (fs::is_regular_file(status) ? std::string("a file") : KindOf(status)));
  }
}

void TrimCurveAfterStep(const std::filesystem::path& csv, int64_t last_step) {
  std::ifstream in(csv);
  if (!in) return;
  std::vector<std::string> keep;
  std::string line;
  while (std::getline(in, line)) {
    if (keep.empty() || std::stoll(line.substr(0, line.find(','))) <= last_step) {
      keep.push_back(line);
    }
  }
  in.close();
  std::ofstream out(csv, std::ios::trunc);
  for (const std::string& l : keep) out << l << "\n";
}

}  // namespace eyelevel
