// `lfcvr bench strategies` argument checks that need the executable: a bad --viewport
// for a stored light field is refused with a message naming it, never wrapped or cut; the
// findings of issue 11 (hex and absurd budgets, a byte budget below a page, options a
// synthetic light field ignores, oversized traces, the output folder made only at the end)
// are clear errors before any work.
#include <unistd.h>

#include <filesystem>
#include <fstream>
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

struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("lfcvr_cli_bench11_" + std::to_string(getpid()));
  std::string trace = (dir / "orbit.json").string();
  Scratch() {
    fs::create_directories(dir);
    const auto r = lfc::test::run_child(
        {LFCVR_EXE, "trace", "generate", "--kind", "orbit", "--frames", "5", "--out", trace});
    EXPECT_EQ(r.exit_code, 0) << r.err;
  }
  ~Scratch() { fs::remove_all(dir); }
  lfc::test::ChildResult bench(std::vector<std::string> extra, const std::string& out) const {
    std::vector<std::string> argv = {LFCVR_EXE,
                                     "bench",
                                     "strategies",
                                     "--synthetic",
                                     "spherical:cameras=20,width=64,page=16",
                                     "--trace",
                                     trace,
                                     "--out",
                                     out};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return lfc::test::run_child(argv, 120.0);
  }
};

TEST(CliBenchStrategies, BadBudgetsAndIgnoredOptionsAreRefusedBeforeAnyWork) {
  const Scratch s;
  const std::string out = (s.dir / "out").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--budget", "0x10"}, "budget '0x10'"},
      {{"--budget", "1e13ms"}, "more than 24 hours per frame"},
      {{"--budget", "infms"}, "budget 'infms'"},
      {{"--viewport", "640x360"}, "--viewport applies to --lf only"},
      {{"--tile", "16"}, "--tile applies to --lf only"},
      {{"--upload-cost", "pcie:fast,1"}, "upload cost 'pcie:fast,1'"},
  };
  for (const auto& [extra, message] : cases) {
    const auto r = s.bench(extra, out);
    EXPECT_EQ(r.exit_code, 1) << extra[1] << "\n" << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(r.out.find("light field "), std::string::npos) << "work began: " << r.out;
    EXPECT_FALSE(fs::exists(out)) << extra[1];
  }
  // The closed-form model has no ray sampling: asking for it is an error, not a note.
  auto r = lfc::test::run_child({LFCVR_EXE, "bench", "strategies", "--synthetic",
                                 "model:cameras=20,width=64,page=16", "--trace", s.trace, "--meter",
                                 "rays", "--out", out});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--meter pages"), std::string::npos) << r.err;
}

TEST(CliBenchStrategies, ByteBudgetBelowOnePageIsAnError) {
  const Scratch s;
  const auto r = s.bench({"--budget", "1B"}, (s.dir / "out").string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.err.find("budget 1B is less than one page (1024 bytes)"), std::string::npos) << r.err;
}

TEST(CliBenchStrategies, OutputFolderIsCheckedBeforeTheRun) {
  const Scratch s;
  const fs::path file = s.dir / "a-file";
  std::ofstream(file.string()) << "x";
  const auto r = s.bench({}, (file / "out").string());  // a folder under a regular file
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot create " + (file / "out").string()), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("light field "), std::string::npos) << "work began: " << r.out;
  // A writable folder exists as soon as the run starts and holds the outputs at the end.
  const fs::path out = s.dir / "new" / "out";
  const auto ok = s.bench({"--budget", "2ms", "--strategies", "lru,probability"}, out.string());
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  for (const char* f : {"frames.csv", "timings.csv", "summary.md", "summary.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_NE(ok.out.find("forecast (worker)"), std::string::npos) << ok.out;
}

TEST(CliBenchStrategies, OversizedTraceIsAClearError) {
  const Scratch s;
  const fs::path huge = s.dir / "huge.json";
  std::ofstream(huge.string()) << "{";
  fs::resize_file(huge, (256ull << 20) + 1);  // sparse: no disk used
  const auto r = lfc::test::run_child({LFCVR_EXE, "bench", "strategies", "--synthetic",
                                       "spherical:cameras=20,width=64,page=16", "--trace",
                                       huge.string(), "--out", (s.dir / "out").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("a trace may have"), std::string::npos) << r.err;
  EXPECT_LT(r.max_rss_kib, 200 * 1024) << "the file was read";
}

}  // namespace
