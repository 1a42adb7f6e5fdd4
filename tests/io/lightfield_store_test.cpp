#include "vtklfc/io/lightfield_store.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/depth_render.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

class LightFieldStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("lfc_store_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string path(const std::string& name) const { return (root_ / name).string(); }
  fs::path root_;
};

LightField make_lf(Parameterization kind) {
  LightFieldSpec spec;
  spec.parameterization = kind;
  spec.camera_count = kind == Parameterization::Spherical ? 12 : 9;
  spec.texel_size = 1.5;
  spec.page_size = 8;
  VolumeGrid g;
  g.nx = g.ny = 33;
  g.nz = 17;
  g.spacing = {1.0, 1.0, 2.0};
  return build_light_field(g, spec);
}

/// A page store with stored, EMPTY and missing pages, and a fallback with random images
/// (one camera left unfilled).
void fill(const LightField& lf, PageStore& pages, FallbackLightField& fb, std::uint32_t seed) {
  std::mt19937 rng(seed);
  pages = PageStore(lf.layout());
  fb = FallbackLightField(lf);
  std::vector<std::uint8_t> page(pages.page_bytes());
  for (PageIndex p = 0; p < lf.layout().page_count(); ++p) {
    const int kind = int(rng() % 4);
    if (kind == 0) continue;  // missing
    if (kind == 1) {
      pages.put_empty(p);
      continue;
    }
    for (std::uint8_t& b : page) b = std::uint8_t(rng());
    pages.put(p, page.data());
  }
  for (std::uint32_t k = 0; k + 1 < lf.image_count(); ++k) {
    const FallbackImageInfo& im = fb.info(k);
    ImageRGBA8 img(int(im.width), int(im.height));
    for (std::uint8_t& b : img.pixels) b = std::uint8_t(rng());
    fb.set_image(k, img);
  }
}

void expect_same(const LightField& a, const PageStore& pa, const FallbackLightField& fa,
                 const StoredLightField& b) {
  const LightField& lb = b.light_field;
  EXPECT_EQ(lb.parameterization(), a.parameterization());
  ASSERT_EQ(lb.camera_count(), a.camera_count());
  ASSERT_EQ(lb.slab_count(), a.slab_count());
  ASSERT_EQ(lb.image_count(), a.image_count());
  for (std::uint32_t k = 0; k < a.image_count(); ++k)
    EXPECT_EQ(std::memcmp(&lb.camera(k), &a.camera(k), sizeof(LFCamera)), 0) << "camera " << k;
  EXPECT_EQ(lb.texel_size(), a.texel_size());
  EXPECT_EQ(lb.page_size(), a.page_size());
  EXPECT_EQ(lb.fallback_factor(), a.fallback_factor());
  EXPECT_EQ(lb.bounds().lo, a.bounds().lo);
  EXPECT_EQ(lb.bounds().hi, a.bounds().hi);
  EXPECT_EQ(lb.covering_radius_bound(), a.covering_radius_bound());
  EXPECT_EQ(lb.mean_spacing(), a.mean_spacing());
  EXPECT_EQ(std::memcmp(&lb.surface(), &a.surface(), sizeof(SurfaceU)), 0);
  ASSERT_EQ(lb.layout().page_count(), a.layout().page_count());
  EXPECT_EQ(b.pages.stored_count(), pa.stored_count());
  EXPECT_EQ(b.pages.empty_count(), pa.empty_count());
  for (PageIndex p = 0; p < a.layout().page_count(); ++p) {
    ASSERT_EQ(b.pages.state(p), pa.state(p)) << "page " << p;
    if (pa.state(p) == PageState::Stored) {
      EXPECT_EQ(std::memcmp(b.pages.texels(p), pa.texels(p), pa.page_bytes()), 0) << "page " << p;
    }
  }
  EXPECT_EQ(b.fallback.data(), fa.data());
  for (std::uint32_t k = 0; k < a.image_count(); ++k)
    EXPECT_EQ(b.fallback.filled(k), fa.filled(k));
}

