// Hostile input: every file of <data>/bad must give a one-line lfc::Error that names the
// file, or an image equal to an independent reading (tifffile or Pillow, recorded in the
// fixture) where one exists; nothing may reach stderr, and each file is answered quickly
// (the time is logged, not asserted) under a 1 GiB memory limit. Crafted files check that
// declared sizes far beyond the data are refused by the limit instead of allocated.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <map>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tiffio.h>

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
    // The 16 bytes in the file cannot fill it: refused before the limit is even asked.
    EXPECT_NE(msg.find("more than its uncompressed data in the file decodes to"),
              std::string::npos)
        << msg;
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

// ---------------------------------------------------------------------------------------
// Issue 12, classes 1 and 2: sizes the file cannot fill, and libtiff warnings.

// A little-endian uint16 stack written by libtiff: classic or BigTIFF, striped or tiled,
// uncompressed or deflate; voxel (x, y, z) = x + 10 y + 1000 z.
void write_libtiff_stack(const std::string& path, bool bigtiff, bool tiled, int compression,
                         std::uint32_t w, std::uint32_t h, int pages, std::uint32_t rows_per_strip,
                         const std::string& description = "") {
  TIFF* t = TIFFOpen(path.c_str(), bigtiff ? "w8" : "w");
  ASSERT_NE(t, nullptr);
  std::vector<std::uint16_t> plane(std::size_t(w) * h);
  for (int z = 0; z < pages; ++z) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, w);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, h);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_COMPRESSION, compression);
    if (z == 0 && !description.empty())
      TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, description.c_str());
    for (std::uint32_t y = 0; y < h; ++y)
      for (std::uint32_t x = 0; x < w; ++x)
        plane[std::size_t(y) * w + x] = std::uint16_t(x + 10 * y + 1000 * std::uint32_t(z));
    if (tiled) {
      TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
      TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
      std::vector<std::uint16_t> tile(256);
      for (std::uint32_t ty = 0; ty < h; ty += 16)
        for (std::uint32_t tx = 0; tx < w; tx += 16) {
          for (std::uint32_t j = 0; j < 16; ++j)
            for (std::uint32_t i = 0; i < 16; ++i)
              tile[j * 16 + i] = (ty + j < h && tx + i < w) ? plane[(ty + j) * w + tx + i] : 0;
          ASSERT_GE(TIFFWriteTile(t, tile.data(), tx, ty, 0, 0), 0);
        }
    } else {
      TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, rows_per_strip);
      for (std::uint32_t y = 0; y < h; ++y)
        ASSERT_EQ(TIFFWriteScanline(t, &plane[std::size_t(y) * w], y, 0), 1);
    }
    ASSERT_EQ(TIFFWriteDirectory(t), 1);
  }
  TIFFClose(t);
}

// Rewrites tag `code` of the first IFD of a little-endian file: its code, its count, and/or
// its first value (inline or in the array it points to).
void patch_tag(const std::string& path, std::uint16_t code, std::optional<std::uint64_t> count,
               std::optional<std::uint64_t> value, std::optional<std::uint16_t> new_code = {}) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  ASSERT_TRUE(f);
  auto get = [&](std::uint64_t at, int n) {
    std::uint64_t v = 0;
    f.seekg(std::streamoff(at));
    f.read(reinterpret_cast<char*>(&v), n);
    return v;
  };
  auto put = [&](std::uint64_t at, int n, std::uint64_t v) {
    f.seekp(std::streamoff(at));
    f.write(reinterpret_cast<const char*>(&v), n);
  };
  const bool big = get(2, 2) == 43;
  const std::uint64_t ifd = big ? get(8, 8) : get(4, 4);
  const std::uint64_t n = big ? get(ifd, 8) : get(ifd, 2);
  const int entry = big ? 20 : 12, field = big ? 8 : 4;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint64_t at = ifd + (big ? 8 : 2) + i * std::uint64_t(entry);
    if (get(at, 2) != code) continue;
    int type_size = std::map<std::uint64_t, int>{{3, 2}, {4, 4}, {16, 8}, {2, 1}}.at(get(at + 2, 2));
    const std::uint64_t old_count = get(at + 4, field);
    if (type_size == 2 && old_count == 1 && value && *value > 0xFFFF) {  // SHORT -> LONG
      put(at + 2, 2, 4);
      type_size = 4;
    }
    const std::uint64_t value_at = std::uint64_t(type_size) * old_count <= std::uint64_t(field)
                                       ? at + 4 + std::uint64_t(field)
                                       : get(at + 4 + std::uint64_t(field), field);
    if (value) put(value_at, type_size, *value);
    if (count) put(at + 4, field, *count);
    if (new_code) put(at, 2, *new_code);
    return;
  }
  FAIL() << "tag " << code << " not in " << path;
}

