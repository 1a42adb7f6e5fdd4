// `lfcvr info` as a user runs it: on every real stack it prints the shape, type and spacing
// an independent reader (tifffile, tests/io/fixtures/zstack_reference.json) found; on
// every hostile file it answers within 5 s and 1 GiB, and where it fails it prints exactly
// one line naming the file and exits non-zero.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/app/run_child.h"

namespace fs = std::filesystem;

namespace {

std::string data_dir() { return LFC_SHARED_DATA_DIR; }

nlohmann::json reference() {
  std::ifstream in(std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/zstack_reference.json");
  return nlohmann::json::parse(in);
}

std::string line_with(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key, 0) == 0) return line;
  return "";
}

std::string format_g(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

TEST(CliInfo, PrintsShapeTypeAndSpacingOfEveryStack) {
  if (data_dir().empty() || !fs::exists(data_dir() + "/stacks")) GTEST_SKIP() << "no shared data";
  int checked = 0;
  const nlohmann::json ref = reference();
  for (const auto& file : ref["files"]) {
    const std::string rel = file["path"];
    if (rel.rfind("stacks/", 0) != 0) continue;
    const std::string path = data_dir() + "/" + rel;
    const auto r = lfc::test::run_child({LFCVR_EXE, "info", path}, 30.0);
    ASSERT_EQ(r.exit_code, 0) << path << "\n" << r.err;
    const auto& zyx = file["shape_zyx"];
    const std::string shape = std::to_string(int(zyx[2])) + " x " + std::to_string(int(zyx[1])) +
                              " x " + std::to_string(int(zyx[0]));
    EXPECT_NE(line_with(r.out, "shape:").find(shape), std::string::npos) << path << "\n" << r.out;
    EXPECT_NE(line_with(r.out, "type:").find(std::string(file["dtype"])), std::string::npos)
        << path;
    const auto& sp = file["spacing"];
    const std::string spacing = format_g(sp[0]) + " x " + format_g(sp[1]) + " x " + format_g(sp[2]);
    EXPECT_NE(line_with(r.out, "spacing:").find(spacing), std::string::npos)
        << path << ": expected " << spacing << "\n" << r.out;
    EXPECT_NE(line_with(r.out, "spacing:").find(std::string(file["unit"])), std::string::npos);
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST(CliInfo, AnswersEveryHostileFileQuicklyWithOneLineErrors) {
  if (data_dir().empty() || !fs::exists(data_dir() + "/bad")) GTEST_SKIP() << "no shared data";
  int files = 0, errors = 0;
  for (const auto& entry : fs::recursive_directory_iterator(data_dir() + "/bad")) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (name == "LICENSE" || name == "COPYRIGHT" || name.rfind("LICENSE", 0) == 0) continue;
    const std::string path = entry.path().string();
    const auto r = lfc::test::run_child({LFCVR_EXE, "info", path}, 10.0);
    ++files;
    RecordProperty(name, std::to_string(r.seconds) + " s, " + std::to_string(r.max_rss_kib) + " KiB");
    EXPECT_FALSE(r.timed_out) << path;
    EXPECT_LT(r.seconds, 5.0) << path;
    EXPECT_LT(r.max_rss_kib, 1024L * 1024L) << path;
    EXPECT_LT(r.exit_code, 128) << path << " died from a signal";
    if (r.exit_code != 0) {
      ++errors;
      ASSERT_FALSE(r.err.empty()) << path;
      EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << path << ": not one line:\n" << r.err;
      EXPECT_EQ(r.err.rfind("lfcvr: error: ", 0), 0u) << r.err;
      EXPECT_NE(r.err.find(path), std::string::npos) << "error does not name the file: " << r.err;
    } else {
      EXPECT_NE(line_with(r.out, "shape:"), "") << path;
    }
  }
  std::printf("lfcvr info on %d hostile files: %d errors, %d images\n", files, errors, files - errors);
  EXPECT_GE(files, 40);
}

TEST(CliInfo, MissingFileAndBadArgumentsFail) {
  auto r = lfc::test::run_child({LFCVR_EXE, "info", "/nonexistent/stack.tif"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("/nonexistent/stack.tif"), std::string::npos) << r.err;
  r = lfc::test::run_child({LFCVR_EXE, "info"});
  EXPECT_NE(r.exit_code, 0);
  r = lfc::test::run_child({LFCVR_EXE, "info", "/dev/null", "--channel", "-3"});
  EXPECT_NE(r.exit_code, 0);
}

TEST(CliInfo, SpacingOptionAndUncalibratedStacks) {
  const std::string stack = data_dir() + "/formats/bigtiff_aware_samples/Classic.tif";
  if (data_dir().empty() || !fs::exists(stack)) GTEST_SKIP() << "no shared data";
  // No resolution tags: uncalibrated, 1 per voxel, and the note says how to set it.
  auto r = lfc::test::run_child({LFCVR_EXE, "info", "--no-range", stack});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(line_with(r.out, "spacing:").find("1 x 1 x 1 pixel (uncalibrated)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("--spacing X,Y,Z"), std::string::npos) << r.out;
  r = lfc::test::run_child({LFCVR_EXE, "info", "--no-range", "--spacing", "0.1,0.1,0.4", stack});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(line_with(r.out, "spacing:").find("0.1 x 0.1 x 0.4 micron"), std::string::npos)
      << r.out;
  r = lfc::test::run_child({LFCVR_EXE, "info", "--spacing", "0.1,0,0.4", stack});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--spacing"), std::string::npos) << r.err;
}

TEST(CliInfo, BadFolderSliceFailsNamingItOrIsSkippedLoudly) {
  const fs::path d = fs::temp_directory_path() / ("lfc_cli_info_folder_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string src = data_dir() + "/formats/bigtiff_aware_samples/Classic.tif";
  if (data_dir().empty() || !fs::exists(src)) GTEST_SKIP() << "no shared data";
  for (const char* n : {"s1.tif", "s2.tif", "s4.tif"}) fs::copy_file(src, d / n);
  std::ofstream(d / "s3.tif");  // 0 bytes
  auto r = lfc::test::run_child({LFCVR_EXE, "info", "--no-range", d.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find((d / "s3.tif").string()), std::string::npos) << r.err;
  r = lfc::test::run_child({LFCVR_EXE, "info", "--no-range", "--skip-bad-slices", d.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(line_with(r.out, "shape:").find(" x 3 (x, y, z)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("skipped bad slice " + (d / "s3.tif").string()), std::string::npos)
      << r.out;
  fs::remove_all(d);
}
