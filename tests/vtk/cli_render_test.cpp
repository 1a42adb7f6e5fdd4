// `lfcvr render` end to end: a real stack to a PNG composited over the background, the
// preview, and every kind of bad argument answered by a clear message and a non-zero
// exit (never an abort), including a missing X display.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/cli_run.h"
#include "vtklfc/io/image_io.h"

namespace {

namespace fs = std::filesystem;

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

using lfc::testing::RunResult;
RunResult run(const std::string& args, const std::string& env = "") {
  return lfc::testing::run_lfcvr(args, env);
}

class CliRender : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lfcvr_cli_render_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CliRender, RendersTheGolgiStackOverTheBackground) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string png = out("golgi.png");
  const RunResult r =
      run("render --stack " + kGolgi + " --size 96x64 --distance 2 --background 0.2,0.4,1" +
          " --repeat 2 --out " + png);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("render time"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("147 x 137 x 25"), std::string::npos) << r.output;
  const lfc::ImageRGBA8 img = lfc::io::read_png(png);
  ASSERT_EQ(img.width, 96);
  ASSERT_EQ(img.height, 64);
  // Opaque everywhere, the background colour in the corner, something brighter inside.
  int changed = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      EXPECT_EQ(img.at(x, y)[3], 255);
      changed += img.at(x, y)[1] > 102 + 20;
    }
  EXPECT_NEAR(img.at(0, 0)[0], 51, 1);
  EXPECT_NEAR(img.at(0, 0)[1], 102, 1);
  EXPECT_NEAR(img.at(0, 0)[2], 255, 1);
  EXPECT_GT(changed, 20);
  // No temporary files left beside the output.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST_F(CliRender, PreviewWithEitherMapper) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  for (const char* mapper : {"gpu", "cpu"}) {
    const std::string png = out(std::string("p_") + mapper + ".png");
    const RunResult r =
        run("render -s " + kGolgi + " --size 64x64 --quality preview --lod 3 --mapper " + mapper +
            " --preset fire --elevation 90 --out " + png);
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find("preview quality (lod 3)"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(png));
  }
}

TEST_F(CliRender, BadArgumentsGetAMessageAndAnExitCode) {
  const std::string ok = "--stack " + kGolgi + " ";
  const std::string png = " --out " + out("x.png");
  const struct {
    std::string args, message;
  } cases[] = {
      {"render" + png, "--stack"},
      {"render --stack /nonexistent/stack.tif" + png, "/nonexistent/stack.tif"},
      {"render " + ok, "--out"},
      {"render " + ok + "--size 0x10" + png, "between 1 and"},
      {"render " + ok + "--size 100" + png, "WxH"},
      {"render " + ok + "--size 99999x10" + png, "between 1 and"},
      {"render " + ok + "--mapper opengl" + png, "opengl"},
      {"render " + ok + "--preset rainbow" + png, "rainbow"},
      {"render " + ok + "--quality best" + png, "best"},
      {"render " + ok + "--lod 3" + png, "--quality preview"},
      {"render " + ok + "--quality preview --lod 0.5" + png, "--lod"},
      {"render " + ok + "--elevation 95" + png, "--elevation"},
      {"render " + ok + "--distance 0" + png, "--distance"},
      {"render " + ok + "--fov 180" + png, "--fov"},
      {"render " + ok + "--background 1,2" + png, "R,G,B"},
      {"render " + ok + "--background 300,0,0" + png, "0..255"},
      {"render " + ok + "--window 10,5" + png, "LO < HI"},
      {"render " + ok + "--channel 3" + png, "channel"},
      {"render " + ok + "--out " + out("x.jpg"), ".png"},
      {"render " + ok + "--out " + out("missing/x.png"), "does not exist"},
      {"render --stack " + std::string(LFC_SOURCE_DIR) + "/CMakeLists.txt" + png, "CMakeLists.txt"},
  };
  for (const auto& c : cases) {
    if (c.args.find(kGolgi) != std::string::npos && !fs::exists(kGolgi)) continue;
    const RunResult r = run(c.args);
    EXPECT_NE(r.status, 0) << c.args << "\n" << r.output;
    EXPECT_LT(r.status, 128) << "killed by a signal: " << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos)
        << "expected '" << c.message << "' for: " << c.args << "\n"
        << r.output;
  }
  EXPECT_FALSE(fs::exists(out("x.png")));
}

TEST_F(CliRender, NoDisplayIsAnErrorNotACrash) {
  const RunResult r =
      run("render --stack " + std::string(LFC_SOURCE_DIR) + "/CMakeLists.txt --out " + out("x.png"),
          "env -u DISPLAY");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("no X display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xvfb-run"), std::string::npos) << r.output;
  const RunResult bad =
      run("render --stack " + std::string(LFC_SOURCE_DIR) + "/CMakeLists.txt --out " + out("x.png"),
          "env DISPLAY=:9999");
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_NE(bad.output.find("cannot open X display ':9999'"), std::string::npos) << bad.output;
}

}  // namespace
