// The `eyelevel` command line: one binary, one subcommand per job.

#include <cstdint>
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/limits.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/memory.h"
#include "eyelevel/util/temp_files.h"
#include "eyelevel/util/threads.h"
#include "eyelevel/util/timer.h"

namespace {

// Exit codes: 0 success, 1 the job failed (bad input, I/O, out of memory), 2 usage error.
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

// " (in 'STAGE')" for the stage an exception left, or "".
std::string StageSuffix() {
  const std::string stage = eyelevel::FailedStage();
  return stage.empty() ? "" : " (in '" + stage + "')";
}

}  // namespace

int main(int argc, char** argv) {
  eyelevel::ConfigureMemoryAllocator();
  CLI::App app{
      "eyelevel: re-render 360-degree photos at the viewer's eye height.\n"
      "Conventions (frames, pixel mapping, depth units, shift sign) are those of DESIGN.md:\n"
      "equirect panoramas are 2:1, depth is radial in metres, a positive shift moves the eye up."};
  eyelevel::InstallTempCleanupOnSignals();
  app.require_subcommand(1);
  // The global options below are also accepted after the subcommand (`compare a b -q`).
  app.fallthrough();
  bool verbose = false, quiet = false;
  int threads = 0;
  int64_t max_pixels = eyelevel::kDefaultMaxImagePixels;
  app.add_flag("-v,--verbose", verbose, "Log timings and details");
  app.add_flag("-q,--quiet", quiet, "Log only warnings and errors; no progress bars");
  app.add_option("-j,--threads", threads, "Worker threads, 1-256 (default 0: all cores)")
      ->check(CLI::Range(0, 256));
  app.add_option("--max-pixels", max_pixels,
                 "Largest image (width x height) read from a file or asked for with --size or "
                 "--perspective; files are checked from their header before decoding")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 32))
      ->capture_default_str();
  app.set_version_flag("--version", "eyelevel 0.1.0");
  eyelevel::RegisterAdaptCommand(app);
  eyelevel::RegisterEstimateCommand(app);
  eyelevel::RegisterCompareCommand(app);
  eyelevel::RegisterSynthCommand(app);
  eyelevel::RegisterEvalCommand(app);
  eyelevel::RegisterLdiCommand(app);
  eyelevel::RegisterExportCommand(app);
  eyelevel::RegisterServeCommand(app);
  eyelevel::RegisterTrainCommand(app);
  app.parse_complete_callback([&] {
    eyelevel::SetVerbosity(quiet     ? eyelevel::Verbosity::kQuiet
                           : verbose ? eyelevel::Verbosity::kVerbose
                                     : eyelevel::Verbosity::kNormal);
    eyelevel::SetNumThreads(threads);
    eyelevel::SetMaxImagePixels(max_pixels);
  });
  // Decoders report problems through our one-line errors; keep OpenCV's own log quiet.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr,
                 "eyelevel: usage error: %s (see eyelevel --help, or eyelevel COMMAND --help)\n",
                 e.what());
    return kExitUsage;
  } catch (const eyelevel::OutOfMemoryError& e) {
    std::fprintf(stderr, "eyelevel: error: out of memory%s allocating %s\n", StageSuffix().c_str(),
                 e.what());
    return kExitFailure;
  } catch (const eyelevel::Error& e) {
    std::fprintf(stderr, "eyelevel: error: %s\n", e.what());
    return kExitFailure;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "eyelevel: error: out of memory%s\n", StageSuffix().c_str());
    return kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eyelevel: error: %s%s\n", e.what(), StageSuffix().c_str());
    return kExitFailure;
  }
  return 0;
}
