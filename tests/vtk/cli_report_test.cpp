// `lfcvr report` end to end under Xvfb on the golgi stack, small: the page opens in headless
// Chromium with every image loaded and nothing fetched; every SSIM of the report agrees
// with scikit-image recomputing it from the saved frames; bad input (an unreadable stack, a
// bad trace) gets one clear line naming the file and leaves no folder; a method that fails
// mid-run is reported as failed with its reason while the rest is measured; --compare.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/support/cli_run.h"
#include "vtklfc/io/image_io.h"

namespace {

namespace fs = std::filesystem;
using lfc::testing::contains;
using lfc::testing::run_lfcvr;

const std::string kGolgi =
    std::string(LFC_SHARED_DATA_DIR) + "/stacks/xyz_calibrated_16bit__golgi_bfa.tif";

// A small report: 2 traces, 2 strategies, 2 preview LODs, 2 camera counts, 128 x 72.
const char* kSmall =
    " --size 128x72 --cameras 32 --camera-sweep 12,32 --few-cameras 8 --frames 6 --fps 5"
    " --failures jumps --failure-frames 10 --strategies lru,probability --idle-sweep 8pages"
    " --save-frames -q";

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int shell(const std::string& cmd, std::string* output = nullptr) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::size_t n;
  std::string out;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int st = pclose(p);
  if (output) *output = out;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

class CliReport : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kGolgi)) GTEST_SKIP() << "test stack not found: " << kGolgi;
    dir_ = fs::temp_directory_path() /
           ("lfcvr_cli_report_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

void check_page(const std::string& report) {
  for (const char* f : {"report.html", "frames.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(fs::path(report) / f)) << f;
  EXPECT_FALSE(fs::exists(report + ".tmp-" + std::to_string(::getpid()))) << "staging folder left";
  const std::string html = read_text(fs::path(report) / "report.html");
  for (const char* what : {"Speed against accuracy", "Pareto front", "SSIM over time", "Source mix",
                           "Stability where methods fail", "What the scene needs", "Histogram",
                           "frames to recover", "SSIM map", "commit ", "<svg"})
    EXPECT_TRUE(contains(html, what)) << what;
  // Nothing to fetch: every src and href is a data: URI or an anchor in the page.
  const std::regex attr("(src|href)=\"([^\"]*)\"");
  int images = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator();
       ++it) {
    const std::string v = (*it)[2].str();
    EXPECT_TRUE(v.rfind("data:image/png;base64,", 0) == 0 || v.rfind("#", 0) == 0)
        << v.substr(0, 80);
    images += (*it)[1].str() == "src";
  }
  EXPECT_GE(images, 6) << "worst-frame triplets";
  EXPECT_TRUE(contains(html, "default-src 'none'")) << "the page forbids fetches";
  const nlohmann::json j = nlohmann::json::parse(read_text(fs::path(report) / "summary.json"));
  ASSERT_EQ(j["traces"].size(), 2u);
  std::vector<std::string> ids;
  for (const auto& m : j["traces"][0]["methods"]) {
    ids.push_back(m["id"]);
    EXPECT_FALSE(m["failed"].get<bool>()) << m.dump();
  }
  for (const char* id : {"vtk-full", "vtk-preview-lod2", "vtk-preview-lod4", "light-field",
                         "lfcvr-lru-32pages", "lfcvr-probability-32pages",
                         "lfcvr-probability-8pages", "lfcvr-probability-32pages-8cameras"})
    EXPECT_NE(std::find(ids.begin(), ids.end(), id), ids.end()) << id;
  EXPECT_EQ(j["camera_sweep"].size(), 2u);
}

void check_in_chromium(const std::string& report, const std::string& scratch) {
  if (shell("command -v chromium") != 0) {
    std::printf("chromium not installed (scripts/deps.sh): browser check skipped\n");
    return;
  }
  const std::string url = "file://" + fs::absolute(report + "/report.html").string();
  // No network: the page's policy forbids fetches, and the browser gets no resolver or proxy.
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --hide-scrollbars --virtual-time-budget=10000"
      " --host-resolver-rules='MAP * ~NOTFOUND' --proxy-server=127.0.0.1:9 --user-data-dir=" +
      scratch + "/chromium-profile";
  std::string dom;
  ASSERT_EQ(shell("chromium" + flags + " --dump-dom " + url, &dom), 0) << dom;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex("data-images-ok=\"([0-9]+)/([0-9]+)\"")))
      << dom.substr(0, 2000);
  EXPECT_EQ(m[1].str(), m[2].str()) << "images that did not load";
  EXPECT_GE(std::stoi(m[2].str()), 6);
  const std::string shot = scratch + "/shot.png";
  std::string out;
  ASSERT_EQ(
      shell("chromium" + flags + " --window-size=1280,2400 --screenshot=" + shot + " " + url, &out),
      0)
      << out;
  const lfc::ImageRGBA8 img = lfc::io::read_png(shot);
  ASSERT_EQ(img.width, 1280);
  // Not blank: a good share of pixels is not the white page, and there are many colours.
  std::size_t inked = 0, colours = 0;
  std::vector<bool> seen(1 << 12, false);
  for (std::size_t i = 0; i < img.pixels.size(); i += 4) {
    const int r = img.pixels[i], g = img.pixels[i + 1], b = img.pixels[i + 2];
    inked += (r < 240 || g < 240 || b < 240) ? 1 : 0;
    const int key = (r >> 4) << 8 | (g >> 4) << 4 | (b >> 4);
    if (!seen[key]) seen[key] = true, ++colours;
  }
  EXPECT_GT(double(inked) / double(img.pixels.size() / 4), 0.05) << "screenshot looks blank";
  EXPECT_GT(colours, 30u) << "screenshot has almost no colours";
}

