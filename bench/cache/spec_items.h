// The "key=value,key=value" lists of the benchmark light-field specs
// (`spherical:cameras=1000,width=640,page=64`, `model:cameras=...`): one parser for both,
// so that they refuse bad text alike. Errors read "<what> '<text>': ...".
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace lfc {

struct SpecItems {
  std::string what;  ///< e.g. "benchmark light field"
  std::string text;  ///< the whole spec, for messages

  /// Calls f(key, value) for each non-empty item of `items` (comma-separated key=value).
  void for_each(const std::string& items,
                const std::function<void(const std::string&, const std::string&)>& f) const;
  /// A whole number of at most `max`.
  std::uint64_t whole(const std::string& key, const std::string& value,
                      std::uint64_t max = 1ull << 30) const;
  /// A finite number.
  double number(const std::string& key, const std::string& value) const;
  /// lfc::Error("<what> '<text>': <why>").
  [[noreturn]] void fail(const std::string& why) const;
};

}  // namespace lfc
