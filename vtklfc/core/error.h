// Errors inside the library are exceptions that carry their context (file being read,
// argument, invariant). They are translated at the boundary: CLI exit code + message, Qt
// dialog, VTK error. Library code never calls exit().
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace lfc {

/// Any error the library reports to its caller: bad input, refused allocation, I/O.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The user cancelled a long operation through its progress callback.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

namespace detail {
[[noreturn]] void throw_check_failure(const char* expr, const char* file, int line,
                                      const std::string& message);
}  // namespace detail

}  // namespace lfc

/// Invariant check that stays on in release builds; throws lfc::Error with file and line.
#define LFC_CHECK(expr) LFC_CHECK_MSG(expr, "")

/// As LFC_CHECK, with a streamed message: LFC_CHECK_MSG(n > 0, "n = " << n).
#define LFC_CHECK_MSG(expr, msg)                                                     \
  do {                                                                               \
    if (!(expr)) {                                                                   \
      std::ostringstream lfc_check_msg_;                                             \
      lfc_check_msg_ << msg;                                                         \
      ::lfc::detail::throw_check_failure(#expr, __FILE__, __LINE__, lfc_check_msg_.str()); \
    }                                                                                \
  } while (0)
