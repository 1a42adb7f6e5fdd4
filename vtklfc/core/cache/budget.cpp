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

/// Length of the decimal number at the start of `s` (optional '-', digits with an optional
/// fraction, optional exponent), 0 when there is none. Strict on purpose: strtod would also
/// read "0x10" as sixteen, "inf" and "nan", which no budget or size means.
std::size_t decimal_prefix(const char* s) {
  std::size_t i = 0, digits = 0;
  if (s[i] == '-') ++i;
  while (std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (s[i] == '.') {
    ++i;
    while (std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return 0;
  if (s[i] == 'e' || s[i] == 'E') {
    std::size_t j = i + 1;
    if (s[j] == '+' || s[j] == '-') ++j;
    if (std::isdigit(static_cast<unsigned char>(s[j]))) {
      while (std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
      i = j;
    }
  }
  return i;
}

/// Splits "12.5MB" into 12.5 and "mb"; false when there is no leading decimal number or it
/// is not finite.
bool split_number(const std::string& text, double& value, std::string& suffix) {
  const std::size_t n = decimal_prefix(text.c_str());
  if (n == 0) return false;
  value = std::strtod(text.substr(0, n).c_str(), nullptr);
  suffix = lower(text.substr(n));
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
    throw Error(what + "expected a decimal number with a unit (pages, KB, MB, ms)");
  if (v < 0.0) throw Error(what + "must not be negative");
  if (suffix.empty() || suffix == "pages" || suffix == "page" || suffix == "p") {
    if (v != std::floor(v)) throw Error(what + "a page count must be whole");
    if (v > 9.0e18) throw Error(what + "too large");
    return pages(v);
  }
  if (suffix == "ms") {
    // Beyond a day a frame has no deadline worth the name; refusing it keeps every later
    // time computation far from overflow.
    if (v > kMaxMilliseconds)
      throw Error(what + "more than " + std::to_string(int(kMaxMilliseconds / 3.6e6)) +
                  " hours per frame");
    return milliseconds(v);
  }
  double mult = 0.0;
  if (byte_multiplier(suffix, mult)) {
    const double b = std::floor(v * mult);
    if (b > 9.0e18) throw Error(what + "too large");
    return bytes(b);
  }
  throw Error(what + "unknown unit '" + suffix + "' (use pages, KB, MB, GB or ms)");
}

void Budget::check_fits_a_page(std::uint64_t page_bytes) const {
  if (unit == Unit::Bytes && page_bytes > 0 && amount > 0.0 && amount < double(page_bytes))
    throw Error("budget " + to_string() + " is less than one page (" + std::to_string(page_bytes) +
                " bytes): no page could ever load; give 0pages to mean none");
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

double parse_decimal(const std::string& text, const std::string& what) {
  const std::size_t n = decimal_prefix(text.c_str());
  if (n == 0 || n != text.size()) throw Error(what + " '" + text + "' is not a decimal number");
  const double v = std::strtod(text.c_str(), nullptr);
  if (!std::isfinite(v)) throw Error(what + " '" + text + "' is out of range");
  return v;
}

std::uint64_t parse_byte_size(const std::string& text) {
  double v = 0.0, mult = 0.0;
  std::string suffix;
  const std::string what = "size '" + text + "': ";
  if (!split_number(text, v, suffix))
    throw Error(what + "expected a decimal number with a unit (KB, MB, GB)");
  if (v < 0.0) throw Error(what + "must not be negative");
  if (!byte_multiplier(suffix, mult))
    throw Error(what + "unknown unit '" + suffix + "' (use B, KB, MB, GB)");
  const double bytes = std::floor(v * mult);
  if (bytes > 9.0e18) throw Error(what + "too large");
  return std::uint64_t(bytes);
}

}  // namespace lfc
