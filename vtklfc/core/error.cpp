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
