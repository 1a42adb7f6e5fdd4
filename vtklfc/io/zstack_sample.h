// A synthetic, microscope-like z-stack for demos and tests: a colony of cells with soft
// membranes, brighter textured nuclei with soft edges and sub-cellular spots, imaged with
// a point-spread function that is wider in z than in x/y, over a camera background with
// Poisson-like shot noise and Gaussian read noise. Every voxel is a pure function of the
// seed and its position (noise included), so a stack is identical for a seed whatever the
// thread count or slice order, and slices are generated one at a time: a 4096 x 4096 x 61
// stack needs no more memory than one slice.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "vtklfc/io/zstack_reader.h"

namespace lfc::io {

struct SampleOptions {
  std::int64_t nx = 256, ny = 256, nz = 48;
  std::uint64_t seed = 1;
  glm::dvec3 spacing{0.1, 0.1, 0.4};  ///< micron per voxel
  unsigned threads = 0;               ///< 0: all hardware threads
  /// Bytes the colony and two slices may take (more: lfc::Error before any work); 0:
  /// default_memory_limit(), 80 % of the memory available.
  std::uint64_t memory_limit = 0;
};

/// The cell colony of one seed; slice(z) renders one uint16 slice of it.
class SampleStack {
 public:
  /// Places the colony. `placing(cells placed, cells aimed at)`, if given, is called every
  /// few thousand placement attempts (a large stack takes seconds to minutes); returning
  /// false cancels (lfc::Cancelled).
  explicit SampleStack(const SampleOptions& options, const ProgressFn& placing = {});
  ~SampleStack();

  const SampleOptions& options() const { return opt_; }
  std::int64_t cell_count() const { return std::int64_t(cells_.size()); }
  /// Renders slice z (nx * ny voxels, x fastest) into dst.
  void slice(std::int64_t z, std::uint16_t* dst) const;

  struct Spot {
    glm::dvec3 pos;
    double sigma, amplitude;
    double vxy, vz, peak;  // variances after the PSF, and the blurred peak
  };
  struct Cell {
    glm::dvec3 center;
    double radius;
    glm::dvec3 nucleus_center, nucleus_radii;
    double membrane, cytoplasm, nucleus;  // brightness
    std::vector<Spot> spots;
  };

 private:
  void render_rows(std::int64_t z, std::int64_t y0, std::int64_t y1, std::uint16_t* dst) const;
  struct Tile;  // the cells and spots that can touch one tile of a slice, and its voxels' terms
  void row_spots(std::int64_t y, std::int64_t tx, std::int64_t tx1, Tile& tile) const;
  void voxel_terms(std::int64_t x, const glm::dvec3& p, Tile& tile, std::size_t i) const;
  void signals(Tile& tile, std::size_t voxels) const;

  SampleOptions opt_;
  std::vector<Cell> cells_;
  // Uniform grid over the cells, for finding the few that can touch a tile.
  double bucket_ = 1.0;
  std::int64_t gx_ = 1, gy_ = 1, gz_ = 1;
  std::vector<std::vector<std::int32_t>> buckets_;
};

/// Generates the stack slice by slice and writes it with ZStackWriter (ImageJ metadata,
/// micron spacing). `progress(slices done, nz)` is called after each slice, and with 0
/// slices done while the colony is placed; returning false cancels (lfc::Cancelled, the
/// target is left untouched and no temporary file stays).
void write_sample_stack(const std::string& path, const SampleOptions& options,
                        const ProgressFn& progress = {});

}  // namespace lfc::io
