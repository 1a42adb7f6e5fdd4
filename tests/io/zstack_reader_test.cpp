// The z-stack reader against an independent reading (tifffile, through
// datasets-scripts/make_zstack_fixture.py) of every stack and format file in the shared
// data, plus layouts the test builds itself: ImageJ hyperstacks and ImageJ's contiguous
// ">4 GB" layout, OME plane maps, reduced loads, selection, progress and cancellation,
// truncated files and the memory limit. The fixture is regenerated with
// `/usr/bin/python3 datasets-scripts/make_zstack_fixture.py` (datasets-scripts/README.md).
#include "vtklfc/io/zstack_reader.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/io/scratch_dir.h"
#include "tests/io/tiff_builder.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_writer.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;
using testing::BuilderPage;
using testing::TiffBuilder;

const std::string kData = LFC_SHARED_DATA_DIR;

std::uint64_t fnv1a(const void* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

nlohmann::json load_fixture() {
  std::ifstream in(std::string(LFC_SOURCE_DIR) + "/tests/io/fixtures/zstack_reference.json");
  if (!in) return nlohmann::json::object();
  return nlohmann::json::parse(in);
}

const nlohmann::json& fixture() {
  static const nlohmann::json doc = load_fixture();
  return doc;
}

fs::path temp_dir() {
  const fs::path d = testing::scratch_dir("lfc_zstack_reader");
  fs::create_directories(d);
  return d;
}

// ---------------------------------------------------------------------------------------
// Every shared stack and format file against the tifffile fixture.

std::vector<std::string> fixture_paths() {
  std::vector<std::string> out;
  if (fixture().contains("files"))
    for (const auto& e : fixture()["files"]) out.push_back(e["path"].get<std::string>());
  if (out.empty()) out.push_back("(fixture missing)");
  return out;
}

const nlohmann::json& entry_for(const std::string& rel) {
  for (const auto& e : fixture()["files"])
    if (e["path"] == rel) return e;
  static const nlohmann::json none;
  return none;
}

class SharedStack : public ::testing::TestWithParam<std::string> {};

TEST_P(SharedStack, MatchesIndependentReading) {
  if (kData.empty() || !fs::exists(kData + "/README.md"))
    GTEST_SKIP() << "shared test data not found";
  ASSERT_TRUE(fixture().contains("files")) << "tests/io/fixtures/zstack_reference.json missing";
  const nlohmann::json& e = entry_for(GetParam());
  const std::string path = kData + "/" + GetParam();
  const StackInfo info = probe_stack(path);
  const auto shape = e["shape_zyx"];
  EXPECT_EQ(info.nz, shape[0].get<std::int64_t>());
  EXPECT_EQ(info.ny, shape[1].get<std::int64_t>());
  EXPECT_EQ(info.nx, shape[2].get<std::int64_t>());
  EXPECT_EQ(std::string(to_string(info.type)), e["dtype"].get<std::string>());
  EXPECT_EQ(info.channels, e["channels"].get<std::int64_t>());
  EXPECT_EQ(info.frames, e["frames"].get<std::int64_t>());
  EXPECT_EQ(info.samples_per_pixel, e["samples_per_pixel"].get<std::int64_t>());
  EXPECT_EQ(info.bits_per_sample, e["bits_per_sample"].get<int>());
  const std::string flavour = e["flavour"];
  EXPECT_EQ(info.flavour, flavour == "OME"      ? Flavour::OME
                          : flavour == "ImageJ" ? Flavour::ImageJ
                                                : Flavour::Plain);
  EXPECT_EQ(info.bigtiff, e["bigtiff"].get<bool>());
  EXPECT_EQ(info.big_endian, e["big_endian"].get<bool>());
  EXPECT_EQ(info.tiled, e["tiled"].get<bool>());
  EXPECT_EQ(info.compression, e["compression"].get<std::string>());
  EXPECT_EQ(info.unit, e["unit"].get<std::string>());
  for (int a = 0; a < 3; ++a) {
    const double want = e["spacing"][a].get<double>();
    // Resolution tags are read as float by libtiff: 1e-6 relative.
    EXPECT_NEAR(info.spacing[a], want, 1e-6 * want) << "axis " << a;
  }
  if (info.is_folder) {
    ASSERT_EQ(info.files.size(), e["files"].size());
    for (std::size_t i = 0; i < info.files.size(); ++i)
      EXPECT_EQ(fs::path(info.files[i]).filename().string(), e["files"][i].get<std::string>());
  }

  const VolumePtr v = read_stack(path);
  EXPECT_EQ(v->grid().nx, info.nx);
  EXPECT_EQ(v->grid().spacing, info.spacing);
  EXPECT_EQ(v->grid().unit, info.unit);
  for (const auto& pv : e["values"]) {
    const std::int64_t z = pv[0], y = pv[1], x = pv[2];
    EXPECT_EQ(v->value(x, y, z), pv[3].get<double>())
        << "voxel (" << x << "," << y << "," << z << ")";
  }
  EXPECT_EQ(hex(fnv1a(v->data(), v->bytes())), e["fnv1a"].get<std::string>());
  EXPECT_EQ(v->value_range().min, e["min"].get<double>());
  EXPECT_EQ(v->value_range().max, e["max"].get<double>());

  // Selection options, where the file has something to select.
  if (e.contains("sample1_fnv1a")) {
    ReadOptions o;
    o.sample = 1;
    const VolumePtr s = read_stack(path, o);
    EXPECT_EQ(hex(fnv1a(s->data(), s->bytes())), e["sample1_fnv1a"].get<std::string>());
  }
  if (e.contains("luminance_fnv1a")) {
    ReadOptions o;
    o.sample_choice = SampleChoice::Luminance;
    const VolumePtr s = read_stack(path, o);
    EXPECT_EQ(hex(fnv1a(s->data(), s->bytes())), e["luminance_fnv1a"].get<std::string>());
  }
  if (e.contains("time_last_fnv1a")) {
    ReadOptions o;
    o.time = info.frames - 1;
    const VolumePtr s = read_stack(path, o);
    EXPECT_EQ(hex(fnv1a(s->data(), s->bytes())), e["time_last_fnv1a"].get<std::string>());
  }
}

std::string param_name(const ::testing::TestParamInfo<std::string>& p) {
  std::string n = p.param;
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Fixture, SharedStack, ::testing::ValuesIn(fixture_paths()), param_name);

TEST(ZStackReader, FixtureCoversEveryStackAndFormatFile) {
  if (kData.empty() || !fs::exists(kData + "/README.md"))
    GTEST_SKIP() << "shared test data not found";
  std::set<std::string> listed;
  for (const auto& e : fixture()["files"]) listed.insert(e["path"].get<std::string>());
  for (const char* sub : {"stacks", "formats"}) {
    for (auto it = fs::recursive_directory_iterator(kData + "/" + sub);
         it != fs::recursive_directory_iterator(); ++it) {
      const std::string rel = fs::relative(it->path(), kData).string();
      if (it->is_directory() && it->path().filename() == "c_elegans_em_slices") {
        EXPECT_TRUE(listed.count(rel)) << rel;
        it.disable_recursion_pending();
        continue;
      }
      const std::string ext = it->path().extension().string();
      if (it->is_regular_file() && (ext == ".tif" || ext == ".tiff")) {
        EXPECT_TRUE(listed.count(rel)) << rel;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Layouts built here.

// Page k of n: every voxel = base + k (uint16), so the plane order is visible.
std::vector<std::uint8_t> plane16(const TiffBuilder& b, std::uint32_t w, std::uint32_t h,
                                  std::uint16_t v) {
  std::vector<std::uint8_t> host(std::size_t(w) * h * 2);
  for (std::size_t i = 0; i < host.size() / 2; ++i) {
    const std::uint16_t x = std::uint16_t(v + (i % 7));  // some variation inside the plane
    std::memcpy(&host[2 * i], &x, 2);
  }
  return b.stored(host, 16);
}

// A z-stack whose planes the metadata calls channels opens as one flat slice: the reader
// says so (lfcvr info and every command that loads a stack print the notes).
TEST(ZStackReader, OneSliceWithManyChannelsIsNoted) {
  TiffBuilder b(false);
  std::vector<BuilderPage> pages;
  for (int i = 0; i < 6; ++i) {
    BuilderPage p;
    p.width = 5;
    p.height = 4;
    p.bits = 16;
    p.data = plane16(b, 5, 4, std::uint16_t(100 * i));
    if (i == 0)
      p.description = "ImageJ=1.53f\nimages=6\nchannels=6\nslices=1\nframes=1\nhyperstack=true\n";
    pages.push_back(p);
  }
  const fs::path path = temp_dir() / "flat_channels.tif";
  TiffBuilder::save(path.string(), b.build(pages));
  const StackInfo info = probe_stack(path.string());
  ASSERT_EQ(info.nz, 1);
  ASSERT_EQ(info.channels, 6);
  bool noted = false;
  for (const std::string& n : info.notes)
    noted = noted || n.find("one z-slice with 6 channel(s)") != std::string::npos;
  EXPECT_TRUE(noted);
  // A real stack of one channel: no such note.
  const fs::path stack = temp_dir() / "plain_stack.tif";
  std::vector<BuilderPage> planes(pages.begin(), pages.begin() + 3);
  planes[0].description.clear();
  TiffBuilder::save(stack.string(), b.build(planes));
  for (const std::string& n : probe_stack(stack.string()).notes)
    EXPECT_EQ(n.find("one z-slice"), std::string::npos) << n;
}

TEST(ZStackReader, ImageJHyperstackOrderIsChannelThenSliceThenFrame) {
  for (bool be : {false, true}) {
    TiffBuilder b(be);
    const int C = 2, Z = 3, T = 2;
    std::vector<BuilderPage> pages;
    for (int i = 0; i < C * Z * T; ++i) {
      BuilderPage p;
      p.width = 5;
      p.height = 4;
      p.bits = 16;
      p.data = plane16(b, 5, 4, std::uint16_t(100 * i));
      if (i == 0) {
        p.description =
            "ImageJ=1.53f\nimages=12\nchannels=2\nslices=3\nframes=2\nhyperstack=true\n"
            "mode=composite\nunit=\\u00B5m\nspacing=0.75\nloop=false\n";
        p.x_resolution = 4.0;  // 0.25 micron pixels
      }
      pages.push_back(p);
    }
    const fs::path path = temp_dir() / (be ? "hyper_be.tif" : "hyper_le.tif");
    TiffBuilder::save(path.string(), b.build(pages));
    const StackInfo info = probe_stack(path.string());
    EXPECT_EQ(info.flavour, Flavour::ImageJ);
    EXPECT_EQ(info.big_endian, be);
    EXPECT_EQ(info.channels, 2);
    EXPECT_EQ(info.frames, 2);
    EXPECT_EQ(info.nz, 3);
    EXPECT_EQ(info.unit, "micron");
    EXPECT_NEAR(info.spacing.x, 0.25, 1e-7);
    EXPECT_DOUBLE_EQ(info.spacing.z, 0.75);
    for (int c = 0; c < C; ++c)
      for (int t = 0; t < T; ++t) {
        ReadOptions o;
        o.channel = c;
        o.time = t;
        const VolumePtr v = read_stack(path.string(), o);
        for (int z = 0; z < Z; ++z)
          EXPECT_EQ(v->value(0, 0, z), 100.0 * (c + C * (z + Z * t))) << c << z << t;
      }
    ReadOptions bad;
    bad.channel = 2;
    try {
      probe_stack(path.string(), bad);
      ADD_FAILURE() << "channel 2 accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("channel 2 does not exist"), std::string::npos)
          << e.what();
    }
  }
}

TEST(ZStackReader, ImageJCountsThatDisagreeFallBackToPages) {
  TiffBuilder b;
  std::vector<BuilderPage> pages(2);
  for (int i = 0; i < 2; ++i) {
    pages[std::size_t(i)].width = 3;
    pages[std::size_t(i)].height = 2;
    pages[std::size_t(i)].data.assign(6, std::uint8_t(10 * i));
  }
  // Products of these counts overflow 64 bits.
  pages[0].description = "ImageJ=1.53f\nimages=2\nchannels=1099511627776\nframes=1099511627776\n";
  const fs::path path = temp_dir() / "absurd_counts.tif";
  TiffBuilder::save(path.string(), b.build(pages));
  const StackInfo info = probe_stack(path.string());
  EXPECT_EQ(info.nz, 2);
  EXPECT_EQ(info.channels, 1);
  EXPECT_EQ(info.frames, 1);
  ASSERT_FALSE(info.notes.empty());
  EXPECT_NE(info.notes[0].find("differ from images=2"), std::string::npos) << info.notes[0];
  EXPECT_EQ(read_stack(path.string())->value(0, 0, 1), 10.0);
}

TEST(ZStackReader, ImageJContiguousPlanesAfterOneIfd) {
  // ImageJ's layout for files over 4 GB, in miniature: images=6 but one IFD.
  for (bool be : {false, true}) {
    TiffBuilder b(be);
    BuilderPage p;
    p.width = 9;
    p.height = 7;
    p.bits = 16;
    p.description = "ImageJ=1.53f\nimages=6\nslices=6\nunit=micron\nspacing=2.0\n";
    p.data = plane16(b, 9, 7, 0);
    std::vector<std::uint8_t> rest;
    for (int k = 1; k < 6; ++k) {
      auto d = plane16(b, 9, 7, std::uint16_t(1000 * k));
      rest.insert(rest.end(), d.begin(), d.end());
    }
    const auto bytes = b.build({p}, rest);
    const fs::path path = temp_dir() / "contiguous.tif";
    TiffBuilder::save(path.string(), bytes);
    const StackInfo info = probe_stack(path.string());
    EXPECT_TRUE(info.imagej_contiguous);
    EXPECT_EQ(info.pages, 1);
    EXPECT_EQ(info.nz, 6);
    const VolumePtr v = read_stack(path.string());
    for (int z = 0; z < 6; ++z) {
      EXPECT_EQ(v->value(0, 0, z), 1000.0 * z);
      EXPECT_EQ(v->value(3, 2, z), 1000.0 * z + double((2 * 9 + 3) % 7));
    }
    // The same file cut inside the last plane: a clear "truncated" error before reading.
    TiffBuilder::save(path.string(), std::vector<std::uint8_t>(bytes.begin(), bytes.end() - 10));
    try {
      read_stack(path.string());
      ADD_FAILURE() << "truncated contiguous file accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string() + ": file is truncated"),
                std::string::npos)
          << e.what();
    }
  }
}

std::string ome_xml(const std::string& order, int z, int c, int t, const std::string& tiffdata,
                    const std::string& extra_attrs = "") {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?><!-- comment <Pixels SizeX=\"1\"> -->"
         "<ome:OME xmlns:ome=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\">"
         "<ome:Image ID=\"Image:0\"><ome:Pixels DimensionOrder=\"" +
         order + "\" ID=\"Pixels:0\" SizeX=\"5\" SizeY=\"4\" SizeZ=\"" + std::to_string(z) +
         "\" SizeC=\"" + std::to_string(c) + "\" SizeT=\"" + std::to_string(t) +
         "\" Type=\"uint16\" PhysicalSizeX=\"250\" PhysicalSizeXUnit=\"nm\" PhysicalSizeY=\"0.25\" "
         "PhysicalSizeZ=\"0.001\" PhysicalSizeZUnit=\"mm\"" +
         extra_attrs +
         ">"
         "<ome:Channel ID=\"Channel:0:0\" SamplesPerPixel=\"1\"/>" +
         tiffdata + "</ome:Pixels></ome:Image></ome:OME>";
}

fs::path write_ome(const std::string& name, const std::string& xml, int pages) {
  TiffBuilder b;
  std::vector<BuilderPage> ps;
  for (int i = 0; i < pages; ++i) {
    BuilderPage p;
    p.width = 5;
    p.height = 4;
    p.bits = 16;
    p.data = plane16(b, 5, 4, std::uint16_t(100 * i));
    if (i == 0) p.description = xml;
    ps.push_back(p);
  }
  const fs::path path = temp_dir() / name;
  TiffBuilder::save(path.string(), b.build(ps));
  return path;
}

TEST(ZStackReader, OmePlanesFollowDimensionOrderAndUnitsConvertToMicron) {
  // No TiffData: IFD = plane index in DimensionOrder XYCZT (c fastest, then z, then t).
  const fs::path p1 = write_ome("order.ome.tif", ome_xml("XYCZT", 3, 2, 2, ""), 12);
  const StackInfo info = probe_stack(p1.string());
  EXPECT_EQ(info.flavour, Flavour::OME);
  EXPECT_EQ(info.channels, 2);
  EXPECT_EQ(info.frames, 2);
  EXPECT_EQ(info.nz, 3);
  EXPECT_EQ(info.unit, "micron");
  EXPECT_NEAR(info.spacing.x, 0.25, 1e-12);
  EXPECT_NEAR(info.spacing.y, 0.25, 1e-12);
  EXPECT_NEAR(info.spacing.z, 1.0, 1e-12);
  ReadOptions o;
  o.channel = 1;
  o.time = 1;
  const VolumePtr v = read_stack(p1.string(), o);
  for (int z = 0; z < 3; ++z) EXPECT_EQ(v->value(0, 0, z), 100.0 * (1 + 2 * (z + 3 * 1)));

  // TiffData with IFD/PlaneCount: planes stored in reverse z order for c0/t0.
  std::string td;
  for (int z = 0; z < 3; ++z)
    td += "<ome:TiffData IFD=\"" + std::to_string(2 - z) + "\" FirstZ=\"" + std::to_string(z) +
          "\" PlaneCount=\"1\"><ome:UUID "
          "FileName=\"mapped.ome.tif\">urn:uuid:x</ome:UUID></ome:TiffData>";
  const fs::path p2 = write_ome("mapped.ome.tif", ome_xml("XYZCT", 3, 1, 1, td), 3);
  const VolumePtr w = read_stack(p2.string());
  for (int z = 0; z < 3; ++z) EXPECT_EQ(w->value(0, 0, z), 100.0 * (2 - z));

  // A plane in another file is refused with the file's name, not silently read.
  std::string other =
      "<ome:TiffData IFD=\"0\" PlaneCount=\"3\"><ome:UUID "
      "FileName=\"other.ome.tif\">u</ome:UUID></ome:TiffData>";
  const fs::path p3 = write_ome("multi.ome.tif", ome_xml("XYZCT", 3, 1, 1, other), 3);
  try {
    read_stack(p3.string());
    ADD_FAILURE() << "multi-file OME accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("other.ome.tif"), std::string::npos) << e.what();
  }
  // More planes declared than pages.
  const fs::path p4 = write_ome("short.ome.tif", ome_xml("XYZCT", 5, 1, 1, ""), 3);
  EXPECT_THROW(read_stack(p4.string()), Error);
}

Volume ramp_volume(std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  VolumeGrid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.spacing = {0.5, 0.5, 2.0};
  g.unit = "micron";
  Volume v(g, VoxelType::UInt16);
  auto* d = static_cast<std::uint16_t*>(v.data());
  for (std::int64_t z = 0; z < nz; ++z)
    for (std::int64_t y = 0; y < ny; ++y)
      for (std::int64_t x = 0; x < nx; ++x)
        d[(z * ny + y) * nx + x] = std::uint16_t(x * 3 + y * 50 + z * 1000 + (x * y) % 5);
  return v;
}

TEST(ZStackReader, ReducedLoadSubsamplesOrAveragesBlocks) {
  const Volume full = ramp_volume(11, 7, 5);
  const fs::path path = temp_dir() / "ramp.tif";
  write_stack(path.string(), full);
  ReadOptions sub;
  sub.step_xy = 3;
  sub.step_z = 2;
  const VolumePtr s = read_stack(path.string(), sub);
  ASSERT_EQ(s->grid().nx, 4);
  ASSERT_EQ(s->grid().ny, 3);
  ASSERT_EQ(s->grid().nz, 3);
  EXPECT_DOUBLE_EQ(s->grid().spacing.x, 1.5);
  EXPECT_DOUBLE_EQ(s->grid().spacing.z, 4.0);
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) EXPECT_EQ(s->value(x, y, z), full.value(3 * x, 3 * y, 2 * z));

  ReadOptions avg = sub;
  avg.reduction = Reduction::Average;
  const VolumePtr a = read_stack(path.string(), avg);
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) {
        double sum = 0;
        int n = 0;
        for (int k = 2 * z; k < std::min(5, 2 * z + 2); ++k)
          for (int j = 3 * y; j < std::min(7, 3 * y + 3); ++j)
            for (int i = 3 * x; i < std::min(11, 3 * x + 3); ++i, ++n) sum += full.value(i, j, k);
        EXPECT_EQ(a->value(x, y, z), std::round(sum / n)) << x << "," << y << "," << z;
      }
  ReadOptions zero;
  zero.step_xy = 0;
  EXPECT_THROW(probe_stack(path.string(), zero), Error);
}

TEST(ZStackReader, ProgressCountsSlicesAndFalseCancels) {
  const fs::path path = temp_dir() / "progress.tif";
  write_stack(path.string(), ramp_volume(8, 8, 6));
  std::vector<std::int64_t> seen;
  ReadOptions o;
  o.progress = [&](std::int64_t done, std::int64_t total) {
    EXPECT_EQ(total, 6);
    seen.push_back(done);
    return true;
  };
  read_stack(path.string(), o);
  EXPECT_EQ(seen, (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
  o.progress = [](std::int64_t done, std::int64_t) { return done < 2; };
  EXPECT_THROW(read_stack(path.string(), o), Cancelled);
}

TEST(ZStackReader, StreamingSlicesEqualTheVolume) {
  const Volume full = ramp_volume(13, 9, 4);
  const fs::path path = temp_dir() / "stream.tif";
  write_stack(path.string(), full);
  StackReader r(path.string());
  std::vector<std::uint8_t> buf(r.slice_bytes());
  for (std::int64_t z : {3, 0, 2, 1}) {  // any order
    r.read_slice(z, buf.data());
    EXPECT_EQ(std::memcmp(buf.data(), full.slice(z), buf.size()), 0) << z;
  }
}

TEST(ZStackReader, TruncatedFileGivesErrorNamingTheFile) {
  const fs::path path = temp_dir() / "truncated.tif";
  write_stack(path.string(), ramp_volume(64, 64, 8));
  fs::resize_file(path, fs::file_size(path) / 2);
  try {
    read_stack(path.string());
    ADD_FAILURE() << "truncated file accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path.string() + ": ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(ZStackReader, MemoryLimitRefusesTheVolumeBeforeAllocating) {
  const fs::path path = temp_dir() / "limit.tif";
  write_stack(path.string(), ramp_volume(64, 64, 16));  // 128 KiB of voxels
  ReadOptions o;
  o.memory_limit = 100 * 1024;
  const StackInfo info = probe_stack(path.string(), o);  // probing needs one slice only
  EXPECT_EQ(info.nz, 16);
  try {
    read_stack(path.string(), o);
    ADD_FAILURE() << "limit ignored";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("over the memory limit of 100.0 KiB"), std::string::npos)
        << e.what();
  }
  o.step_z = 4;  // a reduced load fits
  EXPECT_EQ(read_stack(path.string(), o)->grid().nz, 4);
  EXPECT_GT(default_memory_limit(), std::uint64_t(64) << 20);
}

TEST(ZStackReader, PackedAndUnusualSampleWidthsExpand) {
  TiffBuilder b;
  // 4-bit: rows padded to whole bytes, most significant nibble first.
  BuilderPage p4;
  p4.width = 5;
  p4.height = 2;
  p4.bits = 4;
  p4.data = {0x12, 0x34, 0x50, 0xFE, 0xDC, 0xB0};
  // float16 and float64 become float32.
  BuilderPage h;
  h.width = 3;
  h.height = 1;
  h.bits = 16;
  h.sample_format = 3;
  const std::uint16_t halves[3] = {0x3C00, 0xC000, 0x3555};  // 1, -2, 0.333251953125
  h.data.resize(6);
  std::memcpy(h.data.data(), halves, 6);
  BuilderPage d;
  d.width = 2;
  d.height = 1;
  d.bits = 64;
  d.sample_format = 3;
  const double doubles[2] = {-1.5e10, 0.1};
  d.data.resize(16);
  std::memcpy(d.data.data(), doubles, 16);
  const fs::path f4 = temp_dir() / "nibbles.tif", fh = temp_dir() / "half.tif",
                 fd = temp_dir() / "double.tif";
  TiffBuilder::save(f4.string(), b.build({p4}));
  TiffBuilder::save(fh.string(), b.build({h}));
  TiffBuilder::save(fd.string(), b.build({d}));
  const VolumePtr v4 = read_stack(f4.string());
  ASSERT_EQ(v4->type(), VoxelType::UInt8);
  const double want4[2][5] = {{1, 2, 3, 4, 5}, {15, 14, 13, 12, 11}};
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 5; ++x) EXPECT_EQ(v4->value(x, y, 0), want4[y][x]) << x << "," << y;
  const VolumePtr vh = read_stack(fh.string());
  ASSERT_EQ(vh->type(), VoxelType::Float32);
  EXPECT_EQ(vh->value(0, 0, 0), 1.0);
  EXPECT_EQ(vh->value(1, 0, 0), -2.0);
  EXPECT_EQ(vh->value(2, 0, 0), 0.333251953125);
  const VolumePtr vd = read_stack(fd.string());
  ASSERT_EQ(vd->type(), VoxelType::Float32);
  EXPECT_EQ(vd->value(0, 0, 0), double(float(-1.5e10)));
  EXPECT_EQ(vd->value(1, 0, 0), double(0.1f));
  // Signed samples of an odd width are refused with the page and the type.
  BuilderPage s12 = p4;
  s12.bits = 12;
  s12.sample_format = 2;
  s12.data.assign(8, 0);
  const fs::path fs12 = temp_dir() / "s12.tif";
  TiffBuilder::save(fs12.string(), b.build({s12}));
  try {
    probe_stack(fs12.string());
    ADD_FAILURE() << "12-bit signed accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unsupported sample type: 12-bit signed"),
              std::string::npos)
        << e.what();
  }
}

// Class 4 of issue 12: a TiffData whose UUID is the file's own root UUID is in this file,
// whatever FileName says (renamed, symlinked or downloaded under another name).
std::string with_root_uuid(std::string xml, const std::string& uuid) {
  const std::string root = "<ome:OME ";
  xml.replace(xml.find(root), root.size(), root + "UUID=\"" + uuid + "\" ");
  return xml;
}

std::string tiffdata(int first_z, int ifd, int count, const std::string& file,
                     const std::string& uuid) {
  return "<ome:TiffData FirstZ=\"" + std::to_string(first_z) + "\" IFD=\"" + std::to_string(ifd) +
         "\" PlaneCount=\"" + std::to_string(count) + "\"><ome:UUID FileName=\"" + file + "\">" +
         uuid + "</ome:UUID></ome:TiffData>";
}

TEST(ZStackReader, RenamedOmeTiffWithItsOwnRootUuidIsRead) {
  const std::string uuid = "urn:uuid:6f1c2a4e-0000-4000-8000-000000000001";
  const std::string xml = with_root_uuid(
      ome_xml("XYZCT", 3, 1, 1, tiffdata(0, 0, 3, "acquired_2024.ome.tif", uuid)), uuid);
  const fs::path renamed = write_ome("renamed_by_a_user.ome.tif", xml, 3);
  const StackInfo info = probe_stack(renamed.string());
  EXPECT_EQ(info.flavour, Flavour::OME);
  EXPECT_EQ(info.nz, 3);
  EXPECT_TRUE(info.files.empty());  // one file, not a set
  const VolumePtr v = read_stack(renamed.string());
  for (int z = 0; z < 3; ++z) EXPECT_EQ(v->value(0, 0, z), 100.0 * z);
  // Through a symlink of yet another name, too.
  const fs::path link = temp_dir() / "link_to_renamed.tif";
  fs::remove(link);
  fs::create_symlink(renamed, link);
  EXPECT_EQ(read_stack(link.string())->value(0, 0, 2), 200.0);
}

TEST(ZStackReader, MultiFileOmeSetIsReadWhenItsFilesAreBeside) {
  const fs::path dir = temp_dir() / "ome_set";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string ua = "urn:uuid:aaaaaaaa-0000-4000-8000-000000000001";
  const std::string ub = "urn:uuid:bbbbbbbb-0000-4000-8000-000000000002";
  // z 0-1 in set_a (its pages 0-1), z 2-3 in set_b (its pages 0-1).
  const std::string td = tiffdata(0, 0, 2, "set_a.ome.tif", ua) + tiffdata(2, 0, 2, "set_b.ome.tif", ub);
  auto write_member = [&](const std::string& name, const std::string& uuid, std::uint16_t base) {
    TiffBuilder b;
    std::vector<BuilderPage> ps(2);
    for (int i = 0; i < 2; ++i) {
      ps[i].width = 5;
      ps[i].height = 4;
      ps[i].bits = 16;
      ps[i].data = plane16(b, 5, 4, std::uint16_t(base + 100 * i));
    }
    ps[0].description = with_root_uuid(ome_xml("XYZCT", 4, 1, 1, td), uuid);
    TiffBuilder::save((dir / name).string(), b.build(ps));
  };
  write_member("set_a.ome.tif", ua, 0);
  write_member("set_b.ome.tif", ub, 1000);
  const StackInfo info = probe_stack((dir / "set_a.ome.tif").string());
  EXPECT_EQ(info.nz, 4);
  ASSERT_EQ(info.files.size(), 2u);
  bool noted = false;
  for (const auto& n : info.notes) noted = noted || n.find("multi-file OME-TIFF set") == 0;
  EXPECT_TRUE(noted);
  const VolumePtr v = read_stack((dir / "set_a.ome.tif").string());
  const double want[4] = {0, 100, 1000, 1100};
  for (int z = 0; z < 4; ++z) EXPECT_EQ(v->value(0, 0, z), want[z]) << z;

  // A file of that name whose UUID is another one is not the set's file.
  write_member("set_b.ome.tif", "urn:uuid:cccccccc-0000-4000-8000-000000000003", 1000);
  try {
    read_stack((dir / "set_a.ome.tif").string());
    ADD_FAILURE() << "a file with the wrong UUID was taken as the set's";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind((dir / "set_b.ome.tif").string() + ": ", 0), 0u)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(ub), std::string::npos) << e.what();
  }
  // A missing member: the error says it is a multi-file set and names the file.
  fs::remove(dir / "set_b.ome.tif");
  try {
    read_stack((dir / "set_a.ome.tif").string());
    ADD_FAILURE() << "an incomplete set was accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind((dir / "set_a.ome.tif").string() + ": a multi-file OME-TIFF set", 0), 0u)
        << msg;
    EXPECT_NE(msg.find("set_b.ome.tif"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not beside"), std::string::npos) << msg;
  }
}

// Class 5 of issue 12: no resolution tags and no ImageJ/OME spacing is "uncalibrated",
// 1 unit per voxel (never 25,400 micron, "1 inch"), and the caller may set the spacing.
TEST(ZStackReader, UncalibratedStackIsOnePixelPerVoxelAndSpacingCanBeSet) {
  TiffBuilder b;
  std::vector<BuilderPage> ps(3);
  for (int i = 0; i < 3; ++i) {
    ps[i].width = 5;
    ps[i].height = 4;
    ps[i].bits = 16;
    ps[i].data = plane16(b, 5, 4, std::uint16_t(i));
  }
  ps[0].description = "ImageJ=1.54f\nimages=3\nslices=3\n";  // no unit, no spacing
  const fs::path ij = temp_dir() / "uncalibrated_imagej.tif";
  TiffBuilder::save(ij.string(), b.build(ps));
  ps[0].description.clear();
  const fs::path plain = temp_dir() / "uncalibrated_plain.tif";
  TiffBuilder::save(plain.string(), b.build(ps));
  for (const fs::path& path : {ij, plain}) {
    SCOPED_TRACE(path.string());
    const StackInfo info = probe_stack(path.string());
    EXPECT_FALSE(info.calibrated);
    EXPECT_EQ(info.unit, "pixel");
    EXPECT_EQ(info.spacing, glm::dvec3(1.0));
    bool said = false;
    for (const auto& n : info.notes) said = said || n.rfind("uncalibrated", 0) == 0;
    EXPECT_TRUE(said);
    ReadOptions o;
    o.spacing = glm::dvec3(0.1, 0.1, 0.4);
    const VolumePtr v = read_stack(path.string(), o);
    EXPECT_EQ(v->grid().spacing, glm::dvec3(0.1, 0.1, 0.4));
    EXPECT_EQ(v->grid().unit, "micron");
    EXPECT_TRUE(probe_stack(path.string(), o).calibrated);
  }
  // A calibrated file keeps its spacing unless told otherwise, and says what it had.
  ps[0].description = "ImageJ=1.54f\nimages=3\nslices=3\nunit=micron\nspacing=2.5\n";
  ps[0].x_resolution = 4.0;
  const fs::path cal = temp_dir() / "calibrated_imagej.tif";
  TiffBuilder::save(cal.string(), b.build(ps));
  const StackInfo info = probe_stack(cal.string());
  EXPECT_TRUE(info.calibrated);
  EXPECT_NEAR(info.spacing.z, 2.5, 1e-12);
  ReadOptions o;
  o.spacing = glm::dvec3(1.0, 1.0, 1.0);
  const StackInfo over = probe_stack(cal.string(), o);
  EXPECT_EQ(over.spacing, glm::dvec3(1.0));
  bool told = false;
  for (const auto& n : over.notes) told = told || n.find("the file's is 0.25 x 0.25 x 2.5") != std::string::npos;
  EXPECT_TRUE(told);
}

TEST(ZStackReader, SpacingTextIsThreePositiveNumbers) {
  EXPECT_EQ(parse_spacing("0.1,0.2,0.4"), glm::dvec3(0.1, 0.2, 0.4));
  EXPECT_EQ(parse_spacing("1,1,2e1"), glm::dvec3(1, 1, 20));
  for (const char* bad : {"", "1,1", "1,1,1,1", "0,1,1", "-1,1,1", "a,b,c", "1,,1", "1,1,inf",
                          "1, 1, nan"}) {
    try {
      parse_spacing(bad);
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--spacing: ", 0), 0u) << e.what();
    }
  }
}

// Slices decode in parallel straight into the volume: any thread count gives the same
// bytes, progress counts up one at a time, and cancelling stops every thread.
TEST(ZStackReader, ParallelDecodingGivesTheSameVolumeWhateverTheThreads) {
  const Volume full = ramp_volume(37, 23, 29);
  const fs::path path = temp_dir() / "parallel.tif";
  write_stack(path.string(), full);
  for (int threads : {1, 2, 3, 8}) {
    ReadOptions o;
    o.threads = threads;
    std::vector<std::int64_t> seen;
    o.progress = [&](std::int64_t done, std::int64_t) {
      seen.push_back(done);
      return true;
    };
    const VolumePtr v = read_stack(path.string(), o);
    ASSERT_EQ(v->bytes(), full.bytes());
    EXPECT_EQ(std::memcmp(v->data(), full.data(), full.bytes()), 0) << threads << " threads";
    ASSERT_EQ(seen.size(), 29u);
    for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], std::int64_t(i + 1));
    StackReader r(path.string(), o);
    std::vector<int> visits(29, 0);
    std::mutex m;
    r.for_each_slice([&](std::int64_t z, const void* slice, int worker) {
      EXPECT_GE(worker, 0);
      EXPECT_LT(worker, r.threads());
      EXPECT_EQ(std::memcmp(slice, full.slice(z), r.slice_bytes()), 0) << z;
      std::lock_guard<std::mutex> lock(m);
      ++visits[std::size_t(z)];
    });
    for (int n : visits) EXPECT_EQ(n, 1);
    o.progress = [](std::int64_t done, std::int64_t) { return done < 5; };
    EXPECT_THROW(read_stack(path.string(), o), Cancelled);
  }
}

TEST(ZStackReader, MissingNonTiffAndEmptyInputsAreErrors) {
  const fs::path dir = temp_dir() / "empty_folder";
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "not a tiff";
  const fs::path text = temp_dir() / "text.tif";
  std::ofstream(text) << "this is not a TIFF file at all";
  const fs::path fifo = temp_dir() / "fifo.tif";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);  // opening must not block waiting for a writer
  const std::pair<std::string, std::string> cases[] = {
      {(temp_dir() / "missing.tif").string(), "No such file"},
      {fifo.string(), "not a regular file"},
      {"/dev/zero", "not a regular file"},
      {text.string(), "not a TIFF file"},
      {dir.string(), "no TIFF files"},
  };
  for (const auto& [path, why] : cases) {
    try {
      probe_stack(path);
      ADD_FAILURE() << path << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace lfc::io
