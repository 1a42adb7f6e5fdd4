// The streaming z-stack writer: round trips through the reader for every type it writes,
// ImageJ calibration, codecs, byte order and tiles, the automatic BigTIFF switch (with a
// lowered threshold), and atomicity (nothing under the target name until commit).
#include "vtklfc/io/zstack_writer.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/io/scratch_dir.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = testing::scratch_dir("lfc_zstack_writer");
  fs::create_directories(d);
  return d;
}

// A volume with distinct, reproducible values (including the type's extremes).
Volume make_volume(VoxelType type, std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  VolumeGrid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.spacing = {0.25, 0.5, 1.5};
  g.unit = "micron";
  Volume v(g, type);
  std::mt19937 rng(7);
  const std::size_t n = std::size_t(g.voxel_count());
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t r = rng();
    switch (type) {
      case VoxelType::UInt8:
        static_cast<std::uint8_t*>(v.data())[i] = std::uint8_t(i == 0 ? 255 : r);
        break;
      case VoxelType::UInt16:
        static_cast<std::uint16_t*>(v.data())[i] = std::uint16_t(i == 0 ? 65535 : r);
        break;
      case VoxelType::Float32:
        static_cast<float*>(v.data())[i] = float(r) / 1e6f - 2000.0f;
        break;
      default:
        break;
    }
  }
  return v;
}

void expect_same(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.type(), b.type());
  ASSERT_EQ(a.grid().nx, b.grid().nx);
  ASSERT_EQ(a.grid().ny, b.grid().ny);
  ASSERT_EQ(a.grid().nz, b.grid().nz);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.bytes()), 0);
}

class WriterRoundTrip : public ::testing::TestWithParam<VoxelType> {};

TEST_P(WriterRoundTrip, ReaderGetsVoxelsAndImageJSpacingBack) {
  const fs::path path = temp_dir() / (std::string("rt_") + to_string(GetParam()) + ".tif");
  const Volume v = make_volume(GetParam(), 37, 23, 5);
  write_stack(path.string(), v);
  const StackInfo info = probe_stack(path.string());
  EXPECT_EQ(info.flavour, Flavour::ImageJ);
  EXPECT_FALSE(info.bigtiff);
  EXPECT_EQ(info.unit, "micron");
  // x/y go through float resolution tags, z through the description's decimal text.
  EXPECT_NEAR(info.spacing.x, 0.25, 1e-6);
  EXPECT_NEAR(info.spacing.y, 0.5, 1e-6);
  EXPECT_DOUBLE_EQ(info.spacing.z, 1.5);
  const VolumePtr back = read_stack(path.string());
  expect_same(v, *back);
  EXPECT_EQ(back->grid().unit, "micron");
  EXPECT_DOUBLE_EQ(back->grid().spacing.z, 1.5);
  fs::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Types, WriterRoundTrip,
                         ::testing::Values(VoxelType::UInt8, VoxelType::UInt16, VoxelType::Float32),
                         [](const auto& p) { return std::string(to_string(p.param)); });

TEST(ZStackWriter, CodecsByteOrderAndTilesRoundTrip) {
  const Volume v = make_volume(VoxelType::UInt16, 70, 41, 3);
  struct Case {
    const char* name;
    TiffCompression c;
    bool big_endian;
    std::int64_t tile;
  };
  const Case cases[] = {{"deflate", TiffCompression::Deflate, false, 0},
                        {"lzw_be", TiffCompression::LZW, true, 0},
                        {"packbits_tiled", TiffCompression::PackBits, false, 32},
                        {"none_tiled_be", TiffCompression::None, true, 16}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = temp_dir() / (std::string(c.name) + ".tif");
    WriteOptions o;
    o.compression = c.c;
    o.big_endian = c.big_endian;
    o.tile_size = c.tile;
    write_stack(path.string(), v, o);
    const StackInfo info = probe_stack(path.string());
    EXPECT_EQ(info.big_endian, c.big_endian);
    EXPECT_EQ(info.tiled, c.tile > 0);
    expect_same(v, *read_stack(path.string()));
    fs::remove(path);
  }
}

