#include "vtklfc/io/csv.h"

#include <charconv>
#include <cmath>

#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"

namespace lfc::io {

std::string csv_field(const std::string& text) {
  const bool quote = text.find_first_of(",\"\r\n") != std::string::npos ||
                     (!text.empty() && (text.front() == ' ' || text.back() == ' ' ||
                                        text.front() == '\t' || text.back() == '\t'));
  if (!quote) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string csv_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, r.ptr);
}

CsvTable::CsvTable(std::vector<std::string> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw Error("CSV table needs at least one column");
}

CsvTable& CsvTable::row() {
  rows_.emplace_back();
  rows_.back().reserve(columns_.size());
  return *this;
}

CsvTable& CsvTable::add(const std::string& text) {
  if (rows_.empty()) row();
  rows_.back().push_back(csv_field(text));
  return *this;
}

CsvTable& CsvTable::add(double value) {
  if (rows_.empty()) row();
  rows_.back().push_back(csv_number(value));
  return *this;
}

CsvTable& CsvTable::add(std::int64_t value) {
  if (rows_.empty()) row();
  rows_.back().push_back(std::to_string(value));
  return *this;
}

CsvTable& CsvTable::add(std::uint64_t value) {
  if (rows_.empty()) row();
  rows_.back().push_back(std::to_string(value));
  return *this;
}

CsvTable& CsvTable::add_row(const std::vector<std::string>& cells) {
  row();
  for (const std::string& c : cells) add(c);
  return *this;
}

std::string CsvTable::text() const {
  std::string out;
  for (std::size_t i = 0; i < columns_.size(); ++i) out += (i ? "," : "") + csv_field(columns_[i]);
  out += '\n';
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    if (rows_[r].size() != columns_.size())
      throw Error("CSV row " + std::to_string(r + 1) + " has " + std::to_string(rows_[r].size()) +
                  " cells for " + std::to_string(columns_.size()) + " columns");
    for (std::size_t i = 0; i < rows_[r].size(); ++i) {
      if (i) out += ',';
      out += rows_[r][i];
    }
    out += '\n';
  }
  return out;
}

void CsvTable::write(const std::string& path) const {
  write_text_file(path, text());
}

}  // namespace lfc::io