void check_against_skimage(const std::string& report) {
  if (shell("/usr/bin/python3 -c 'import skimage, PIL, scipy'") != 0) {
    std::printf("/usr/bin/python3 with scikit-image not found: SSIM cross-check skipped\n");
    return;
  }
  std::string out;
  const int rc =
      shell("/usr/bin/python3 " + std::string(LFC_SOURCE_DIR) +
                "/datasets-scripts/ssim_crosscheck.py --report " + report + " --tolerance 1e-4",
            &out);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(contains(out, " 0 frames without saved images")) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("([0-9]+) frame SSIMs"))) << out;
  EXPECT_GT(std::stoi(m[1].str()), 200) << out;
  std::printf("%s", out.c_str());
}

// One report for all of these (each gtest case is its own process under ctest).
TEST_F(CliReport, SmallReportOpensInABrowserAndEverySsimAgreesWithScikitImage) {
  const std::string report = path("small");
  const auto r = run_lfcvr("report --stack " + kGolgi + kSmall + " --out " + report);
  ASSERT_EQ(r.status, 0) << r.output;
  {
    SCOPED_TRACE("the page");
    check_page(report);
  }
  {
    SCOPED_TRACE("headless chromium");
    check_in_chromium(report, dir_.string());
  }
  {
    SCOPED_TRACE("scikit-image");
    check_against_skimage(report);
  }
  SCOPED_TRACE("--compare");
  const std::string cmp = path("compare");
  const auto c = run_lfcvr("report --compare " + report + " " + report + " --out " + cmp);
  ASSERT_EQ(c.status, 0) << c.output;
  const std::string html = read_text(fs::path(cmp) / "report.html");
  EXPECT_TRUE(contains(html, "Comparison of two lfcvr reports"));
  EXPECT_TRUE(contains(html, "lfcvr-probability-32pages"));
  EXPECT_FALSE(contains(html, "class=\"num worse\"")) << "a report against itself differs nowhere";
  const auto bad =
      run_lfcvr("report --compare " + report + " " + dir_.string() + " --out " + path("cmp2"));
  EXPECT_NE(bad.status, 0);
  EXPECT_TRUE(contains(bad.output, dir_.string() + "/summary.json")) << bad.output;
  EXPECT_FALSE(fs::exists(path("cmp2")));
}

