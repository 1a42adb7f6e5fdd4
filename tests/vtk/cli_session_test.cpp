// `lfcvr session` end to end under Xvfb: the LFCVR loop on the golgi stack from nothing
// but the stack, 200 frames with rests, pages rendered at idle time, the full frame at
// rest, and bad input answered by one clear line and no output files.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/cli_run.h"

namespace {

namespace fs = std::filesystem;
using lfc::testing::contains;
using lfc::testing::run_lfcvr;

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

class CliSession : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lfcvr_cli_session_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::vector<std::vector<std::string>> read_csv(const std::string& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST_F(CliSession, RunsTheLoopFromNothingButTheStack) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string out = path("run");
  const auto r = run_lfcvr("session --stack " + kGolgi +
                           " --size 96x64 --cameras 48 --frames 100 --idle 16pages --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = read_csv(out + "/frames.csv");
  ASSERT_EQ(rows.size(), 201u) << "header + 200 frames";
  const std::vector<std::string>& head = rows[0];
  auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    EXPECT_NE(it, head.end()) << name;
    return std::size_t(it - head.begin());
  };
  const std::size_t resting = col("resting"), ssim = col("ssim"), none = col("none_pixels"),
                    full = col("full_volume"), fb_done = col("fallback_complete"),
                    rendered = col("idle_pages_rendered"), view_az = col("azimuth"),
                    missing = col("missing_pages"), object_ssim = col("object_ssim");
  // Over the object's footprint the score is lower than over the whole (mostly black) frame.
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double o = std::stod(rows[i][object_ssim]);
    EXPECT_TRUE(o > 0.0 && o <= std::stod(rows[i][ssim]) + 1e-9) << "frame " << i << ": " << o;
  }
  // Every pixel has a source from the first frame on.
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(rows[i][none], "0") << "frame " << i;
  EXPECT_EQ(rows[20][fb_done], "1") << "the fallback is complete within the first frames";
  // At rest: after the first resting idle the full-resolution frame is every pixel, SSIM 1.
  int rest_frames = 0;
  for (std::size_t i = 2; i < rows.size(); ++i) {
    if (rows[i][view_az] != rows[i - 1][view_az] || rows[i - 1][resting] != "1") continue;
    EXPECT_DOUBLE_EQ(std::stod(rows[i][full]), 1.0) << "frame " << i;
    EXPECT_DOUBLE_EQ(std::stod(rows[i][ssim]), 1.0) << "frame " << i;
    EXPECT_DOUBLE_EQ(std::stod(rows[i][object_ssim]), 1.0) << "frame " << i;
    ++rest_frames;
  }
  EXPECT_EQ(rest_frames, 100);
  // At the end of each 2-second rest every page the view reads is resident.
  int rests_ended = 0;
  for (std::size_t i = 2; i + 1 < rows.size(); ++i)
    if (rows[i][view_az] == rows[i - 1][view_az] && rows[i + 1][view_az] != rows[i][view_az]) {
      EXPECT_EQ(rows[i][missing], "0") << "frame " << i;
      ++rests_ended;
    }
  EXPECT_EQ(rests_ended, 2);
  std::uint64_t pages = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) pages += std::stoull(rows[i][rendered]);
  EXPECT_GT(pages, 0u);

  std::ifstream js(out + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["summary"]["frames"].get<int>(), 200);
  EXPECT_GT(j["summary"]["mean_ssim"].get<double>(), 0.95);
  EXPECT_GT(j["summary"]["mean_object_ssim"].get<double>(), 0.5);
  EXPECT_LE(j["summary"]["mean_object_ssim"].get<double>(), j["summary"]["mean_ssim"].get<double>());
  EXPECT_EQ(j["summary"]["pages_rendered_idle"].get<std::uint64_t>(), pages);
  EXPECT_TRUE(fs::exists(out + "/summary.md"));
  EXPECT_TRUE(fs::exists(out + "/trace.json"));
  EXPECT_TRUE(contains(r.output, "mean composed SSIM")) << r.output;
}

