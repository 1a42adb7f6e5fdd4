// `lfcvr lightfield build|info|render` end to end on the golgi stack: a small light field
// is built into a store, described, and rendered with every page, with none of the
// non-empty pages (the volume read from the fallback: blue) and with half of them; every bad
// argument, an existing target and a corrupt store get a clear message and a non-zero exit, never
// an abort.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/cli_run.h"
#include "vtklfc/core/compositor/compositor.h"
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

class CliLightField : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("lfcvr_cli_lightfield_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string out(const std::string& name) { return (dir_ / name).string(); }
  /// A 12-camera light field of the golgi stack, built once for the suite.
  static const std::string& store() {
    static std::string path;
    static RunResult built;
    if (path.empty()) {
      path = out("golgi_lf");
      built = run("lightfield build -q --stack " + kGolgi +
                  " --cameras 12 --size 160x160 --mapper cpu --out " + path);
      std::printf("%s", built.output.c_str());
    }
    EXPECT_EQ(built.status, 0) << built.output;
    return path;
  }
  static fs::path dir_;
};
fs::path CliLightField::dir_;

TEST_F(CliLightField, BuildWritesAStoreAndPrintsItsShape) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string lf = store();
  EXPECT_TRUE(fs::exists(lf + "/manifest.json"));
  EXPECT_TRUE(fs::exists(lf + "/pages.bin"));
  EXPECT_TRUE(fs::exists(lf + "/fallback.bin"));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_FALSE(contains(e.path().filename().string(), ".tmp-")) << e.path();
  const RunResult info = run("lightfield info --lf " + lf);
  ASSERT_EQ(info.status, 0) << info.output;
  for (const char* what : {"spherical, 12 cameras", "pages: ", "non-empty", "fallback: factor 8",
                           "uniformity", "covering radius", "transfer function: green"})
    EXPECT_TRUE(contains(info.output, what)) << what << "\n" << info.output;
  // A second build to the same place needs --force.
  const RunResult again =
      run("lightfield build -q --stack " + kGolgi + " --cameras 12 --size 64x64 --out " + lf);
  EXPECT_EQ(again.status, 1) << again.output;
  EXPECT_TRUE(contains(again.output, "--force")) << again.output;
}

TEST_F(CliLightField, RenderWithAllNoneAndHalfOfThePagesResident) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string lf = store();
  const std::string view = " --azimuth 35 --elevation 40 --size 96x96 --aperture 1";
  double missing[3];
  const char* residents[3] = {"all", "none", "0.5"};
  for (int i = 0; i < 3; ++i) {
    const std::string tag = std::to_string(i);
    const RunResult r = run("lightfield render --lf " + lf + view + " --resident " + residents[i] +
                            " --seed 3 --out " + out("r" + tag + ".png") + " --sources-map " +
                            out("s" + tag + ".png") + " --missing-map " + out("m" + tag + ".png"));
    ASSERT_EQ(r.status, 0) << r.output;
    const std::size_t at = r.output.find("missing ray contribution ");
    ASSERT_NE(at, std::string::npos) << r.output;
    missing[i] = std::stod(r.output.substr(at + 25));
    EXPECT_TRUE(contains(r.output, "rendered 96 x 96 on the CPU in")) << r.output;
    // 12 cameras are 55 degrees apart: an aperture of one spacing blends into ghosts.
    EXPECT_TRUE(contains(r.output, "lfcvr: warning: ")) << r.output;
    EXPECT_TRUE(contains(r.output, "12 cameras are 54.7 degrees apart")) << r.output;
  }
  // EMPTY pages need no slot and always count as resident, so "none" misses exactly the
  // rays that read non-empty pages: most, not all; half of the pages misses about half.
  EXPECT_EQ(missing[0], 0.0);
  EXPECT_GT(missing[1], 30.0);
  EXPECT_LT(missing[1], 100.0);
  EXPECT_GT(missing[2], 0.2 * missing[1]);
  EXPECT_LT(missing[2], 0.8 * missing[1]);
  // Everything resident: no blue in the sources map; nothing resident: no grey where the
  // volume is (every opaque pixel read the fallback).
  std::uint8_t grey[4], blue[4];
  lfc::source_colour(lfc::CompositorSource::FullLightField, grey);
  lfc::source_colour(lfc::CompositorSource::Fallback, blue);
  const lfc::ImageRGBA8 s0 = lfc::io::read_png(out("s0.png"));
  const lfc::ImageRGBA8 s1 = lfc::io::read_png(out("s1.png"));
  const lfc::ImageRGBA8 r0 = lfc::io::read_png(out("r0.png"));
  ASSERT_EQ(s0.width, 96);
  int visible = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      EXPECT_EQ(s0.at(x, y)[0], s0.at(x, y)[2]);  // grey (shaded), never blue
      if (r0.at(x, y)[1] > 40) {
        ++visible;
        EXPECT_GT(s1.at(x, y)[2], s1.at(x, y)[0] + 30) << x << "," << y;  // blue
      }
    }
  EXPECT_GT(visible, 30);
  const lfc::ImageRGBA8 m1 = lfc::io::read_png(out("m1.png"));
  const lfc::ImageRGBA8 m0 = lfc::io::read_png(out("m0.png"));
  int white = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      EXPECT_EQ(m0.at(x, y)[0], 0);
      white += m1.at(x, y)[0] == 255;
    }
  EXPECT_GT(white, 96 * 96 / 20);
}

