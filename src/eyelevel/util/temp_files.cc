#include "eyelevel/util/temp_files.h"

#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>
#include <mutex>

namespace eyelevel {
namespace {

constexpr int kMaxSlots = 256;
constexpr int kFree = 0, kFilling = 1, kActive = 2;

// One registered path. `state` is the only field the handler trusts: it reads the path only when
// the state is kActive, which is set after the path was fully written.
struct Slot {
  std::atomic<int> state{kFree};
  bool is_folder = false;
  char path[PATH_MAX] = {};
};

std::array<Slot, kMaxSlots>& Slots() {
  static std::array<Slot, kMaxSlots> slots;
  return slots;
}

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT};

void RemoveRegisteredAndReraise(int signal_number) {
  std::array<Slot, kMaxSlots>& slots = Slots();
  // Files first, then the folders they were in (rmdir only removes an emptied folder).
  for (const bool folders : {false, true}) {
    for (int i = kMaxSlots - 1; i >= 0; --i) {
      Slot& slot = slots[static_cast<size_t>(i)];
      if (slot.state.load(std::memory_order_acquire) != kActive || slot.is_folder != folders) {
        continue;
      }
      if (folders) {
        rmdir(slot.path);
      } else {
        unlink(slot.path);
      }
    }
  }
  struct sigaction action {};
  action.sa_handler = SIG_DFL;
  sigemptyset(&action.sa_mask);
  sigaction(signal_number, &action, nullptr);
  raise(signal_number);
}

}  // namespace

void InstallTempCleanupOnSignals() {
  static std::once_flag once;
  std::call_once(once, [] {
    Slots();  // Constructed before any handler can run.
    for (const int signal_number : kSignals) {
      struct sigaction previous {};
      sigaction(signal_number, nullptr, &previous);
      if (previous.sa_handler == SIG_IGN) continue;  // e.g. nohup: keep ignoring it.
      struct sigaction action {};
      action.sa_handler = RemoveRegisteredAndReraise;
      sigemptyset(&action.sa_mask);
      for (const int other : kSignals) sigaddset(&action.sa_mask, other);
      sigaction(signal_number, &action, nullptr);
    }
  });
}

ScopedTempPath::ScopedTempPath(const std::filesystem::path& path, bool is_folder) {
  const std::string text = std::filesystem::absolute(path).string();
  if (text.size() >= PATH_MAX) return;
  std::array<Slot, kMaxSlots>& slots = Slots();
  for (int i = 0; i < kMaxSlots; ++i) {
    Slot& slot = slots[static_cast<size_t>(i)];
    int expected = kFree;
    if (!slot.state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) {
      continue;
    }
    std::memcpy(slot.path, text.c_str(), text.size() + 1);
    slot.is_folder = is_folder;
    slot.state.store(kActive, std::memory_order_release);
    slot_ = i;
    return;
  }
  spdlog::debug("{}: not registered for removal on a signal (registry full)", text);
}

ScopedTempPath::~ScopedTempPath() {
  if (slot_ >= 0) Slots()[static_cast<size_t>(slot_)].state.store(kFree, std::memory_order_release);
}

int TempOwnerPid(const std::string& name, const std::string& marker) {
  const size_t at = name.rfind(marker);
  if (at == std::string::npos || marker.empty()) return 0;
  size_t pos = at + marker.size();
  long pid = 0;
  size_t digits = 0;
  while (pos < name.size() && name[pos] >= '0' && name[pos] <= '9' && digits < 10) {
    pid = pid * 10 + (name[pos] - '0');
    ++pos;
    ++digits;
  }
  if (digits == 0 || pid <= 0 || pid > INT_MAX) return 0;
  if (pos < name.size() && name[pos] != '-' && name[pos] != '.') return 0;
  return static_cast<int>(pid);
}

bool ProcessAlive(int pid) {
  if (pid <= 0) return false;
  return kill(pid, 0) == 0 || errno != ESRCH;
}

}  // namespace eyelevel
