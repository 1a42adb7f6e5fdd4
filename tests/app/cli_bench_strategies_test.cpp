// `lfcvr bench strategies` argument checks that need the executable: a bad --viewport
// for a stored light field is refused with a message naming it, never wrapped or cut.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "run_child.h"

namespace {

namespace fs = std::filesystem;

TEST(CliBenchStrategies, BadViewportIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("lfcvr_cli_bench_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string trace = (dir / "orbit.json").string();
  auto r = lfc::test::run_child(
      {LFCVR_EXE, "trace", "generate", "--kind", "orbit", "--frames", "5", "--out", trace});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // --lf is checked as a folder before the viewport; its contents are never read here.
  for (const std::string viewport : {"4294967297x100", "320x180abc", "0x10", "320"}) {
    r = lfc::test::run_child({LFCVR_EXE, "bench", "strategies", "--lf", dir.string(), "--trace",
                              trace, "--viewport", viewport, "--out", (dir / "out").string()});
    EXPECT_EQ(r.exit_code, 1) << viewport << "\n" << r.err;
    EXPECT_NE(r.err.find("--viewport must be WxH, got '" + viewport + "'"), std::string::npos)
        << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

}  // namespace