// Depth slabs through the whole loop: VTK renders each slab's pages and fallback images
// (clip planes) and its depth layers at idle time, the frames composite them; a store
// built with slabs seeds a session with its slab count.
TEST_F(CliSession, DepthSlabsRunTheLoopAndComeBackFromAStore) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string base = " --size 96x64 --cameras 48 --frames 40 --idle 16pages --out ";
  const auto one = run_lfcvr("session --stack " + kGolgi + base + path("one"));
  ASSERT_EQ(one.status, 0) << one.output;
  const auto two = run_lfcvr("session --stack " + kGolgi + " --slabs 2" + base + path("two"));
  ASSERT_EQ(two.status, 0) << two.output;
  EXPECT_TRUE(contains(two.output, "of 2 depth slabs")) << two.output;
  auto summary = [&](const std::string& dir) {
    std::ifstream js(path(dir) + "/summary.json");
    return nlohmann::json::parse(js);
  };
  const nlohmann::json j1 = summary("one"), j2 = summary("two");
  EXPECT_EQ(j1["light_field"]["depth_slabs"].get<int>(), 1);
  EXPECT_EQ(j2["light_field"]["depth_slabs"].get<int>(), 2);
  EXPECT_EQ(j2["light_field"]["cameras"].get<int>(), j1["light_field"]["cameras"].get<int>());
  EXPECT_EQ(j2["light_field"]["pages"].get<std::uint64_t>(),
            2 * j1["light_field"]["pages"].get<std::uint64_t>());
  EXPECT_GT(j2["summary"]["pages_rendered_idle"].get<std::uint64_t>(), 0u);
  EXPECT_GT(j2["summary"]["mean_ssim"].get<double>(), 0.95);
  // A store of slabs, and a session seeded from it.
  const std::string store = path("slabs.lf");
  const auto b = run_lfcvr("lightfield build --stack " + kGolgi +
                           " --size 96x64 --cameras 24 --slabs 2 --depth-factor 4 --out " + store);
  ASSERT_EQ(b.status, 0) << b.output;
  std::ifstream ms(store + "/manifest.json");
  EXPECT_EQ(nlohmann::json::parse(ms)["depth_slabs"].get<int>(), 2);
  const auto s = run_lfcvr("session --stack " + kGolgi + " --lf " + store +
                           " --size 96x64 --frames 10 --idle 16pages --out " + path("seeded"));
  ASSERT_EQ(s.status, 0) << s.output;
  EXPECT_TRUE(contains(s.output, "of 2 depth slabs")) << s.output;
  EXPECT_EQ(summary("seeded")["light_field"]["depth_slabs"].get<int>(), 2);
}

TEST_F(CliSession, RefusesBadInputWithOneLineAndNoOutput) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  // A trace whose clock runs backwards, and one whose eye is inside the volume.
  const std::string back = path("back.json"), inside = path("inside.json");
  auto frame = [](double t, double az, double distance) {
    return "{\"time\": " + std::to_string(t) + ", \"azimuth\": " + std::to_string(az) +
           ", \"elevation\": 20, \"distance\": " + std::to_string(distance) +
           ", \"fov\": 30, \"focus\": 0, \"aperture\": 0}";
  };
  std::ofstream(back) << "{\"name\": \"back\", \"frame_rate\": 25, \"frames\": [" +
                             frame(0.0, 0, 3) + ", " + frame(0.04, 1, 3) + ", " +
                             frame(0.02, 2, 3) + "]}";
  std::ofstream(inside) << "{\"name\": \"inside\", \"frame_rate\": 25, \"frames\": [" +
                               frame(0.0, 0, 0.2) + "]}";
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--trace " + back, "back.json"},
      {"--trace " + inside, "inside the volume"},
      {"--size 0x64", "width and height"},
      {"--budget lots", "lots"},
      {"--idle 0x10pages", "idle budget"},
      {"--strategy best", "best"},
      {"--cache-size 12XB", "12XB"},
  };
  for (const Case& c : cases) {
    const std::string out = path("out_bad");
    const auto r =
        run_lfcvr("session --stack " + kGolgi + " --size 96x64 --cameras 12 " + c.args + " --out " + out);
    EXPECT_NE(r.status, 0) << c.args << "\n" << r.output;
    EXPECT_TRUE(contains(r.output, c.expect)) << c.args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out + "/frames.csv")) << c.args;
    EXPECT_FALSE(fs::exists(out + "/summary.json")) << c.args;
  }
}

}  // namespace
