// `lfcvr view`: the command line runs the viewer program beside it with the arguments as
// given, and a scripted viewer run replays a trace and writes its screenshots; without a
// display it says so in one line instead of aborting.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/cli_run.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/io/zstack_sample.h"

namespace fs = std::filesystem;
using lfc::testing::contains;
using lfc::testing::run_lfcvr;

namespace {

class CliView : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lfcvr_cli_view_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // A 64 x 64 x 16 synthetic stack, s.tif.
  std::string small_stack() const {
    lfc::io::SampleOptions s;
    s.nx = s.ny = 64;
    s.nz = 16;
    lfc::io::write_sample_stack(path("s.tif"), s);
    return path("s.tif");
  }
  fs::path dir_;
};

TEST_F(CliView, PassesItsArgumentsToTheViewer) {
  const auto r = run_lfcvr("view --help");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "--play")) << r.output;
  EXPECT_TRUE(contains(r.output, "--composite")) << r.output;
}

TEST_F(CliView, WithoutADisplayItSaysSoInOneLine) {
  const auto r = run_lfcvr("view " + path("none.tif"), "DISPLAY=");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "no display")) << r.output;
  const auto bad = run_lfcvr("view " + path("none.tif"), "DISPLAY=:9999");
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_TRUE(contains(bad.output, "cannot open the X display ':9999'")) << bad.output;
}

TEST_F(CliView, ReplaysATraceAndWritesItsScreenshots) {
  const std::string stack = small_stack();
  lfc::Trace t;
  t.name = "three";
  t.frame_rate = 25.0;
  for (int i = 0; i < 3; ++i) {
    lfc::TraceFrame f;
    f.time_s = i / 25.0;
    f.view.azimuth_deg = 30.0 + 5.0 * i;
    t.frames.push_back(f);
  }
  lfc::write_trace(path("t.json"), t);
  const auto r = run_lfcvr("view " + stack + " --size 160x90 --cameras 16 --backend cpu --play " +
                           path("t.json") + " --play-rate 0 --baseline --quit --no-dialogs" +
                           " --screenshot " + path("f.png") + " --window-shot " + path("w.png") +
                           " --record " + path("rec.json"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "replay lfcvr engine         3 frames")) << r.output;
  EXPECT_TRUE(contains(r.output, "replay VTK full resolution  3 frames")) << r.output;
  EXPECT_GT(fs::file_size(path("f.png")), 200u);
  EXPECT_GT(fs::file_size(path("w.png")), 1000u);
  const lfc::Trace rec = lfc::read_trace(path("rec.json"));
  EXPECT_GE(rec.frames.size(), 3u);  // what was shown, replay included
  // A bad stack: one error line naming it, a non-zero exit.
  const auto bad = run_lfcvr("view " + path("missing.tif") + " --quit --no-dialogs");
  EXPECT_EQ(bad.status, 1) << bad.output;
  EXPECT_TRUE(contains(bad.output, "missing.tif")) << bad.output;
}

// `--lf STORE`: the viewer starts from a light-field store built for the stack (its cameras,
// slabs and pages); one built for another look is not used, and the viewer says why.
TEST_F(CliView, StartsFromALightFieldStoreBuiltForTheStack) {
  const std::string stack = small_stack();
  const std::string lf = path("s.lf");
  const auto built = run_lfcvr("lightfield build -q --stack " + stack +
                               " --cameras 16 --slabs 2 --size 160x90 --mapper cpu --out " + lf);
  ASSERT_EQ(built.status, 0) << built.output;
  const std::string view =
      "view " + stack + " --lf " + lf + " --size 160x90 --backend cpu --quit --no-dialogs";
  const auto r = run_lfcvr(view + " --cameras 64");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "light field from " + lf + ": 16 cameras x 2 slabs, ")) << r.output;
  EXPECT_FALSE(contains(r.output, " 0 pages stored")) << r.output;
  const auto other = run_lfcvr(view + " --preset grey");
  ASSERT_EQ(other.status, 0) << other.output;
  EXPECT_TRUE(contains(other.output, "light-field store not used: ")) << other.output;
  EXPECT_TRUE(contains(other.output, "transfer function")) << other.output;
  EXPECT_FALSE(contains(other.output, "light field from")) << other.output;
  const auto alone = run_lfcvr("view --lf " + lf + " --quit --no-dialogs");
  EXPECT_EQ(alone.status, 1) << alone.output;
  EXPECT_TRUE(contains(alone.output, "a store is opened with its stack")) << alone.output;
  const auto missing = run_lfcvr("view " + stack + " --lf " + path("none.lf") + " --quit");
  EXPECT_NE(missing.status, 0) << missing.output;
  EXPECT_TRUE(contains(missing.output, "none.lf")) << missing.output;
}

}  // namespace
