// `lfcvr bench pipeline` end to end on the golgi stack, small and on the CPU paths (the
// fixed-point VTK mapper, the CPU light-field renderer): it builds a light field, renders a
// few frames of the generated orbit and of a trace file with every setting, and writes
// frames.csv (one row per frame and setting), summary.md/json and the speed-vs-accuracy
// chart. Checked: the files and their shape, the reference scoring 1 against itself, the
// preview and light-field SSIM in a sane range, the views between cameras, a light field
// read back from a store giving the same scores, and clear errors for bad arguments. No
// timing is asserted (times are only required to be positive).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/cli_run.h"
#include "vtklfc/io/image_io.h"

namespace {

namespace fs = std::filesystem;

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

using lfc::testing::contains;
using lfc::testing::RunResult;
RunResult run(const std::string& args) {
  return lfc::testing::run_lfcvr(args);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// frames.csv as rows of named cells (the command writes no quoted fields).
std::vector<std::map<std::string, std::string>> read_csv(const fs::path& p) {
  std::istringstream in(read_text(p));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& l) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream s(l);
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!l.empty() && l.back() == ',') cells.emplace_back();
    return cells;
  };
  if (std::getline(in, line)) header = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

class CliBenchPipeline : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("lfcvr_cli_pipeline_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string out(const std::string& name) { return (dir_ / name).string(); }
  static std::string common() {
    return "bench pipeline -q --stack " + kGolgi +
           " --size 112x96 --mapper cpu --lf-renderer cpu --repeat 1 --warmup 1 --threads 2"
           " --apertures 0,1.5 --lods 2,4";
  }
  static fs::path dir_;
};
fs::path CliBenchPipeline::dir_;

TEST_F(CliBenchPipeline, WritesFramesSummaryAndChartWithSaneScores) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string o = out("run");
  const RunResult r = run(common() + " --cameras 48 --frames 4 --images --save-lf " +
                          out("saved_lf") + " --out " + o);
  ASSERT_EQ(r.status, 0) << r.output;
  std::printf("%s", r.output.c_str());
  for (const char* what :
       {"light-field frames: CPU: slots in host memory", "build (cpu mapper): total", "per camera image",
        "views moved between light-field cameras", "vtk-full", "light-field", "aperture 1.5"})
    EXPECT_TRUE(contains(r.output, what)) << what;
  for (const char* f :
       {"frames.csv", "summary.md", "summary.json", "speed_vs_accuracy.svg",
        "images/frame0_vtk_full.png", "images/frame0_vtk_lod4.png", "images/frame0_lf_a1.5.png"})
    EXPECT_TRUE(fs::exists(fs::path(o) / f)) << f;
  for (const auto& e : fs::directory_iterator(o))
    EXPECT_FALSE(contains(e.path().filename().string(), ".tmp-")) << e.path();
  EXPECT_TRUE(fs::exists(out("saved_lf") + "/manifest.json"));

  // 4 frames x (full + 2 previews + 2 apertures).
  const auto rows = read_csv(fs::path(o) / "frames.csv");
  ASSERT_EQ(rows.size(), 4u * 5u);
  std::map<std::string, std::vector<double>> ssim;
  for (const auto& row : rows) {
    const std::string key = row.at("method") + " " + row.at("setting");
    ssim[key].push_back(std::stod(row.at("ssim")));
    // Golgi covers a small part of the frame: over its footprint alone SSIM is lower than
    // over the frame, whose background matches exactly (1 for the reference itself).
    const double object = std::stod(row.at("ssim_object"));
    if (row.at("method") == "vtk-full")
      EXPECT_EQ(object, 1.0);
    else {
      EXPECT_LT(object, std::stod(row.at("ssim"))) << key;
      EXPECT_GT(object, 0.3) << key;
    }
    EXPECT_GT(std::stod(row.at("ms")), 0.0) << key;
    EXPECT_TRUE(row.at("device_ms").empty()) << "the CPU path has no device time";
    // Views between cameras: a Voronoi vertex is far from every camera (about 0.6-0.8
    // mean spacings for a Fibonacci layout), never at one.
    EXPECT_GT(std::stod(row.at("eye_to_nearest_spacings")), 0.4);
    if (row.at("method") == "light-field") {
      EXPECT_EQ(std::stod(row.at("missing_fraction")), 0.0);
    }
  }
  // Every frame is a different view (consecutive orbit frames that share their nearest
  // point between cameras are not repeated).
  std::vector<std::string> views;
  for (const auto& row : rows)
    if (row.at("method") == "vtk-full")
      views.push_back(row.at("azimuth") + "/" + row.at("elevation"));
  ASSERT_EQ(views.size(), 4u);
  for (std::size_t i = 0; i < views.size(); ++i)
    for (std::size_t j = i + 1; j < views.size(); ++j) EXPECT_NE(views[i], views[j]);
  ASSERT_EQ(ssim.size(), 5u);
  for (double s : ssim["vtk-full full"]) EXPECT_EQ(s, 1.0);
  // The preview against full resolution: close but not identical.
  for (const char* k : {"vtk-preview lod 2", "vtk-preview lod 4"})
    for (double s : ssim[k]) {
      EXPECT_GT(s, 0.85) << k;
      EXPECT_LT(s, 1.0) << k;
    }
  // The light field of 48 cameras from between cameras: docs/lightfield.md measures
  // 0.96-0.97 at one view (320 px); a few frames of the orbit stay well above 0.8.
  for (const char* k : {"light-field aperture 0", "light-field aperture 1.5"})
    for (double s : ssim[k]) {
      EXPECT_GT(s, 0.8) << k;
      EXPECT_LT(s, 0.9999) << k;
    }
  const std::string chart = read_text(fs::path(o) / "speed_vs_accuracy.svg");
  EXPECT_TRUE(contains(chart, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1100\""));
  EXPECT_TRUE(contains(chart, "light field (frame in host memory)")) << "the legend";
  const std::string md = read_text(fs::path(o) / "summary.md");
  for (const char* what :
       {"| vtk-preview | lod 4 |", "| light-field | aperture 0 |", "speed-up vs full",
        "SSIM: ", "mean object SSIM", "object SSIM: the mean over"})
    EXPECT_TRUE(contains(md, what)) << what << "\n" << md;
  const std::string json = read_text(fs::path(o) / "summary.json");
  for (const char* what :
       {"\"median_ms\"", "\"p95_ms\"", "\"mean_ssim\"", "\"min_ssim\"", "\"mean_ssim_object\"",
        "\"speedup_vs_full\"", "\"ms_per_camera_image\""})
    EXPECT_TRUE(contains(json, what)) << what;

  // The same light field read back from the store and a trace file played as recorded.
  const std::string trace = out("trace.json");
  const RunResult t =
      run("trace generate --kind orbit --frames 2 --azimuth 35 --elevation 40 "
          "--out " +
          trace);
  ASSERT_EQ(t.status, 0) << t.output;
  const std::string o2 = out("from_store");
  const RunResult r2 =
      run(common() + " --lf " + out("saved_lf") + " --trace " + trace + " --out " + o2);
  ASSERT_EQ(r2.status, 0) << r2.output;
  EXPECT_TRUE(contains(r2.output, "light field: read")) << r2.output;
  EXPECT_TRUE(contains(r2.output, "views as recorded")) << r2.output;
  const auto rows2 = read_csv(fs::path(o2) / "frames.csv");
  ASSERT_EQ(rows2.size(), 2u * 5u);
  EXPECT_EQ(std::stod(rows2[0].at("azimuth")), 35.0);
  for (const auto& row : rows2)
    if (row.at("method") == "light-field") {
      EXPECT_GT(std::stod(row.at("ssim")), 0.8);
      EXPECT_LT(std::stod(row.at("ssim")), 0.9999);
    }
}