TEST_F(LightFieldStoreTest, RoundTripsBothParameterizations) {
  for (const Parameterization kind : {Parameterization::Spherical, Parameterization::TwoPlane}) {
    const LightField lf = make_lf(kind);
    PageStore pages;
    FallbackLightField fb;
    fill(lf, pages, fb, 5);
    ASSERT_GT(pages.stored_count(), 0u);
    ASSERT_GT(pages.empty_count(), 0u);
    ASSERT_GT(pages.missing_count(), 0u);
    const LightFieldMetadata meta{"percentile-1-99 grey", "0123abcd"};
    const std::string dir = path(std::string("store-") + to_string(kind));
    write_light_field_store(dir, lf, pages, fb, meta);
    EXPECT_TRUE(fs::exists(dir + "/manifest.json"));
    const StoredLightField back = read_light_field_store(dir);
    expect_same(lf, pages, fb, back);
    EXPECT_EQ(back.metadata.transfer_function_id, meta.transfer_function_id);
    EXPECT_EQ(back.metadata.transfer_function_hash, meta.transfer_function_hash);
    // The pages file holds only non-empty pages.
    const std::uintmax_t size = fs::file_size(dir + "/pages.bin");
    EXPECT_LT(size, std::uintmax_t(pages.stored_count() + 1) * pages.page_bytes() +
                        lf.layout().page_count() * 4u + 4096u);
  }
}

/// Depth layers of random depths in front of each camera (all cameras, or all but one).
DepthField random_depth(const LightField& lf, std::uint32_t factor, bool complete,
                        std::uint32_t seed, std::uint32_t planes = 1) {
  std::mt19937 rng(seed);
  DepthField d(lf, factor, planes);
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    if (!complete && k == 3) continue;
    std::vector<float> z(std::size_t(planes) * d.width(k) * d.height(k));
    for (float& v : z) v = 40.f + float(rng() % 1000) * 0.03f;
    d.set_image(k, z.data());
  }
  return d;
}

// A light field of depth slabs: its cameras once, the slab count, every slab image's pages,
// fallback and depth layer.
TEST_F(LightFieldStoreTest, RoundTripsDepthSlabs) {
  LightField lf = make_lf(Parameterization::Spherical).with_slabs(3);
  PageStore pages;
  FallbackLightField fb;
  fill(lf, pages, fb, 9);
  fb.set_depth(random_depth(lf, 2, true, 6));
  lfc::set_depth_ranges(fb.depth(), lf);  // as the reader sets them from the layers
  const std::string dir = path("slabs");
  write_light_field_store(dir, lf, pages, fb, {"t", "h"});
  const StoredLightField back = read_light_field_store(dir);
  EXPECT_EQ(back.light_field.slab_count(), 3u);
  expect_same(lf, pages, fb, back);
  EXPECT_EQ(back.fallback.depth().texels(), fb.depth().texels());
  // Out of range in the manifest: refused, naming it.
  std::ifstream in(dir + "/manifest.json");
  std::string m((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::size_t at = m.find("\"depth_slabs\": 3");
  ASSERT_NE(at, std::string::npos) << m.substr(0, 400);
  m.replace(at, 16, "\"depth_slabs\": 9");
  std::ofstream(dir + "/manifest.json", std::ios::trunc) << m;
  try {
    read_light_field_store(dir);
    ADD_FAILURE() << "a store of 9 depth slabs was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth_slabs 9"), std::string::npos) << e.what();
  }
}

TEST_F(LightFieldStoreTest, RoundTripsTheQuartilePlanes) {
  const LightField lf = make_lf(Parameterization::Spherical);
  PageStore pages;
  FallbackLightField fb;
  fill(lf, pages, fb, 8);
  fb.set_depth(random_depth(lf, 2, true, 5, DepthField::kPlanesWithQuartiles));
  const std::string dir = path("with-quartiles");
  write_light_field_store(dir, lf, pages, fb, {"t", "h"});
  const StoredLightField back = read_light_field_store(dir);
  const DepthField& b = back.fallback.depth();
  EXPECT_EQ(b.planes(), DepthField::kPlanesWithQuartiles);
  EXPECT_EQ(b.texels(), fb.depth().texels());
  // One plane: the file as before (its header's spare word 0).
  fb.set_depth(random_depth(lf, 2, true, 5));
  write_light_field_store(path("one-plane"), lf, pages, fb, {"t", "h"});
  EXPECT_EQ(read_light_field_store(path("one-plane")).fallback.depth().planes(), 1u);
  std::ifstream f(path("one-plane") + "/depth.bin", std::ios::binary);
  char header[32];
  f.read(header, 32);
  std::uint32_t spare = 1;
  std::memcpy(&spare, header + 20, 4);
  EXPECT_EQ(spare, 0u);
}