TEST(ZStackWriter, SwitchesToBigTiffAboveTheThreshold) {
  const Volume v = make_volume(VoxelType::UInt8, 64, 64, 4);  // 16 KiB of voxels
  const fs::path small = temp_dir() / "classic.tif", big = temp_dir() / "big.tif";
  WriteOptions o;
  o.bigtiff_threshold = 1 << 20;
  {
    ZStackWriter w(small.string(), 64, 64, 4, VoxelType::UInt8, o);
    EXPECT_FALSE(w.bigtiff());
  }
  o.bigtiff_threshold = 8 * 1024;  // the file would exceed this
  write_stack(big.string(), v, o);
  const StackInfo info = probe_stack(big.string());
  EXPECT_TRUE(info.bigtiff);
  EXPECT_EQ(info.flavour, Flavour::ImageJ);
  expect_same(v, *read_stack(big.string()));
  EXPECT_FALSE(fs::exists(small));  // never committed
  fs::remove(big);
}

TEST(ZStackWriter, NothingAppearsUnderTheNameUntilCommit) {
  const fs::path path = temp_dir() / "atomic.tif";
  fs::remove(path);
  const Volume v = make_volume(VoxelType::UInt8, 8, 8, 2);
  {
    ZStackWriter w(path.string(), 8, 8, 2, VoxelType::UInt8);
    w.write_slice(v.slice(0));
    EXPECT_FALSE(fs::exists(path));
    EXPECT_THROW(w.commit(), Error);  // one slice short
  }
  EXPECT_FALSE(fs::exists(path));
  for (const auto& e : fs::directory_iterator(temp_dir()))
    EXPECT_EQ(e.path().filename().string().find("atomic.tif.tmp"), std::string::npos) << e.path();
  ZStackWriter w(path.string(), 8, 8, 2, VoxelType::UInt8);
  w.write_slice(v.slice(0));
  w.write_slice(v.slice(1));
  EXPECT_THROW(w.write_slice(v.slice(1)), Error);  // more than declared
  w.commit();
  EXPECT_TRUE(fs::exists(path));
  fs::remove(path);
}

// 100000 x 100000 x 100000 uint16 is 1.8 PiB: no disk holds it, and the writer says so
// before it creates a file, naming the target, the size and the free space; compressed
// stacks (size unknown) are not refused for it.
TEST(ZStackWriter, RefusesAStackLargerThanTheFreeSpaceBeforeWriting) {
  const fs::path path = temp_dir() / "huge.tif";
  try {
    ZStackWriter(path.string(), 100000, 100000, 100000, VoxelType::UInt16);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find("needs 18627"), std::string::npos) << what;  // GiB, with the strip tables
    EXPECT_NE(what.find("free"), std::string::npos) << what;
  }
  for (const auto& e : fs::directory_iterator(temp_dir()))
    EXPECT_EQ(e.path().filename().string().find("huge.tif"), std::string::npos) << e.path();
  WriteOptions deflate;
  deflate.compression = TiffCompression::Deflate;
  EXPECT_NO_THROW(ZStackWriter(path.string(), 100000, 100000, 100000, VoxelType::UInt16, deflate));
}

TEST(ZStackWriter, RefusesTypesImageJCannotHoldAndBadTargets) {
  EXPECT_THROW(ZStackWriter("/tmp/x.tif", 4, 4, 1, VoxelType::Int32), Error);
  EXPECT_THROW(ZStackWriter("/nonexistent-folder/x.tif", 4, 4, 1, VoxelType::UInt8), Error);
  try {
    ZStackWriter("/nonexistent-folder/x.tif", 4, 4, 1, VoxelType::UInt8);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/x.tif"), std::string::npos);
  }
}

}  // namespace
}  // namespace lfc::io