TEST_F(CliLightField, BuildFitsTheCameraCountAndTheImagesToTheScene) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  // An unreachable target stops at the cap and stores the cap's light field.
  const std::string lf = out("fitted");
  const RunResult r = run("lightfield build --stack " + kGolgi +
                          " --cameras 12 --max-cameras 24 --target-ssim 0.99999 --size 96x96 "
                          "--mapper cpu --out " + lf);
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* what : {"content: ", "% of the box", "fitting: doubling from 12 cameras",
                           "  12 cameras, 1 slab: mean SSIM", "  24 cameras, 1 slab: mean SSIM",
                           "the caps (24 cameras) came before SSIM 0.99999: storing the best "
                           "tried, 24 cameras", "wrote "})
    EXPECT_TRUE(contains(r.output, what)) << what << "\n" << r.output;
  const RunResult info = run("lightfield info --lf " + lf);
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_TRUE(contains(info.output, "spherical, 24 cameras")) << info.output;
  // --whole-box: no content line; the fitted images are never larger than the box's.
  const RunResult whole = run("lightfield build --stack " + kGolgi +
                              " --cameras 12 --size 96x96 --mapper cpu --whole-box --out " +
                              out("whole"));
  ASSERT_EQ(whole.status, 0) << whole.output;
  EXPECT_FALSE(contains(whole.output, "content: ")) << whole.output;
  const RunResult refused = run("lightfield build -q --stack " + kGolgi +
                                " --cameras 48 --max-cameras 24 --target-ssim 0.9 --size 96x96 "
                                "--mapper cpu --out " + out("refused"));
  EXPECT_EQ(refused.status, 1) << refused.output;
  EXPECT_TRUE(contains(refused.output, "cameras 48 to 24")) << refused.output;
  EXPECT_FALSE(fs::exists(out("refused")));
  // --max-slabs fits the slab count too: one depth, then two slabs, at the one camera count.
  const std::string slabbed = out("fitted_slabs");
  const RunResult s = run("lightfield build --stack " + kGolgi +
                          " --cameras 12 --max-cameras 12 --max-slabs 2 --target-ssim 0.99999 "
                          "--size 96x96 --mapper cpu --out " + slabbed);
  ASSERT_EQ(s.status, 0) << s.output;
  for (const char* what : {"the slabs doubled from 1 to at most 2", "  12 cameras, 1 slab: mean",
                           "  12 cameras, 2 slabs: mean", "storing the best tried, 12 cameras"})
    EXPECT_TRUE(contains(s.output, what)) << what << "\n" << s.output;
  for (const auto& [args, why] : std::vector<std::pair<std::string, std::string>>{
           {"--max-slabs 4", "--max-slabs fits the slab count to --target-ssim"},
           {"--slabs 4 --max-slabs 2 --target-ssim 0.9", "--max-slabs 2 is below --slabs 4"},
           {"--max-slabs 9 --target-ssim 0.9", "--max-slabs"}}) {
    const RunResult bad = run("lightfield build -q --stack " + kGolgi + " --cameras 12 " + args +
                              " --size 96x96 --mapper cpu --out " + out("refused"));
    EXPECT_NE(bad.status, 0) << args << "\n" << bad.output;
    EXPECT_TRUE(contains(bad.output, why)) << args << "\n" << bad.output;
    EXPECT_FALSE(fs::exists(out("refused"))) << args;
  }
}