TEST_F(LightFieldStoreTest, RoundTripsDepthLayersAndRefusesCorruptOnes) {
  const LightField lf = make_lf(Parameterization::Spherical);
  PageStore pages;
  FallbackLightField fb;
  fill(lf, pages, fb, 8);
  fb.set_depth(random_depth(lf, 2, true, 9));
  const std::string dir = path("with-depth");
  write_light_field_store(dir, lf, pages, fb, {"t", "h"});
  ASSERT_TRUE(fs::exists(dir + "/depth.bin"));
  const StoredLightField back = read_light_field_store(dir);
  const DepthField& a = fb.depth();
  const DepthField& b = back.fallback.depth();
  ASSERT_EQ(b.camera_count(), a.camera_count());
  EXPECT_EQ(b.factor(), 2u);
  EXPECT_TRUE(b.complete());
  EXPECT_EQ(b.texels(), a.texels());
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    EXPECT_EQ(b.image(k).z0, a.image(k).z0);
    EXPECT_EQ(b.image(k).zscale, a.image(k).zscale);
    float n0, f0;
    a.range(k, n0, f0);
    EXPECT_TRUE(back.light_field.camera(k).has_depth());
    EXPECT_EQ(back.light_field.camera(k).depth_near, n0);
    EXPECT_EQ(back.light_field.camera(k).depth_far, f0);
  }
  // A partial set is not stored (it is rendered again where it is used).
  FallbackLightField partial = fb;
  partial.set_depth(random_depth(lf, 2, false, 9));
  write_light_field_store(path("partial"), lf, pages, partial, {"t", "h"});
  EXPECT_FALSE(fs::exists(path("partial") + "/depth.bin"));
  EXPECT_TRUE(read_light_field_store(path("partial")).fallback.depth().empty());
  // A flipped texel byte and a truncated file name the file.
  const std::string depth = dir + "/depth.bin";
  {
    std::fstream f(depth, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-3, std::ios::end);
    char c;
    f.read(&c, 1);
    c = char(c ^ 0x5a);
    f.seekp(-3, std::ios::end);
    f.write(&c, 1);
  }
  try {
    read_light_field_store(dir);
    FAIL() << "corrupt depth layer accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth.bin"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  fs::resize_file(depth, fs::file_size(depth) - 10);
  try {
    read_light_field_store(dir);
    FAIL() << "truncated depth layer accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("depth.bin"), std::string::npos) << e.what();
  }
}

TEST_F(LightFieldStoreTest, ReplacesAnExistingStoreAtomically) {
  const LightField lf = make_lf(Parameterization::Spherical);
  PageStore a, b;
  FallbackLightField fa, fb;
  fill(lf, a, fa, 1);
  fill(lf, b, fb, 2);
  const std::string dir = path("store");
  write_light_field_store(dir, lf, a, fa, {"tf", "1"});
  write_light_field_store(dir, lf, b, fb, {"tf", "2"});
  const StoredLightField back = read_light_field_store(dir);
  expect_same(lf, b, fb, back);
  EXPECT_EQ(back.metadata.transfer_function_hash, "2");
  // No temporary folders are left behind.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(root_)) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "store");
  }
  EXPECT_EQ(entries, 1);
  EXPECT_THROW(write_light_field_store(dir, lf, a, fa, {"tf", "1"}, false), Error);
  // A folder that is not a store is never replaced.
  fs::create_directories(path("other"));
  std::ofstream(path("other") + "/data.txt") << "keep me";
  EXPECT_THROW(write_light_field_store(path("other"), lf, a, fa, {"tf", "1"}), Error);
  EXPECT_TRUE(fs::exists(path("other") + "/data.txt"));
}

/// The error message of reading `dir`, or "" when it reads.
std::string read_error(const std::string& dir, const LightFieldExpectation& e = {}) {
  try {
    read_light_field_store(dir, e);
  } catch (const Error& err) {
    return err.what();
  }
  return "";
}

void flip_byte(const std::string& file, std::uintmax_t offset) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(std::streamoff(offset));
  char c = 0;
  f.read(&c, 1);
  c = char(c ^ 0x5a);
  f.seekp(std::streamoff(offset));
  f.write(&c, 1);
}

