// Wall-clock timing of a scope, logged at debug level (shown with --verbose).
#pragma once

#include <chrono>
#include <string>

namespace eyelevel {

// Times a stage of a job ("read inputs", "build LDI"); the name also tells main() which stage an
// exception came out of (FailedStage).
class ScopedTimer {
 public:
  explicit ScopedTimer(std::string what);
  ~ScopedTimer();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

  // Seconds since construction.
  double Seconds() const;

 private:
  std::string what_;
  std::chrono::steady_clock::time_point start_;
  int uncaught_at_start_;
};

// The innermost stage (ScopedTimer name) that an exception propagated out of on this thread, or ""
// when none did. For error messages in main ("out of memory in 'build LDI'").
std::string FailedStage();

}  // namespace eyelevel
