#include "eyelevel/util/timer.h"

#include <exception>

#include "eyelevel/util/log.h"

namespace eyelevel {

namespace {
// The first (innermost) stage an exception left on this thread.
thread_local std::string failed_stage;
}  // namespace

ScopedTimer::ScopedTimer(std::string what)
    : what_(std::move(what)),
      start_(std::chrono::steady_clock::now()),
      uncaught_at_start_(std::uncaught_exceptions()) {}

ScopedTimer::~ScopedTimer() {
  if (std::uncaught_exceptions() > uncaught_at_start_) {
    if (failed_stage.empty()) failed_stage = what_;
    return;
  }
  spdlog::debug("{}: {:.1f} ms", what_, Seconds() * 1e3);
}

std::string FailedStage() { return failed_stage; }

double ScopedTimer::Seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace eyelevel
