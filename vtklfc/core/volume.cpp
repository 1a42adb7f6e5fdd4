#include "vtklfc/core/volume.h"

#include <cmath>
#include <limits>
#include <new>

#include "vtklfc/core/error.h"

namespace lfc {

std::size_t voxel_bytes(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8:
    case VoxelType::Int8: return 1;
    case VoxelType::UInt16:
    case VoxelType::Int16: return 2;
    case VoxelType::UInt32:
    case VoxelType::Int32:
    case VoxelType::Float32: return 4;
  }
  return 0;
}

const char* to_string(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::Int8: return "int8";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Int16: return "int16";
    case VoxelType::UInt32: return "uint32";
    case VoxelType::Int32: return "int32";
    case VoxelType::Float32: return "float32";
  }
  return "?";
}

double Box::radius() const { return 0.5 * std::sqrt(glm::dot(size(), size())); }

Box VolumeGrid::bounds() const {
  Box box;
  box.lo = glm::dvec3(0.0);
  box.hi = glm::dvec3(double(nx > 0 ? nx - 1 : 0), double(ny > 0 ? ny - 1 : 0),
                      double(nz > 0 ? nz - 1 : 0)) *
           spacing;
  return box;
}

std::size_t Volume::bytes_for(const VolumeGrid& grid, VoxelType type) {
  if (grid.nx <= 0 || grid.ny <= 0 || grid.nz <= 0)
    throw Error("volume has an empty dimension (" + std::to_string(grid.nx) + " x " +
                std::to_string(grid.ny) + " x " + std::to_string(grid.nz) + ")");
  const auto max = std::numeric_limits<std::size_t>::max();
  std::size_t n = voxel_bytes(type);
  for (std::int64_t d : {grid.nx, grid.ny, grid.nz}) {
    if (std::size_t(d) > max / n) throw Error("volume size overflows the address space");
    n *= std::size_t(d);
  }
  return n;
}

Volume::Volume(const VolumeGrid& grid, VoxelType type)
    : grid_(grid), type_(type), bytes_(bytes_for(grid, type)) {
  data_.reset(new (std::nothrow) std::byte[bytes_], std::default_delete<std::byte[]>());
  if (!data_) throw Error("cannot allocate " + std::to_string(bytes_) + " bytes for the volume");
}

Volume::Volume(const VolumeGrid& grid, VoxelType type, std::shared_ptr<std::byte> storage)
    : grid_(grid), type_(type), bytes_(bytes_for(grid, type)), data_(std::move(storage)) {
  if (!data_) throw Error("volume: no storage given for " + std::to_string(bytes_) + " bytes");
}

std::size_t Volume::slice_bytes() const {
  return std::size_t(grid_.nx) * std::size_t(grid_.ny) * voxel_bytes(type_);
}

void* Volume::slice(std::int64_t z) { return data_.get() + std::size_t(z) * slice_bytes(); }
const void* Volume::slice(std::int64_t z) const {
  return data_.get() + std::size_t(z) * slice_bytes();
}

namespace {
template <typename T>
double read_as_double(const std::byte* p, std::size_t i) {
  return double(reinterpret_cast<const T*>(p)[i]);
}

template <typename T>
Volume::Range range_of(const std::byte* p, std::size_t n) {
  const T* v = reinterpret_cast<const T*>(p);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < n; ++i) {
    double x = double(v[i]);
    if (x < lo) lo = x;
    if (x > hi) hi = x;  // NaN compares false on both: ignored
  }
  if (lo > hi) lo = hi = 0.0;  // all NaN
  return {lo, hi};
}
}  // namespace

double Volume::value(std::int64_t x, std::int64_t y, std::int64_t z) const {
  LFC_CHECK_MSG(x >= 0 && y >= 0 && z >= 0 && x < grid_.nx && y < grid_.ny && z < grid_.nz,
                "voxel (" << x << "," << y << "," << z << ") outside the volume");
  const std::size_t i = std::size_t((z * grid_.ny + y) * grid_.nx + x);
  const std::byte* p = data_.get();
  switch (type_) {
    case VoxelType::UInt8: return read_as_double<std::uint8_t>(p, i);
    case VoxelType::Int8: return read_as_double<std::int8_t>(p, i);
    case VoxelType::UInt16: return read_as_double<std::uint16_t>(p, i);
    case VoxelType::Int16: return read_as_double<std::int16_t>(p, i);
    case VoxelType::UInt32: return read_as_double<std::uint32_t>(p, i);
    case VoxelType::Int32: return read_as_double<std::int32_t>(p, i);
    case VoxelType::Float32: return read_as_double<float>(p, i);
  }
  return 0.0;
}

Volume::Range Volume::value_range() const {
  if (range_valid_) return range_;
  const std::size_t n = std::size_t(grid_.voxel_count());
  const std::byte* p = data_.get();
  switch (type_) {
    case VoxelType::UInt8: range_ = range_of<std::uint8_t>(p, n); break;
    case VoxelType::Int8: range_ = range_of<std::int8_t>(p, n); break;
    case VoxelType::UInt16: range_ = range_of<std::uint16_t>(p, n); break;
    case VoxelType::Int16: range_ = range_of<std::int16_t>(p, n); break;
    case VoxelType::UInt32: range_ = range_of<std::uint32_t>(p, n); break;
    case VoxelType::Int32: range_ = range_of<std::int32_t>(p, n); break;
    case VoxelType::Float32: range_ = range_of<float>(p, n); break;
  }
  range_valid_ = true;
  return range_;
}

}  // namespace lfc
