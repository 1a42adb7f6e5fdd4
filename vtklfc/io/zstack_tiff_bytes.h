// Overflow-checked byte arithmetic of TIFF geometry, shared by zstack_tiff*.cpp.
#pragma once

#include <cstdint>

namespace lfc::io::detail {

inline bool mul_ok(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  return !__builtin_mul_overflow(a, b, &out);
}

inline std::uint64_t ceil_div(std::uint64_t a, std::uint64_t b) {
  return a / b + (a % b != 0);
}

// Bytes of `count` samples of `bits` each, rounded up to whole bytes (a TIFF row).
inline bool row_bytes(std::uint64_t count, int bits, std::uint64_t& out) {
  std::uint64_t total_bits = 0;
  if (!mul_ok(count, std::uint64_t(bits), total_bits)) return false;
  out = ceil_div(total_bits, 8);
  return true;
}

}  // namespace lfc::io::detail
