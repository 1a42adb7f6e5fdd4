// The synthetic sample stack: deterministic for a seed (whatever the thread count),
// different for another seed, microscope-like (background, brighter structures, more blur
// in z than in x/y), and written with ImageJ micron spacing.
#include "vtklfc/io/zstack_sample.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "tests/io/scratch_dir.h"
#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {
namespace {

namespace fs = std::filesystem;

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::uint64_t stack_checksum(const SampleOptions& o) {
  SampleStack s(o);
  std::vector<std::uint16_t> slice(std::size_t(o.nx * o.ny));
  std::uint64_t h = 1469598103934665603ull;
  for (std::int64_t z = 0; z < o.nz; ++z) {
    s.slice(z, slice.data());
    h = fnv1a(slice.data(), slice.size() * 2, h);
  }
  return h;
}

SampleOptions small() {
  SampleOptions o;
  o.nx = 96;
  o.ny = 80;
  o.nz = 12;
  o.seed = 42;
  return o;
}

TEST(ZStackSample, SameSeedSameStackWhateverTheThreads) {
  SampleOptions a = small(), b = small();
  a.threads = 1;
  b.threads = 3;
  EXPECT_EQ(stack_checksum(a), stack_checksum(b));
  SampleOptions c = small();
  c.seed = 43;
  EXPECT_NE(stack_checksum(a), stack_checksum(c));
}

// The figures in docs/ were measured on stacks of this generator: a faster generator must
// give the same voxels. The value is the checksum of the generator as first measured
// (0x6aa07f6231eda3f5 from the TIFF written by main at 93880f0, recomputed with tifffile).
TEST(ZStackSample, VoxelsStayThoseTheRecordedFiguresWereMeasuredOn) {
  EXPECT_EQ(stack_checksum(small()), 0x6aa07f6231eda3f5ull);
}

TEST(ZStackSample, LooksLikeCellsOverANoisyBackground) {
  SampleOptions o;  // the default demo stack
  SampleStack s(o);
  EXPECT_GE(s.cell_count(), 5);
  std::vector<std::uint16_t> slice(std::size_t(o.nx * o.ny));
  s.slice(o.nz / 2, slice.data());
  std::vector<std::uint16_t> sorted = slice;
  std::sort(sorted.begin(), sorted.end());
  const double p05 = sorted[sorted.size() / 20], p50 = sorted[sorted.size() / 2];
  const double p999 = sorted[sorted.size() * 999 / 1000];
  EXPECT_GT(p05, 80.0);             // camera offset: no zero floor
  EXPECT_GT(p999, 4.0 * p50);       // bright nuclei/spots well above the typical voxel
  EXPECT_LT(sorted.back(), 65535);  // no saturation
  // Noise: neighbouring background voxels differ.
  std::int64_t differing = 0;
  for (std::size_t i = 1; i < 200; ++i) differing += slice[i] != slice[i - 1];
  EXPECT_GT(differing, 100);
}

TEST(ZStackSample, WritesImageJStackWithMicronSpacing) {
  const fs::path path = testing::scratch_dir("lfc_zstack_sample") / "sample.tif";
  SampleOptions o = small();
  o.spacing = {0.2, 0.2, 0.5};
  write_sample_stack(path.string(), o);
  const StackInfo info = probe_stack(path.string());
  EXPECT_EQ(info.flavour, Flavour::ImageJ);
  EXPECT_EQ(info.type, VoxelType::UInt16);
  EXPECT_EQ(info.nx, 96);
  EXPECT_EQ(info.ny, 80);
  EXPECT_EQ(info.nz, 12);
  EXPECT_EQ(info.unit, "micron");
  EXPECT_NEAR(info.spacing.x, 0.2, 1e-6);
  EXPECT_DOUBLE_EQ(info.spacing.z, 0.5);
  const VolumePtr v = read_stack(path.string());
  std::uint64_t h = 1469598103934665603ull;
  h = fnv1a(v->data(), v->bytes(), h);
  EXPECT_EQ(h, stack_checksum(o));  // the file holds exactly the generated voxels
  fs::remove(path);
}

TEST(ZStackSample, CancelledWriteLeavesNoFile) {
  const fs::path path = testing::scratch_dir("lfc_zstack_sample") / "cancel.tif";
  fs::remove(path);
  EXPECT_THROW(write_sample_stack(path.string(), small(),
                                  [](std::int64_t done, std::int64_t) { return done < 3; }),
               Cancelled);
  EXPECT_FALSE(fs::exists(path));
}

// A stack whose colony would not fit the memory limit is refused before any cell is placed
// or file created, with the extent, the cell count and both sizes; a stack whose extent
// would overflow the cell grid (an absurd --spacing) is refused too, not computed with it.
TEST(ZStackSample, RefusesAColonyLargerThanMemoryOrTheGridBeforeWork) {
  SampleOptions o;
  o.nx = o.ny = 2048;
  o.nz = 64;
  o.memory_limit = 1 << 20;
  try {
    SampleStack s(o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const char* part : {"204.8 x 204.8 x 25.6 micron", " cells needing ", "of memory",
                             "1.0 MiB available", "--size"})
      EXPECT_NE(what.find(part), std::string::npos) << part << " in: " << what;
  }
  const fs::path path = testing::scratch_dir("lfc_zstack_sample") / "huge.tif";
  fs::remove(path);
  EXPECT_THROW(write_sample_stack(path.string(), o), Error);
  EXPECT_FALSE(fs::exists(path));
  o.memory_limit = 0;  // the machine's limit: this stack's colony is a few MiB
  EXPECT_NO_THROW(SampleStack{o});
  SampleOptions absurd = small();
  absurd.spacing = glm::dvec3(1e12);
  try {
    SampleStack s(absurd);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cell grid"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lfc::io
