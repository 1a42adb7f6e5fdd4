// Hostile input: every file of <data>/bad must give a one-line lfc::Error that names the
// file, or an image equal to an independent reading (tifffile or Pillow, recorded in the
// fixture) where one exists; nothing may reach stderr, and each file is answered quickly
// (the time is logged, not asserted) under a 1 GiB memory limit. Crafted files check that
// declared sizes far beyond the data are refused by the limit instead of allocated.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/io/scratch_dir.h"
#include "tests/io/tiff_builder.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;
using testing::BuilderPage;
using testing::TiffBuilder;

const std::string kData = LFC_SHARED_DATA_DIR;
constexpr std::uint64_t kLimit = std::uint64_t(1) << 30;

std::uint64_t fnv1a(const void* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

nlohmann::json bad_fixture() {
  std::ifstream in(std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/zstack_reference.json");
  if (!in) return nlohmann::json::array();
  return nlohmann::json::parse(in).value("bad", nlohmann::json::array());
}

std::vector<std::string> bad_paths() {
  std::vector<std::string> out;
  for (const auto& e : bad_fixture()) out.push_back(e["path"].get<std::string>());
  if (out.empty()) out.push_back("(fixture missing)");
  return out;
}

class BadFile : public ::testing::TestWithParam<std::string> {};

TEST_P(BadFile, ClearErrorOrCorrectImage) {
  if (kData.empty() || !fs::exists(kData + "/README.md"))
    GTEST_SKIP() << "shared test data not found";
  nlohmann::json ref;
  for (const auto& e : bad_fixture())
    if (e["path"] == GetParam()) ref = e;
  ASSERT_FALSE(ref.is_null()) << "fixture missing";
  const std::string path = kData + "/" + GetParam();
  ReadOptions o;
  o.memory_limit = kLimit;
  ::testing::internal::CaptureStderr();
  const auto t0 = std::chrono::steady_clock::now();
  std::string outcome;
  VolumePtr v;
  try {
    v = read_stack(path, o);
  } catch (const Cancelled&) {
    outcome = "cancelled?!";
  } catch (const Error& e) {
    outcome = e.what();
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "") << "libtiff printed to stderr";
  if (!v) {
    EXPECT_EQ(outcome.rfind(path + ": ", 0), 0u) << outcome;  // names the file
    EXPECT_EQ(outcome.find('\n'), std::string::npos) << outcome;
    EXPECT_GT(outcome.size(), path.size() + 8) << "says what is wrong";
    std::printf("[bad file] %s: error in %.3f s: %s\n", GetParam().c_str(), secs,
                outcome.substr(path.size() + 2).c_str());
    return;
  }
  std::printf("[bad file] %s: image %lld x %lld x %lld %s in %.3f s", GetParam().c_str(),
              static_cast<long long>(v->grid().nx), static_cast<long long>(v->grid().ny),
              static_cast<long long>(v->grid().nz), to_string(v->type()), secs);
  if (ref["reference"].is_null()) {
    std::printf(" (no independent reader decodes it)\n");
    return;
  }
  std::printf(" (checked against %s)\n", ref["reference"].get<std::string>().c_str());
  const auto& shape = ref["shape_zyx"];
  ASSERT_EQ(shape.size(), 3u);
  EXPECT_EQ(v->grid().nz, shape[0].get<std::int64_t>());
  EXPECT_EQ(v->grid().ny, shape[1].get<std::int64_t>());
  EXPECT_EQ(v->grid().nx, shape[2].get<std::int64_t>());
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx",
                static_cast<unsigned long long>(fnv1a(v->data(), v->bytes())));
  EXPECT_EQ(std::string(hex), ref["fnv1a"].get<std::string>());
}

std::string param_name(const ::testing::TestParamInfo<std::string>& p) {
  std::string n = p.param;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Shared, BadFile, ::testing::ValuesIn(bad_paths()), param_name);

TEST(ZStackBadInput, FixtureListsEveryBadFile) {
  if (kData.empty() || !fs::exists(kData + "/bad")) GTEST_SKIP() << "shared test data not found";
  std::set<std::string> listed;
  for (const auto& e : bad_fixture()) listed.insert(e["path"].get<std::string>());
  for (const auto& it : fs::recursive_directory_iterator(kData + "/bad")) {
    const std::string name = it.path().filename().string();
    if (!it.is_regular_file() || name == "LICENSE" || name == "COPYRIGHT" ||
        it.path().extension() == ".md" || it.path().extension() == ".head")
      continue;
    EXPECT_TRUE(listed.count(fs::relative(it.path(), kData).string())) << it.path();
  }
}

fs::path temp_file(const std::string& name) {
  const fs::path d = testing::scratch_dir("lfc_zstack_bad");
  fs::create_directories(d);
  return d / name;
}

long max_rss_kb() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

std::string error_of(const std::string& path, const ReadOptions& o) {
  try {
    read_stack(path, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ZStackBadInput, HugeDeclaredSizesAreRefusedByTheLimitNotAllocated) {
  const long rss0 = max_rss_kb();
  ReadOptions o;
  o.memory_limit = kLimit;
  // One page declaring 60000 x 60000 16-bit pixels (6.7 GiB) over 16 bytes of data.
  {
    TiffBuilder b;
    BuilderPage p;
    p.width = 60000;
    p.height = 60000;
    p.bits = 16;
    p.data.assign(16, 0);
    p.declared_bytes = 60000u * 60000u;  // a lie that fits the 32-bit field
    const fs::path path = temp_file("huge_page.tif");
    TiffBuilder::save(path.string(), b.build({p}));
    const std::string msg = error_of(path.string(), o);
    EXPECT_EQ(msg.rfind(path.string() + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find("over the memory limit of 1.0 GiB"), std::string::npos) << msg;
    EXPECT_NE(msg.find("6.7 GiB"), std::string::npos) << msg;
  }
  // ImageJ's contiguous layout declaring 2^30 images of 64 KiB after a 64 KiB file.
  {
    TiffBuilder b;
    BuilderPage p;
    p.width = 256;
    p.height = 128;
    p.bits = 16;
    p.data.assign(256 * 128 * 2, 1);
    p.description = "ImageJ=1.53f\nimages=1073741824\nslices=1073741824\n";
    const fs::path path = temp_file("huge_imagej.tif");
    TiffBuilder::save(path.string(), b.build({p}));
    const std::string msg = error_of(path.string(), o);
    EXPECT_EQ(msg.rfind(path.string() + ": file is truncated", 0), 0u) << msg;
  }
  // Many valid pages whose total exceeds the limit: refused as a whole, before reading.
  {
    TiffBuilder b;
    std::vector<BuilderPage> pages(40);
    for (auto& p : pages) {
      p.width = 64;
      p.height = 64;
      p.data.assign(64 * 64, 7);
    }
    const fs::path path = temp_file("many_pages.tif");
    TiffBuilder::save(path.string(), b.build(pages));
    ReadOptions tight;
    tight.memory_limit = 100 * 1024;  // 160 KiB of voxels needed
    const std::string msg = error_of(path.string(), tight);
    EXPECT_NE(msg.find("reading needs"), std::string::npos) << msg;
    EXPECT_NE(msg.find("over the memory limit of 100.0 KiB"), std::string::npos) << msg;
  }
  // None of this touched memory on the scale of the declared sizes.
  const long grown_mb = (max_rss_kb() - rss0) / 1024;
  std::printf("[bad file] peak RSS grew by %ld MiB\n", grown_mb);
  EXPECT_LT(grown_mb, 512);
}

TEST(ZStackBadInput, DataShorterThanDeclaredIsAnError) {
  TiffBuilder b;
  BuilderPage p;
  p.width = 32;
  p.height = 32;
  p.data.assign(100, 3);  // 1024 needed
  const fs::path path = temp_file("short_strip.tif");
  TiffBuilder::save(path.string(), b.build({p}));
  const std::string msg = error_of(path.string(), ReadOptions{});
  // libtiff replaces an implausible single-strip byte count by the computed one, so the
  // failure is the short read at the end of the file.
  EXPECT_EQ(msg.rfind(path.string() + ": ", 0), 0u) << msg;
  EXPECT_NE(msg.find("strip 0 of page 0"), std::string::npos) << msg;
}

}  // namespace
}  // namespace lfc::io
