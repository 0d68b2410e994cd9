// Temporary outputs that an interrupted run must not leave behind.
//
// Writers create their output under a temporary name and rename it into place (fs.h). While such a
// temporary exists it is registered here; InstallTempCleanupOnSignals() makes SIGINT, SIGTERM,
// SIGHUP and SIGQUIT remove every registered path (files first, then the emptied folders) before
// the process dies of the signal as it would have. SIGKILL cannot be caught: temporaries carry the
// writer's process id, and the next writer in the same folder removes those of processes that no
// longer exist (SweepStaleTemporaries).
#pragma once

#include <filesystem>
#include <string>

namespace eyelevel {

// Installs the signal handlers (once per process; later calls do nothing). The handlers only call
// unlink()/rmdir() on the registered paths (async-signal-safe), then re-raise the signal with its
// default action, so the exit status is the signal's.
void InstallTempCleanupOnSignals();

// Registers one temporary path (a file, or a folder of registered files) for removal on a signal,
// for the lifetime of the object. Destruction unregisters it and removes nothing: the owner either
// renamed the temporary into place or removed it. Thread-safe. At most 256 paths are registered at
// once; beyond that a path is simply not cleaned up on a signal (logged at debug level).
class ScopedTempPath {
 public:
  ScopedTempPath(const std::filesystem::path& path, bool is_folder);
  ~ScopedTempPath();
  ScopedTempPath(const ScopedTempPath&) = delete;
  ScopedTempPath& operator=(const ScopedTempPath&) = delete;

 private:
  int slot_ = -1;  // Index in the registry, -1 when it was full.
};

// The process id a temporary name written by this project carries ("<anything><marker><pid>" with
// optional "-N<ext>" after the pid), or 0 when `name` does not have that form.
int TempOwnerPid(const std::string& name, const std::string& marker);

// True when a process with this id still exists (kill(pid, 0) does not fail with ESRCH).
bool ProcessAlive(int pid);

}  // namespace eyelevel
