#include "vtklfc/core/cache/budget.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "vtklfc/core/error.h"

namespace lfc {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Splits "12.5MB" into 12.5 and "mb"; false when there is no leading number.
bool split_number(const std::string& text, double& value, std::string& suffix) {
  const char* begin = text.c_str();
  char* end = nullptr;
  value = std::strtod(begin, &end);
  if (end == begin) return false;
  suffix = lower(std::string(end));
  while (!suffix.empty() && std::isspace(static_cast<unsigned char>(suffix.front())))
    suffix.erase(suffix.begin());
  return std::isfinite(value);
}

bool byte_multiplier(const std::string& suffix, double& mult) {
  if (suffix == "b" || suffix.empty())
    mult = 1.0;
  else if (suffix == "kb" || suffix == "kib" || suffix == "k")
    mult = 1024.0;
  else if (suffix == "mb" || suffix == "mib" || suffix == "m")
    mult = 1024.0 * 1024.0;
  else if (suffix == "gb" || suffix == "gib" || suffix == "g")
    mult = 1024.0 * 1024.0 * 1024.0;
  else
    return false;
  return true;
}

}  // namespace

Budget Budget::parse(const std::string& text) {
  double v = 0.0;
  std::string suffix;
  const std::string what = "budget '" + text + "': ";
  if (!split_number(text, v, suffix))
    throw Error(what + "expected a number with a unit (pages, KB, MB, ms)");
  if (v < 0.0) throw Error(what + "must not be negative");
  if (suffix.empty() || suffix == "pages" || suffix == "page" || suffix == "p") {
    if (v != std::floor(v)) throw Error(what + "a page count must be whole");
    return pages(v);
  }
  if (suffix == "ms") return milliseconds(v);
  double mult = 0.0;
  if (byte_multiplier(suffix, mult)) return bytes(std::floor(v * mult));
  throw Error(what + "unknown unit '" + suffix + "' (use pages, KB, MB, GB or ms)");
}

std::size_t Budget::page_limit(std::uint64_t page_bytes) const {
  constexpr double kMax = double(std::numeric_limits<std::size_t>::max() / 2);
  switch (unit) {
    case Unit::Pages:
      return std::size_t(std::min(amount, kMax));
    case Unit::Bytes:
      return page_bytes ? std::size_t(std::min(amount / double(page_bytes), kMax)) : 0;
    case Unit::Milliseconds:
      return std::numeric_limits<std::size_t>::max();
  }
  return 0;
}

std::string Budget::to_string() const {
  std::ostringstream s;
  s.precision(15);
  switch (unit) {
    case Unit::Pages:
      s << amount << "pages";
      break;
    case Unit::Bytes:
      s << amount << "B";
      break;
    case Unit::Milliseconds:
      s << amount << "ms";
      break;
  }
  return s.str();
}

std::uint64_t parse_byte_size(const std::string& text) {
  double v = 0.0, mult = 0.0;
  std::string suffix;
  const std::string what = "size '" + text + "': ";
  if (!split_number(text, v, suffix))
    throw Error(what + "expected a number with a unit (KB, MB, GB)");
  if (v < 0.0) throw Error(what + "must not be negative");
  if (!byte_multiplier(suffix, mult))
    throw Error(what + "unknown unit '" + suffix + "' (use B, KB, MB, GB)");
  const double bytes = std::floor(v * mult);
  if (bytes > 9.0e18) throw Error(what + "too large");
  return std::uint64_t(bytes);
}

}  // namespace lfc
