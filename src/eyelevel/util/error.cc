#include "eyelevel/util/error.h"

#include <cstdio>
#include <cstdlib>

namespace eyelevel::internal {

void CheckFailed(const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "eyelevel: internal error at %s:%d: %s\n", file, line, message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace eyelevel::internal

namespace eyelevel {

std::string ByteSizeText(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 4) {
    bytes /= 1024.0;
    ++u;
  }
  char text[32];
  std::snprintf(text, sizeof(text), u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
  return text;
}

}  // namespace eyelevel
