#include "bench/cache/spec_items.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "vtklfc/core/error.h"

namespace lfc {

void SpecItems::fail(const std::string& why) const {
  throw Error(what + " '" + text + "': " + why);
}

void SpecItems::for_each(
    const std::string& items,
    const std::function<void(const std::string&, const std::string&)>& f) const {
  std::istringstream in(items);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) fail("'" + item + "' is not key=value");
    f(item.substr(0, eq), item.substr(eq + 1));
  }
}

std::uint64_t SpecItems::whole(const std::string& key, const std::string& value,
                               std::uint64_t max) const {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || value[0] == '-' || v > max)
    fail(key + " must be a whole number (at most " + std::to_string(max) + "), got '" + value +
         "'");
  return v;
}

double SpecItems::number(const std::string& key, const std::string& value) const {
  char* end = nullptr;
  const double v = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || !std::isfinite(v))
    fail(key + " must be a number, got '" + value + "'");
  return v;
}

}  // namespace lfc
