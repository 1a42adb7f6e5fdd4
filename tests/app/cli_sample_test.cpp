// `lfcvr sample` as a user runs it: Ctrl-C or a SIGTERM in the middle ends it with status 130
// and leaves neither the target nor a temporary file; a stack no disk can hold is refused
// at once, in one line naming the file.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tests/app/run_child.h"
#include "tests/io/scratch_dir.h"

namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  return lfc::io::testing::scratch_dir("lfc_cli_sample");
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

void expect_nothing_named(const std::string& stem) {
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find(stem), std::string::npos) << e.path();
}

}  // namespace

// 1024 x 1024 x 400 takes some 20 s here: the signal lands while the cells are placed or
// the slices written, and either way the command cancels cleanly.
TEST(CliSample, InterruptOrTerminateLeavesNoFile) {
  for (const std::string signal : {"INT", "TERM"}) {
    const std::string out = (scratch() / ("cut-" + signal + ".tif")).string();
    const auto r =
        lfc::test::run_child({"/usr/bin/timeout", "--preserve-status", "-s", signal, "1.5",
                              LFCVR_EXE, "sample", "--size", "1024x1024x400", "-o", out},
                             60.0);
    EXPECT_EQ(r.exit_code, 130) << signal << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, "lfcvr: cancelled")) << r.err;
    EXPECT_FALSE(fs::exists(out));
    expect_nothing_named("cut-" + signal + ".tif");
  }
}

TEST(CliSample, AStackNoDiskHoldsIsRefusedAtOnce) {
  const std::string out = (scratch() / "petabytes.tif").string();
  const auto r = lfc::test::run_child(
      {LFCVR_EXE, "sample", "-q", "--size", "65535x65535x1000000", "-o", out}, 30.0);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_LT(r.seconds, 5.0);
  EXPECT_TRUE(contains(r.err, out + ": the stack needs ")) << r.err;
  EXPECT_TRUE(contains(r.err, " free")) << r.err;
  expect_nothing_named("petabytes.tif");
}
