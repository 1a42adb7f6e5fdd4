// CSV tables for reports and benchmarks (RFC 4180 quoting, '\n' line ends), written
// atomically. A field is quoted when it holds a comma, a double quote, a line break, or
// leading or trailing spaces; quotes inside are doubled. Numbers are written in their
// shortest round-trip form ("0.1", "25", "1e-07"); NaN and infinities as "nan", "inf",
// "-inf", which pandas and numpy read back.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lfc::io {

/// One field, quoted if it needs to be.
std::string csv_field(const std::string& text);
/// A number as a field.
std::string csv_number(double value);

/// A table with a fixed header. Build rows with row() and add(); every row must end up
/// with as many cells as the header has columns.
class CsvTable {
 public:
  /// Throws lfc::Error for an empty header.
  explicit CsvTable(std::vector<std::string> columns);

  /// Starts a new row.
  CsvTable& row();
  CsvTable& add(const std::string& text);
  CsvTable& add(const char* text) { return add(std::string(text)); }
  CsvTable& add(double value);
  CsvTable& add(int value) { return add(static_cast<std::int64_t>(value)); }
  CsvTable& add(std::int64_t value);
  CsvTable& add(std::uint64_t value);
  /// Appends a whole row of text cells.
  CsvTable& add_row(const std::vector<std::string>& cells);

  std::size_t columns() const { return columns_.size(); }
  std::size_t rows() const { return rows_.size(); }

  /// The CSV text; throws lfc::Error naming the row if a row's cell count is wrong.
  std::string text() const;
  /// Writes text() to `path` atomically.
  void write(const std::string& path) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> rows_;  // cells already encoded as fields
};

}  // namespace lfc::io
