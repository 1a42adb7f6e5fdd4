#include "vtklfc/core/volume.h"

#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "vtklfc/core/error.h"

namespace lfc {

TEST(Volume, BoundsFollowSpacing) {
  VolumeGrid grid;
  grid.nx = 11;
  grid.ny = 21;
  grid.nz = 5;
  grid.spacing = {0.1, 0.1, 0.5};
  const Box box = grid.bounds();
  EXPECT_DOUBLE_EQ(box.hi.x, 1.0);
  EXPECT_DOUBLE_EQ(box.hi.y, 2.0);
  EXPECT_DOUBLE_EQ(box.hi.z, 2.0);
  EXPECT_DOUBLE_EQ(box.radius(), 0.5 * std::sqrt(1.0 + 4.0 + 4.0));
}

TEST(Volume, ValueAndRange) {
  VolumeGrid grid;
  grid.nx = 3;
  grid.ny = 2;
  grid.nz = 2;
  Volume v(grid, VoxelType::UInt16);
  auto* p = static_cast<std::uint16_t*>(v.data());
  for (int i = 0; i < 12; ++i) p[i] = std::uint16_t(100 + i);
  EXPECT_EQ(v.bytes(), 24u);
  EXPECT_EQ(v.value(2, 1, 1), 100.0 + 11.0);
  EXPECT_EQ(v.value_range().min, 100.0);
  EXPECT_EQ(v.value_range().max, 111.0);
  EXPECT_THROW(v.value(3, 0, 0), Error);
}

TEST(Volume, RefusesEmptyAndOverflowingShapes) {
  VolumeGrid grid;
  grid.nx = 0;
  grid.ny = 1;
  grid.nz = 1;
  EXPECT_THROW(Volume(grid, VoxelType::UInt8), Error);
  grid.nx = grid.ny = grid.nz = std::int64_t(1) << 40;
  EXPECT_THROW(Volume(grid, VoxelType::Float32), Error);
}

TEST(Volume, WrapsExternalStorageWithoutCopyingIt) {
  VolumeGrid grid;
  grid.nx = 4;
  grid.ny = 3;
  grid.nz = 2;
  // Storage owned elsewhere (as an MPI shared-memory window is): the volume reads and
  // writes it in place and leaves freeing it to its keeper.
  std::vector<std::uint8_t> owner(24);
  for (int i = 0; i < 24; ++i) owner[std::size_t(i)] = std::uint8_t(i);
  std::shared_ptr<std::byte> view(reinterpret_cast<std::byte*>(owner.data()), [](std::byte*) {});
  Volume v(grid, VoxelType::UInt8, view);
  EXPECT_EQ(v.data(), static_cast<void*>(owner.data()));
  EXPECT_EQ(v.value(3, 2, 1), 23.0);
  EXPECT_EQ(v.slice(1), static_cast<void*>(owner.data() + 12));
  EXPECT_EQ(v.value_range().max, 23.0);
  EXPECT_THROW(Volume(grid, VoxelType::UInt8, nullptr), Error);
  grid.nz = 0;
  EXPECT_THROW(Volume(grid, VoxelType::UInt8, view), Error);
}

}  // namespace lfc