TEST_F(CliReport, BadInputNamesTheFileAndWritesNothing) {
  const std::string junk = path("junk.tif");
  std::ofstream(junk) << "this is not a TIFF file";
  auto r = run_lfcvr("report --stack " + junk + kSmall + " --out " + path("bad1"));
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(contains(r.output, "lfcvr: error:")) << r.output;
  EXPECT_TRUE(contains(r.output, junk)) << r.output;
  EXPECT_FALSE(fs::exists(path("bad1")));

  const std::string trace = path("bad_trace.json");
  std::ofstream(trace) << "{\"format\": \"lfcvr-trace\", \"frames\": [ {\"time\": ";
  r = run_lfcvr("report --stack " + kGolgi + kSmall + " --trace " + trace + " --out " +
                path("bad2"));
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(contains(r.output, trace)) << r.output;
  EXPECT_FALSE(fs::exists(path("bad2")));

  r = run_lfcvr("report --stack " + kGolgi + " --strategies nonsense --out " + path("bad3"));
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(contains(r.output, "nonsense")) << r.output;
  EXPECT_FALSE(fs::exists(path("bad3")));
}

TEST_F(CliReport, CtrlCLeavesNoHalfWrittenReport) {
  const std::string out = path("interrupted");
  // SIGINT 4 s into a default report (minutes long): in the middle of the measuring.
  const auto r = run_lfcvr("report --stack " + kGolgi + " -q --out " + out,
                           "timeout --preserve-status -s INT 4");
  EXPECT_EQ(r.status, 130) << r.output;
  EXPECT_TRUE(contains(r.output, "lfcvr: cancelled")) << r.output;
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find("interrupted.tmp-"), std::string::npos) << e.path();
}

TEST_F(CliReport, AMethodFailingMidRunIsReportedAndTheRestMeasured) {
  // A zoom from 3 to 0.15 bounding radii: the last frames' eye is inside the (flat) volume;
  // VTK renders them, the engine refuses them, so the light field and LFCVR fail at frame 8.
  const std::string trace = path("zoom.json");
  ASSERT_EQ(
      run_lfcvr("trace generate --kind zoom-in --zoom-factor 20 --frames 10 --out " + trace).status,
      0);
  const std::string out = path("failing");
  const auto r =
      run_lfcvr("report --stack " + kGolgi +
                " --size 128x72 --cameras 32 --camera-sweep 32 --few-cameras 0 --failures none"
                " --strategies probability --idle-sweep 8pages -q --trace " +
                trace + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read_text(fs::path(out) / "summary.json"));
  int failed = 0, measured = 0;
  for (const auto& m : j["traces"][0]["methods"]) {
    if (m["failed"].get<bool>()) {
      ++failed;
      EXPECT_TRUE(contains(m["failure"].get<std::string>(), "at frame 8 of 10: view: the eye"))
          << m.dump();
      EXPECT_FALSE(m.contains("mean_ssim")) << "no figure for a failed method";
    } else {
      ++measured;
      EXPECT_TRUE(m.contains("mean_ssim"));
    }
    if (m["family"] == "vtk-full" || m["family"] == "vtk-preview") {
      EXPECT_FALSE(m["failed"].get<bool>()) << m.dump();
    } else {
      EXPECT_TRUE(m["failed"].get<bool>()) << m.dump();
    }
  }
  EXPECT_GE(failed, 3);
  EXPECT_GE(measured, 3);
  const std::string html = read_text(fs::path(out) / "report.html");
  EXPECT_TRUE(contains(html, "failed: at frame ")) << "the page says which method failed and why";
}

}  // namespace
