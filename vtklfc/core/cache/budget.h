// Per-frame budgets of the caching strategies (DESIGN.md §4, paper sec. 6): the frame
// rate is held constant and what a frame may spend on loading pages is fixed, so quality
// (the missing ray contribution) is what varies. Deterministic budgets count pages or
// bytes and make runs repeatable; a wall-clock budget counts milliseconds of strategy plus
// upload time and shows the real machine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace lfc {

struct Budget {
  enum class Unit { Pages, Bytes, Milliseconds };
  Unit unit = Unit::Pages;
  double amount = 64.0;

  static Budget pages(double n) { return {Unit::Pages, n}; }
  static Budget bytes(double n) { return {Unit::Bytes, n}; }
  static Budget milliseconds(double ms) { return {Unit::Milliseconds, ms}; }
  /// "64" or "64pages" (pages), "512KB" / "8MB" / "1GB" (binary: KB = 1024 bytes), "5ms".
  /// Throws lfc::Error with the text on anything else (negative, not finite, no number).
  /// Numbers are decimal only ("0x10", "inf" are refused); a time budget is at most 24 h.
  static Budget parse(const std::string& text);
  /// Largest time budget parse accepts (ms).
  static constexpr double kMaxMilliseconds = 24.0 * 3600.0 * 1000.0;

  bool deterministic() const { return unit != Unit::Milliseconds; }
  /// Most pages one frame may load: the count, floor(bytes / page_bytes), or SIZE_MAX for
  /// a wall-clock budget (the clock stops it).
  std::size_t page_limit(std::uint64_t page_bytes) const;
  /// Throws lfc::Error when a non-zero byte budget is smaller than one page of
  /// `page_bytes` (it would silently mean zero pages every frame).
  void check_fits_a_page(std::uint64_t page_bytes) const;
  /// Canonical text, parseable again: "64pages", "524288B", "5ms".
  std::string to_string() const;
};

/// A plain decimal number ("12", "1.5", "2e3"; no hex, inf or nan, nothing after it).
/// Throws lfc::Error "`what`: ..." otherwise.
double parse_decimal(const std::string& text, const std::string& what);

/// "4096" (bytes), "512KB", "256MB", "2GB" (binary units). Throws lfc::Error otherwise.
std::uint64_t parse_byte_size(const std::string& text);

}  // namespace lfc