// `lightfield fit` prints every candidate it tried (cameras and slabs) and the one chosen,
// and writes them as CSV; --slabs alone keeps that slab count throughout.
TEST_F(CliLightField, FitTriesCamerasAndSlabsAndSaysWhichItChose) {
  if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
  const std::string csv = out("fit.csv");
  const std::string fit = "lightfield fit -q --stack " + kGolgi +
                          " --first 12 --max-cameras 24 --target-ssim 0.99999 --size 96x96 "
                          "--views 1 --mapper cpu ";
  const RunResult r = run(fit + "--csv " + csv);
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* what : {"1 to 8 depth slabs (smallest predicted size first)", "cameras  slabs",
                           "the caps came first; the best tried at", "wrote "})
    EXPECT_TRUE(contains(r.output, what)) << what << "\n" << r.output;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("cameras,slabs,mean_ssim,", 0), 0u) << header;
  // The chosen column by its name.
  std::vector<std::string> names;
  for (std::size_t at = 0, next; at <= header.size(); at = next + 1) {
    next = header.find(',', at);
    if (next == std::string::npos) next = header.size();
    names.push_back(header.substr(at, next - at));
  }
  const auto chosen_at = std::find(names.begin(), names.end(), "chosen") - names.begin();
  ASSERT_LT(std::size_t(chosen_at), names.size()) << header;
  int rows = 0, chosen = 0, slab_rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::size_t at = 0;
    for (std::ptrdiff_t i = 0; i < chosen_at; ++i) at = line.find(',', at) + 1;
    chosen += line.compare(at, 1, "1") == 0;
    slab_rows += line.rfind("12,2,", 0) == 0;
  }
  EXPECT_GE(rows, 3);  // 12 x 1, 12 x 2, 24 x 1 at least
  EXPECT_EQ(chosen, 1);
  EXPECT_EQ(slab_rows, 1);
  const RunResult fixed = run(fit + "--slabs 2");
  ASSERT_EQ(fixed.status, 0) << fixed.output;
  EXPECT_TRUE(contains(fixed.output, ", 2 depth slabs, 12 to 24 cameras")) << fixed.output;
  EXPECT_FALSE(contains(fixed.output, "smallest predicted")) << fixed.output;
  const RunResult below = run(fit + "--slabs 4 --max-slabs 2");
  EXPECT_NE(below.status, 0);
  EXPECT_TRUE(contains(below.output, "--max-slabs is below --slabs")) << below.output;
}

TEST_F(CliLightField, BadArgumentsAndBadStoresGetAMessageAndAnExitCode) {
  const bool have = fs::exists(kGolgi);
  const std::string lf = have ? store() : out("nothing");
  // A corrupt copy of the store: pages.bin cut short.
  const std::string bad = out("corrupt_lf");
  if (have) {
    fs::remove_all(bad);
    fs::copy(lf, bad, fs::copy_options::recursive);
    fs::resize_file(bad + "/pages.bin", fs::file_size(bad + "/pages.bin") - 100);
  }
  fs::create_directories(out("not_a_store"));
  const std::string build = "lightfield build -q --stack " + kGolgi + " ";
  const std::string render = "lightfield render --lf " + lf + " ";
  const std::string png = " --out " + out("x.png");
  const struct {
    std::string args, message;
    bool needs_data;
  } cases[] = {
      {"lightfield", "subcommand", false},
      {"lightfield build --out " + out("b"), "--stack", false},
      {build, "--out", true},
      {build + "--cameras 0 --out " + out("b"), "--cameras", true},
      {build + "--parameterization cubic --out " + out("b"), "cubic", true},
      {build + "--page 0 --out " + out("b"), "--page", true},
      {build + "--size 100 --out " + out("b"), "WxH", true},
      {build + "--mapper opengl --out " + out("b"), "opengl", true},
      {build + "--preset rainbow --out " + out("b"), "rainbow", true},
      {build + "--distance 1 --out " + out("b"), "--distance", true},
      {build + "--out " + out("missing/b"), "does not exist", true},
      {build + "--channel 4 --out " + out("b"), "channel", true},
      {build + "--force --out " + out("not_a_store"), "not a light-field store", true},
      {"lightfield info --lf " + out("nowhere"), "nowhere", false},
      {"lightfield info --lf " + out("not_a_store"), "not_a_store", false},
      {"lightfield info --lf " + bad, "pages.bin", true},
      {"lightfield render --lf " + bad + png, "pages.bin", true},
      {render + "--aperture -1" + png, "--aperture", true},
      {render + "--aperture 3.5" + png, "--aperture", true},  // above the full aperture
      // Views the light field cannot serve: refused with the reason, nothing written.
      {render + "--focus 2.9" + png, "so near the light-field cameras", true},
      {render + "--focus 3" + png, "at or behind the eye", true},
      {render + "--distance 5 --focus 4" + png, "between the eye and the light-field cameras",
       true},
      {build + "--cameras 1 --out " + out("b"), "at least 3 cameras", true},
      {build + "--cameras 2 --out " + out("b"), "at least 3 cameras", true},
      {render + "--resident 1.5" + png, "all, none or a fraction", true},
      {render + "--resident some" + png, "all, none or a fraction", true},
      {render + "--size 0x10" + png, "1 to", true},
      {render + "--size 4294967297x10" + png, "1 to", true},  // would wrap to 1x10 as int
      {render + "--background 1,2" + png, "R,G,B", true},
      {render + "--elevation 91" + png, "--elevation", true},
      {render + "--out " + out("x.jpg"), ".png", true},
      {render + "--out " + out("missing/x.png"), "does not exist", true},
      {render + png + " --missing-map " + out("m.tif"), ".png", true},
      {render, "--out", true},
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
  EXPECT_FALSE(fs::exists(out("x.png")));
  EXPECT_FALSE(fs::exists(out("b")));
}

}  // namespace