TEST_F(CliBenchPipeline, BadArgumentsGetAMessageAndAnExitCode) {
  const bool have = fs::exists(kGolgi);
  const std::string base = "bench pipeline -q --stack " + kGolgi + " ";
  fs::create_directories(out("a_store_that_is_not"));
  { std::ofstream(out("a_file")) << "x"; }
  const struct {
    std::string args, message;
    bool needs_data;
  } cases[] = {
      {"bench pipeline --out " + out("x"), "--stack", false},
      {base, "--out", true},
      {base + "--lf " + out("a_store_that_is_not") + " --cameras 12 --out " + out("x"), "excludes",
       true},
      {base + "--trace " + out("a_file") + " --frames 3 --out " + out("x"), "excludes", true},
      {base + "--lods 0 --out " + out("x"), "--lods", true},
      {base + "--apertures -1 --out " + out("x"), "--apertures", true},
      {base + "--size 8x8 --out " + out("x"), "at least 16", true},
      {base + "--mapper opengl --out " + out("x"), "opengl", true},
      {base + "--lf-renderer gpu --out " + out("x"), "gpu", true},
      {base + "--views sideways --out " + out("x"), "sideways", true},
      {base + "--repeat 0 --out " + out("x"), "--repeat", true},
      {base + "--out " + out("missing/x"), "does not exist", true},
      {base + "--out " + out("a_file"), "not a folder", true},
      {base + "--lf " + out("a_store_that_is_not") + " --out " + out("x"), "manifest", true},
  };
  for (const auto& c : cases) {
    if (c.needs_data && !have) continue;
    const RunResult r = run(c.args);
    EXPECT_NE(r.status, 0) << c.args << "\n" << r.output;
    EXPECT_LT(r.status, 128) << "killed by a signal: " << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.message))
        << "expected '" << c.message << "' for: " << c.args << "\n"
        << r.output;
  }
  EXPECT_FALSE(fs::exists(out("missing")));
}

}  // namespace
