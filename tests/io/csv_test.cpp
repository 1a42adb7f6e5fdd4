#include "vtklfc/io/csv.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc::io {

namespace {

// A strict RFC 4180 reader, to check that what the writer quotes reads back unchanged.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      EXPECT_TRUE(field.empty()) << "quote inside an unquoted field";
      quoted = was_quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
      was_quoted = false;
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      was_quoted = false;
      rows.emplace_back();
    } else {
      EXPECT_FALSE(was_quoted) << "text after a closing quote";
      field += c;
    }
  }
  EXPECT_FALSE(quoted) << "unterminated quote";
  EXPECT_TRUE(rows.back().empty() && field.empty()) << "missing final line end";
  rows.pop_back();
  return rows;
}

}  // namespace

TEST(Csv, QuotesOnlyWhatNeedsIt) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_field(" padded "), "\" padded \"");
  EXPECT_EQ(csv_field("inner space"), "inner space");
  EXPECT_EQ(csv_field("\xc2\xb5m"), "\xc2\xb5m");  // UTF-8 passes through
}

TEST(Csv, NumbersAreShortestRoundTrip) {
  EXPECT_EQ(csv_number(0.1), "0.1");
  EXPECT_EQ(csv_number(25.0), "25");
  EXPECT_EQ(csv_number(-3.5), "-3.5");
  EXPECT_EQ(csv_number(1e-7), "1e-07");
  EXPECT_EQ(csv_number(NAN), "nan");
  EXPECT_EQ(csv_number(INFINITY), "inf");
  EXPECT_EQ(csv_number(-INFINITY), "-inf");
  for (double v : {0.1 + 0.2, 1.0 / 3.0, 6.02214076e23, -2.5e-300})
    EXPECT_EQ(std::stod(csv_number(v)), v);
}

TEST(Csv, TableTextReadsBackCellForCell) {
  CsvTable t({"frame", "method", "ssim", "note"});
  t.row().add(0).add("lfcvr").add(0.912).add("");
  t.row().add(std::int64_t(1) << 40).add("preview, fast").add(NAN).add("said \"no\"\nthen yes");
  t.add_row({"2", " x ", "1", "a,b"});
  EXPECT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.columns(), 4u);
  const std::string text = t.text();
  EXPECT_EQ(text.substr(0, text.find('\n')), "frame,method,ssim,note");
  const auto rows = parse_csv(text);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[1], (std::vector<std::string>{"0", "lfcvr", "0.912", ""}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"1099511627776", "preview, fast", "nan",
                                               "said \"no\"\nthen yes"}));
  EXPECT_EQ(rows[3], (std::vector<std::string>{"2", " x ", "1", "a,b"}));
}

TEST(Csv, WrongCellCountsAndEmptyHeadersAreErrors) {
  EXPECT_THROW(CsvTable(std::vector<std::string>{}), Error);
  CsvTable t({"a", "b"});
  t.row().add(1).add(2);
  t.row().add(3);
  try {
    t.text();
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("row 2 has 1 cells for 2 columns"), std::string::npos)
        << e.what();
  }
  t.add(4).row().add(5).add(6).add(7);
  EXPECT_THROW(t.text(), Error);
}

TEST(Csv, WritesAtomically) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "lfc_csv_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  CsvTable t({"x", "y"});
  for (int i = 0; i < 100; ++i) t.row().add(i).add(i * 0.5);
  const std::string path = (dir / "table.csv").string();
  t.write(path);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), t.text());
  // A table that cannot be encoded leaves the old file and no temporary.
  CsvTable bad({"x", "y"});
  bad.row().add(1);
  EXPECT_THROW(bad.write(path), Error);
  EXPECT_THROW(t.write((dir / "missing" / "t.csv").string()), Error);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  std::ifstream again(path);
  std::stringstream text2;
  text2 << again.rdbuf();
  EXPECT_EQ(text2.str(), t.text());
  fs::remove_all(dir);
}

}  // namespace lfc::io
