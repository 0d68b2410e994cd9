// Shared pieces of the libFuzzer targets in fuzz/: a per-process scratch folder, writing the
// fuzzer's bytes to a file there, quiet and single-threaded library settings, and the one
// expected outcome of a bad input (eyelevel::Error). Anything else that leaves a target (another
// exception type, a crash, a sanitizer report, a leak, a hang) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "eyelevel/util/error.h"
#include "eyelevel/util/limits.h"
#include "eyelevel/util/temp_dir.h"
#include "eyelevel/util/threads.h"

namespace eyelevel::fuzz {

// Largest image (pixels) the targets let the readers decode (util/limits.h; what
// `eyelevel --max-pixels` sets). With the default, a 16K panorama, a 100-byte header can make a
// run allocate and fill gigabytes for a size the readers accept by design, which slows fuzzing
// down or trips libFuzzer's memory limit. 2^18 = 512 x 512 pixels (16 x 32 x 16 seeds) keeps
// every accepted image cheap; an image decoded past the check still shows up (as memory).
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 18;

// Per-process settings; call once from LLVMFuzzerInitialize. One worker thread keeps the runs
// deterministic (libFuzzer needs that for its coverage feedback) and cheap; OpenCV stays silent,
// as in the eyelevel tool.
inline void InitialiseTarget() {
  SetMaxImagePixels(kMaxImagePixels);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  SetNumThreads(1);
}

// The process's scratch folder, /tmp/eyelevel-fuzz-<name>-XXXXXX; removed at exit.
inline const std::filesystem::path& ScratchDir(const std::string& name) {
  static const TempDir dir("eyelevel-fuzz-" + name + "-");
  return dir.path();
}

// Writes `size` bytes to `path` (replacing it); aborts when it cannot, since nothing would be
// tested otherwise.
inline void WriteBytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
}

// The fuzzer's bytes as a file: written on construction, removed on destruction.
class InputFile {
 public:
  InputFile(const std::filesystem::path& path, const uint8_t* data, size_t size) : path_(path) {
    WriteBytes(path_, data, size);
  }
  ~InputFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs `read`; eyelevel::Error is the expected outcome of a bad input and is swallowed (printed
// when EYELEVEL_FUZZ_VERBOSE is set, to see why seeds are refused). Every other exception
// escapes, so libFuzzer reports it (std::terminate) with the input that threw it.
template <typename F>
void ExpectOnlyError(F&& read) {
  try {
    read();
  } catch (const Error& e) {
    static const bool verbose = std::getenv("EYELEVEL_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "fuzz: Error: %s\n", e.what());
  }
}

}  // namespace eyelevel::fuzz
