// Small synthetic volumes with known geometry for the rendering tests: a function of the
// voxel index sampled into a uint16 volume, Gaussian blobs at known world positions and
// uniform cubes. Header-only; they need nothing but lfc_core.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>

#include <glm/vec3.hpp>

#include "vtklfc/core/volume.h"

namespace lfc::testing {

/// nx x ny x nz uint16 volume with the given spacing and voxel (x, y, z) = f(x, y, z).
template <typename F>
VolumePtr make_volume(int nx, int ny, int nz, glm::dvec3 spacing, F&& f) {
  VolumeGrid g;
  g.nx = nx;
  g.ny = ny;
  g.nz = nz;
  g.spacing = spacing;
  g.unit = "micron";
  auto v = std::make_shared<Volume>(g, VoxelType::UInt16);
  auto* p = static_cast<std::uint16_t*>(v->data());
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const double value = f(x, y, z);
        p[(std::size_t(z) * ny + y) * nx + x] =
            std::uint16_t(std::lround(std::fmin(std::fmax(value, 0.0), 65535.0)));
      }
  return v;
}

/// A Gaussian blob of peak `peak` and standard deviation `sigma` (voxels) centred on
/// voxel `centre`, zero elsewhere (cut at 4 sigma so the background is exactly 0).
inline VolumePtr make_blob(int n, glm::dvec3 spacing, glm::dvec3 centre, double sigma,
                           double peak = 1000.0) {
  return make_volume(n, n, n, spacing, [&](int x, int y, int z) {
    const glm::dvec3 d = glm::dvec3(x, y, z) - centre;
    const double r2 = glm::dot(d, d);
    if (r2 > 16.0 * sigma * sigma) return 0.0;
    return peak * std::exp(-0.5 * r2 / (sigma * sigma));
  });
}

/// `value` on voxels [lo, hi] along every axis of an n^3 grid, 0 elsewhere.
inline VolumePtr make_cube(int n, glm::dvec3 spacing, int lo, int hi, double value = 1000.0) {
  return make_volume(n, n, n, spacing, [&](int x, int y, int z) {
    const bool in = x >= lo && x <= hi && y >= lo && y <= hi && z >= lo && z <= hi;
    return in ? value : 0.0;
  });
}

/// A microscope-like test object: a few blobs of different size and brightness on a dim
/// background, so that pictures have structure at several scales.
inline VolumePtr make_cells(int n, glm::dvec3 spacing = glm::dvec3(1.0)) {
  const glm::dvec3 c[4] = {{0.3, 0.35, 0.4}, {0.7, 0.3, 0.55}, {0.5, 0.7, 0.5}, {0.25, 0.7, 0.3}};
  const double s[4] = {0.12, 0.08, 0.15, 0.05};
  const double a[4] = {3000, 2200, 1500, 3500};
  return make_volume(n, n, n, spacing, [&](int x, int y, int z) {
    const glm::dvec3 p = glm::dvec3(x, y, z) / double(n - 1);
    double v = 40.0;
    for (int i = 0; i < 4; ++i) {
      const glm::dvec3 d = p - c[i];
      v += a[i] * std::exp(-0.5 * glm::dot(d, d) / (s[i] * s[i]));
    }
    // Fine ripples inside the blobs: detail the preview must blur.
    v *= 1.0 + 0.3 * std::sin(0.9 * x) * std::sin(0.8 * y) * std::sin(0.7 * z);
    return v;
  });
}

}  // namespace lfc::testing
