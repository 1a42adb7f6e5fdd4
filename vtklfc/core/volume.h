// A loaded z-stack as one scalar volume in host memory: voxel grid, type, spacing and
// the voxels themselves (x fastest, then y, then z; slice z is contiguous). Storage is
// allocated uninitialised and exactly once, so that readers fill it slice by slice and
// adapters (VTK) can wrap it without a second copy of a multi-GB volume.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace lfc {

enum class VoxelType : std::uint8_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32 };

/// Bytes per voxel of `type`.
std::size_t voxel_bytes(VoxelType type);
/// "uint8", "int16", "float32", ...
const char* to_string(VoxelType type);

/// Axis-aligned box in world space (voxel index times spacing).
struct Box {
  glm::dvec3 lo{0.0};
  glm::dvec3 hi{0.0};
  glm::dvec3 center() const { return 0.5 * (lo + hi); }
  glm::dvec3 size() const { return hi - lo; }
  /// Half the diagonal: the bounding radius R of DESIGN.md.
  double radius() const;
};

/// Shape and physical calibration of a voxel grid.
struct VolumeGrid {
  std::int64_t nx = 0, ny = 0, nz = 0;
  glm::dvec3 spacing{1.0, 1.0, 1.0};  ///< world units per voxel step in x, y, z
  std::string unit = "pixel";         ///< unit of spacing ("micron", "nm", ... or "pixel")

  std::int64_t voxel_count() const { return nx * ny * nz; }
  /// World box spanned by the voxel centres: [0, (n-1) * spacing], as VTK places it.
  Box bounds() const;
};

/// A scalar volume owning its voxels.
class Volume {
 public:
  /// Allocates nx*ny*nz voxels of `type`, uninitialised. Throws lfc::Error on overflow
  /// or when the allocation fails.
  Volume(const VolumeGrid& grid, VoxelType type);
  /// Wraps `storage`, which must hold nx*ny*nz voxels of `type` and stays owned by whoever
  /// holds the shared pointer (e.g. one MPI shared-memory window for all ranks of a node,
  /// whose keeper frees it). Throws lfc::Error on an empty grid, overflow or null storage.
  Volume(const VolumeGrid& grid, VoxelType type, std::shared_ptr<std::byte> storage);

  /// Bytes of nx*ny*nz voxels of `type`. Throws lfc::Error on an empty dimension or
  /// overflow (what the constructors check).
  static std::size_t bytes_for(const VolumeGrid& grid, VoxelType type);

  const VolumeGrid& grid() const { return grid_; }
  VolumeGrid& grid() { return grid_; }
  VoxelType type() const { return type_; }
  std::size_t bytes() const { return bytes_; }
  std::size_t slice_bytes() const;

  void* data() { return data_.get(); }
  const void* data() const { return data_.get(); }
  void* slice(std::int64_t z);
  const void* slice(std::int64_t z) const;

  /// Voxel value as double (for tests and statistics, not for hot loops).
  double value(std::int64_t x, std::int64_t y, std::int64_t z) const;

  /// Minimum and maximum over all voxels (NaN ignored); computed on demand and cached.
  struct Range {
    double min = 0.0, max = 0.0;
  };
  Range value_range() const;
  /// Call after modifying voxels through data() or slice().
  void invalidate_range() { range_valid_ = false; }

 private:
  VolumeGrid grid_;
  VoxelType type_;
  std::size_t bytes_ = 0;
  std::shared_ptr<std::byte> data_;
  mutable Range range_;
  mutable bool range_valid_ = false;
};

using VolumePtr = std::shared_ptr<Volume>;

}  // namespace lfc
