// The `eyelevel` command line: one binary, one subcommand per job.

#include <cstdio>
#include <exception>
#include <string>

#include <opencv2/core/utils/logger.hpp>

#include "eyelevel/tools/commands.h"
#include "eyelevel/util/error.h"
#include "eyelevel/util/log.h"
#include "eyelevel/util/memory.h"
#include "eyelevel/util/threads.h"

int main(int argc, char** argv) {
  eyelevel::ConfigureMemoryAllocator();
  CLI::App app{
      "eyelevel: re-render 360-degree photos at the viewer's eye height.\n"
      "Conventions (frames, pixel mapping, depth units, shift sign) are those of DESIGN.md:\n"
      "equirect panoramas are 2:1, depth is radial in metres, a positive shift moves the eye up."};
  app.require_subcommand(1);
  bool verbose = false, quiet = false;
  int threads = 0;
  app.add_flag("-v,--verbose", verbose, "Log timings and details");
  app.add_flag("-q,--quiet", quiet, "Log only warnings and errors; no progress bars");
  app.add_option("-j,--threads", threads, "Worker threads (default: all cores)")
      ->check(CLI::NonNegativeNumber);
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
  });
  // Decoders report problems through our one-line errors; keep OpenCV's own log quiet.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const eyelevel::Error& e) {
    std::fprintf(stderr, "eyelevel: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eyelevel: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
