// Error handling: one exception type for failures caused by the outside world (files, options,
// models), and CHECK macros for broken internal invariants.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace eyelevel {

// A failure the user can act on (bad file, bad option, inconsistent inputs). The message is one
// line that names the offending file or option and the problem. Only main() catches it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// An allocation that failed: the message says what was being allocated and its size ("a
// 100000x50000x3 float image, 55.9 GiB"); main() adds the stage that was running.
class OutOfMemoryError : public Error {
 public:
  using Error::Error;
};

// `text` (a library's message, which may span lines) as one trimmed line.
std::string OneLine(const std::string& text);

// "12.3 MiB" / "55.9 GiB": a byte count for messages.
std::string ByteSizeText(double bytes);

namespace internal {
[[noreturn]] void CheckFailed(const char* file, int line, const std::string& message);

template <typename A, typename B>
std::string CheckOpMessage(const char* expr, const A& a, const B& b) {
  std::ostringstream out;
  out << "check failed: " << expr << " (" << a << " vs " << b << ")";
  return out.str();
}
}  // namespace internal

}  // namespace eyelevel

// Invariant checks: they stay on in release builds and abort with the operands printed.
#define EL_CHECK(cond)                                                                          \
  do {                                                                                          \
    if (!(cond)) ::eyelevel::internal::CheckFailed(__FILE__, __LINE__, "check failed: " #cond); \
  } while (0)

#define EL_CHECK_OP(a, op, b)                                                               \
  do {                                                                                      \
    const auto& el_check_a = (a);                                                           \
    const auto& el_check_b = (b);                                                           \
    if (!(el_check_a op el_check_b))                                                        \
      ::eyelevel::internal::CheckFailed(                                                    \
          __FILE__, __LINE__,                                                               \
          ::eyelevel::internal::CheckOpMessage(#a " " #op " " #b, el_check_a, el_check_b)); \
  } while (0)

// Marks a point the code never reaches (e.g. after a switch over every enum value).
#define EL_UNREACHABLE() ::eyelevel::internal::CheckFailed(__FILE__, __LINE__, "unreachable code")

#define EL_CHECK_EQ(a, b) EL_CHECK_OP(a, ==, b)
#define EL_CHECK_NE(a, b) EL_CHECK_OP(a, !=, b)
#define EL_CHECK_LT(a, b) EL_CHECK_OP(a, <, b)
#define EL_CHECK_LE(a, b) EL_CHECK_OP(a, <=, b)
#define EL_CHECK_GT(a, b) EL_CHECK_OP(a, >, b)
#define EL_CHECK_GE(a, b) EL_CHECK_OP(a, >=, b)
