// Streaming z-stack writer on libtiff: slices go out one at a time (nothing but the current
// slice is held), as an ImageJ-compatible multi-page TIFF (ImageDescription with images,
// slices, unit and z spacing; x/y pixel size in the resolution tags). The file switches to
// BigTIFF by itself when it would not fit a classic TIFF, and it appears under its name
// only when complete: it is written to a temporary name beside the target and renamed. An
// uncompressed stack larger than the file system's free space is refused before writing.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <glm/vec3.hpp>

#include "vtklfc/core/volume.h"

namespace lfc::io {

enum class TiffCompression : std::uint8_t { None, Deflate, LZW, PackBits };

struct WriteOptions {
  glm::dvec3 spacing{1.0, 1.0, 1.0};  ///< world units per voxel
  std::string unit = "pixel";         ///< "micron", "nm", ... ("pixel": uncalibrated)
  /// Estimated file size above which BigTIFF is written. The default keeps classic TIFF
  /// offsets (< 4 GiB) safe; tests lower it to exercise the switch on small files.
  std::uint64_t bigtiff_threshold = 4000000000ull;
  TiffCompression compression = TiffCompression::None;
  bool big_endian = false;     ///< byte order of the file (default little-endian)
  std::int64_t tile_size = 0;  ///< > 0: square tiles (a multiple of 16) instead of strips
  bool display_range = false;  ///< write ImageJ min=/max= (display_min/max)
  double display_min = 0.0, display_max = 0.0;
};

/// Writes a stack slice by slice. Types: uint8, uint16, float32 (what ImageJ reads).
class ZStackWriter {
 public:
  /// Opens the temporary file. Throws lfc::Error naming `path` (bad size or type, no room
  /// on the file system, cannot create).
  ZStackWriter(const std::string& path, std::int64_t nx, std::int64_t ny, std::int64_t nz,
               VoxelType type, const WriteOptions& options = {});
  /// Without commit(), removes the temporary file: the target is left untouched.
  ~ZStackWriter();
  ZStackWriter(const ZStackWriter&) = delete;
  ZStackWriter& operator=(const ZStackWriter&) = delete;

  /// Appends the next slice: nx * ny voxels of the writer's type, x fastest.
  void write_slice(const void* voxels);
  /// Finishes the file (all nz slices must have been written) and renames it into place.
  void commit();

  bool bigtiff() const;
  std::int64_t slices_written() const;
  /// The ImageJ description written on the first page.
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes a whole volume (its grid's spacing and unit are used unless `options` overrides
/// them with a non-default unit).
void write_stack(const std::string& path, const Volume& volume, WriteOptions options = {});

}  // namespace lfc::io