TEST_F(LightFieldStoreTest, CorruptTruncatedAndMismatchedStoresGiveClearErrors) {
  const LightField lf = make_lf(Parameterization::Spherical);
  PageStore pages;
  FallbackLightField fb;
  fill(lf, pages, fb, 3);
  const std::string good = path("good");
  write_light_field_store(good, lf, pages, fb, {"tf", "feed"});
  ASSERT_EQ(read_error(good), "");
  auto fresh = [&](const std::string& name) {
    const std::string d = path(name);
    fs::copy(good, d, fs::copy_options::recursive);
    return d;
  };
  auto expect_error = [&](const std::string& dir, const std::string& needle,
                          const LightFieldExpectation& e = {}) {
    const std::string msg = read_error(dir, e);
    std::printf("  %s\n", msg.c_str());
    EXPECT_NE(msg.find(needle), std::string::npos)
        << "message: '" << msg << "', wanted '" << needle << "'";
  };

  // A flipped bit in the last page's texels.
  std::string d = fresh("page-bit");
  flip_byte(d + "/pages.bin", fs::file_size(d + "/pages.bin") - 5);
  expect_error(d, "checksum mismatch in page");
  // ... in the page index.
  d = fresh("index-bit");
  flip_byte(d + "/pages.bin", 41);
  expect_error(d, "pages.bin");
  // ... in a fallback image.
  d = fresh("fallback-bit");
  flip_byte(d + "/fallback.bin", fs::file_size(d + "/fallback.bin") - 1);
  expect_error(d, "fallback image of camera");
  // Truncated files.
  d = fresh("truncated");
  fs::resize_file(d + "/pages.bin", fs::file_size(d + "/pages.bin") - 100);
  expect_error(d, "truncated");
  d = fresh("truncated-fallback");
  fs::resize_file(d + "/fallback.bin", 10);
  expect_error(d, "fallback.bin");
  // Missing files.
  d = fresh("no-fallback");
  fs::remove(d + "/fallback.bin");
  expect_error(d, "fallback.bin: cannot open");
  expect_error(path("nowhere"), "not a folder");
  // Broken manifests.
  d = fresh("bad-json");
  std::ofstream(d + "/manifest.json") << "{ \"format\": ";
  expect_error(d, "not valid JSON");
  auto edit_manifest = [&](const std::string& name, const std::string& from,
                           const std::string& to) {
    const std::string dir = fresh(name);
    std::ifstream in(dir + "/manifest.json");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    std::ofstream(dir + "/manifest.json") << text;
    return dir;
  };
  expect_error(edit_manifest("version", "\"format_version\": 1", "\"format_version\": 7"),
               "format version 7");
  expect_error(edit_manifest("camera-count", "\"camera_count\": 12", "\"camera_count\": 11"),
               "camera_count");
  expect_error(edit_manifest("page-size", "\"page_size\": 8", "\"page_size\": 16"), "pages");
  expect_error(edit_manifest("width", "\"width\": ", "\"width\": 1"), "pages");
  expect_error(edit_manifest("escape", "\"file\": \"pages.bin\"", "\"file\": \"../pages.bin\""),
               "page file must be");
  expect_error(edit_manifest("kind", "\"spherical\"", "\"cylinder\""), "cylinder");
  expect_error(edit_manifest("not-number", "\"texel_size\": ", "\"texel_size\": \"x\", \"_\": "),
               "texel_size");
  // Built for another volume or transfer function.
  LightFieldExpectation other_tf;
  other_tf.transfer_function_hash = "beef";
  expect_error(good, "transfer function", other_tf);
  LightFieldExpectation other_box;
  other_box.volume_bounds = Box{{0, 0, 0}, {32, 32, 33}};
  expect_error(good, "volume bounds", other_box);
  LightFieldExpectation other_kind;
  other_kind.parameterization = Parameterization::TwoPlane;
  expect_error(good, "expected two-plane", other_kind);
  LightFieldExpectation right;
  right.transfer_function_hash = "feed";
  right.volume_bounds = lf.bounds();
  right.parameterization = Parameterization::Spherical;
  EXPECT_EQ(read_error(good, right), "");
}

}  // namespace
}  // namespace lfc::io