struct Outcome {
  std::string error;  // empty: read
  VolumePtr volume;
  StackInfo info;
  double seconds = 0.0;
  long rss_growth_mb = 0;
};

Outcome read_with_default_limit(const std::string& path) {
  Outcome o;
  const long rss0 = max_rss_kb();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    StackReader r(path);
    o.info = r.info();
    o.volume = r.read_all();
  } catch (const Error& e) {
    o.error = e.what();
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  o.rss_growth_mb = (max_rss_kb() - rss0) / 1024;
  return o;
}

TEST(ZStackBadInput, DeclaredSizesTheFileCannotFillAreRefusedBeforeAllocating) {
  // The default memory limit (most of this machine's memory) applies: what refuses these
  // is the file's own size, within 1 s and 100 MB.
  struct Case {
    std::string name, why;
    std::function<void(const std::string&)> make;
  };
  const std::vector<Case> cases = {
      // A BigTIFF whose tile length says 553,648,160 rows (a 16.5 GiB tile).
      {"huge_tile_length.tif", "tile size 16 x 553648160",
       [](const std::string& p) {
         write_libtiff_stack(p, true, true, COMPRESSION_NONE, 32, 32, 1, 0);
         patch_tag(p, TIFFTAG_TILELENGTH, {}, 553648160);
       }},
      // Deflate data of a 64 x 64 page declaring 65535 x 65535 pixels (8 GiB): deflate
      // decodes at most 1032 bytes per stored byte.
      {"huge_deflate_page.tif", "more than its deflate data in the file decodes to",
       [](const std::string& p) {
         write_libtiff_stack(p, false, false, COMPRESSION_ADOBE_DEFLATE, 64, 64, 1, 64);
         patch_tag(p, TIFFTAG_IMAGEWIDTH, {}, 65535);
         patch_tag(p, TIFFTAG_IMAGELENGTH, {}, 65535);
         patch_tag(p, TIFFTAG_ROWSPERSTRIP, {}, 65535);
       }},
      // An ImageJ stack of 65535 x 65535 uint16 pages over a few bytes each, the byte
      // counts lying.
      {"huge_imagej_pages.tif", "more than its uncompressed data in the file decodes to",
       [](const std::string& p) {
         TiffBuilder b;
         std::vector<BuilderPage> pages(2);
         for (auto& pg : pages) {
           pg.width = 65535;
           pg.height = 65535;
           pg.bits = 16;
           pg.data.assign(16, 0);
           pg.declared_bytes = 0xFFFFFFF0u;
         }
         pages[0].description = "ImageJ=1.53f\nimages=2\nslices=2\n";
         TiffBuilder::save(p, b.build(pages));
       }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = temp_file(c.name).string();
    c.make(path);
    const Outcome o = read_with_default_limit(path);
    EXPECT_EQ(o.volume, nullptr);
    EXPECT_EQ(o.error.rfind(path + ": ", 0), 0u) << o.error;
    EXPECT_NE(o.error.find(c.why), std::string::npos) << o.error;
    EXPECT_LT(o.seconds, 1.0);
    EXPECT_LT(o.rss_growth_mb, 100);
    std::printf("[bad file] %s: refused in %.3f s, peak RSS +%ld MiB: %s\n", c.name.c_str(),
                o.seconds, o.rss_growth_mb, o.error.substr(path.size() + 2).c_str());
  }
}

TEST(ZStackBadInput, StripOffsetsWithTooFewEntriesIsAnErrorNotHeaderBytes) {
  // 4 strips of 2 rows; the StripOffsets array claims 2 entries. libtiff warns "Incorrect
  // count for StripOffsets; tag ignored" and would read offset 0 (the header) as voxels.
  const std::string path = temp_file("short_strip_offsets.tif").string();
  write_libtiff_stack(path, false, false, COMPRESSION_NONE, 16, 8, 2, 2);
  patch_tag(path, TIFFTAG_STRIPOFFSETS, 2, {});
  const Outcome o = read_with_default_limit(path);
  EXPECT_EQ(o.volume, nullptr);
  EXPECT_EQ(o.error.rfind(path + ": page 0: libtiff: ", 0), 0u) << o.error;
  EXPECT_NE(o.error.find("StripOffsets"), std::string::npos) << o.error;
  // The same with the byte counts: libtiff pads the missing one with 0, so the page's
  // strips hold 192 of its 256 bytes, which is refused first.
  write_libtiff_stack(path, false, false, COMPRESSION_NONE, 16, 8, 2, 2);
  patch_tag(path, TIFFTAG_STRIPBYTECOUNTS, 3, {});
  const Outcome c = read_with_default_limit(path);
  EXPECT_EQ(c.volume, nullptr);
  EXPECT_EQ(c.error.rfind(path + ": page 0 declares 16 x 8", 0), 0u) << c.error;
  EXPECT_NE(c.error.find("(at most 192 bytes)"), std::string::npos) << c.error;
  // A single strip without byte counts: libtiff estimates them from the image size, a
  // guess (with several strips it refuses the file itself).
  write_libtiff_stack(path, false, false, COMPRESSION_NONE, 16, 8, 2, 8);
  patch_tag(path, TIFFTAG_STRIPBYTECOUNTS, {}, {}, 65001);  // the tag is gone
  const Outcome m = read_with_default_limit(path);
  EXPECT_EQ(m.volume, nullptr);
  EXPECT_EQ(m.error.rfind(path + ": page 0: libtiff: ", 0), 0u) << m.error;
  EXPECT_NE(m.error.find("StripByteCounts"), std::string::npos) << m.error;
}

TEST(ZStackBadInput, EveryOtherLibtiffWarningIsANote) {
  // An unknown tag, out of order: libtiff warns twice and decodes correctly.
  const std::string path = temp_file("unknown_tag.tif").string();
  write_libtiff_stack(path, false, false, COMPRESSION_NONE, 16, 8, 2, 8, "a description");
  patch_tag(path, TIFFTAG_IMAGEDESCRIPTION, {}, {}, 65000);
  ::testing::internal::CaptureStderr();
  const Outcome o = read_with_default_limit(path);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  ASSERT_NE(o.volume, nullptr) << o.error;
  EXPECT_EQ(o.volume->value(3, 2, 1), 3 + 20 + 1000);
  int warnings = 0;
  for (const auto& n : o.info.notes) warnings += n.rfind("libtiff warning: ", 0) == 0;
  EXPECT_GE(warnings, 1);
  bool unknown = false;
  for (const auto& n : o.info.notes) unknown = unknown || n.find("65000") != std::string::npos;
  EXPECT_TRUE(unknown);
}

TEST(ZStackBadInput, ImageJsOwnTagsAreNoWarning) {
  // IJMetadata (50839), as ImageJ writes beside its description: a known tag, so no
  // "unknown field" note (the patch leaves the tags out of order, which still warns).
  const std::string path = temp_file("ij_metadata_tag.tif").string();
  write_libtiff_stack(path, false, false, COMPRESSION_NONE, 16, 8, 2, 8, "overlay bytes");
  patch_tag(path, TIFFTAG_IMAGEDESCRIPTION, {}, {}, 50839);
  const Outcome o = read_with_default_limit(path);
  ASSERT_NE(o.volume, nullptr) << o.error;
  EXPECT_EQ(o.volume->value(3, 2, 1), 3 + 20 + 1000);
  bool order_warning = false;
  for (const auto& n : o.info.notes) {
    EXPECT_EQ(n.find("50839"), std::string::npos) << n;
    EXPECT_EQ(n.find("nknown field"), std::string::npos) << n;
    order_warning = order_warning || n.find("not sorted") != std::string::npos;
  }
  EXPECT_TRUE(order_warning);  // the other warnings still arrive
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
  // Refused when probing: the file holds 100 of the 1024 bytes the page declares.
  EXPECT_EQ(msg.rfind(path.string() + ": page 0 declares 32 x 32", 0), 0u) << msg;
  EXPECT_NE(msg.find("at most 100 bytes"), std::string::npos) << msg;
}

}  // namespace
}  // namespace lfc::io
