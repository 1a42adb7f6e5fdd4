#include "vtklfc/core/error.h"

namespace lfc::detail {

void throw_check_failure(const char* expr, const char* file, int line,
                         const std::string& message) {
  std::ostringstream out;
  out << "internal check failed: " << expr << " at " << file << ":" << line;
  if (!message.empty()) out << ": " << message;
  throw Error(out.str());
}

}  // namespace lfc::detail

namespace lfc::detail {

// Declared by host_device.h only where LFC_DCHECK is on; defined always, so that code
// built with checks links against a library built without them.
[[noreturn]] void throw_dcheck_failure(const char* expr, const char* file, int line);

void throw_dcheck_failure(const char* expr, const char* file, int line) {
  throw_check_failure(expr, file, line, "debug check (LFC_DCHECK)");
}

}  // namespace lfc::detail
