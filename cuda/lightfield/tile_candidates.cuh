// Tile candidate lists on the device (mirrors core/lightfield/tile_candidates.h): the steps
// of build_tile_candidates that the renderer's per-frame lists (ray_sampling.cu, T = 16,
// one block per 4 x 4 tiles) and the page tester's batches (page_testing.cu, any T, one
// warp per tile) share. CameraIndex's queries become brute force over the cameras with the
// k-d tree's predicates: nearest = sqrt of the smallest |u - q|^2, within =
// |u - q|^2 < reach^2, every camera when the region is unbounded; a tile's list is its
// block's list filtered by |u - q| < reach of the smallest |u - q| over that list. Lists
// keep camera order (warp ballots). The includers are compiled without FMA contraction,
// with IEEE division and square root, so every double is the host's.
#pragma once

#include <cstdint>

#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/tile_candidates.h"

namespace lfc::cuda::detail {

__device__ inline double warp_min(double v) {
  for (int o = 16; o > 0; o >>= 1) v = fmin(v, __shfl_xor_sync(0xffffffffu, v, o));
  return v;
}

/// Bits of the lanes below `lane`: a lane's slot among the ballot's set lanes.
__device__ inline unsigned lanes_below(int lane) {
  return (1u << lane) - 1u;
}

/// The squared reach of CameraIndex::within for a bounded region whose nearest camera is
/// at squared distance `nearest2`; not positive: no camera.
__device__ inline double query_reach2(double aperture_radius, const TileRegion& reg,
                                      double nearest2) {
  const double reach = candidate_reach(aperture_radius, reg, sqrt(nearest2));
  return reach > 0.0 ? reach * reach : -1.0;
}

/// CameraIndex's query of build_tile_candidates for region `reg` (bounded or not) into
/// `out`, by one warp; returns the count.
__device__ inline std::uint32_t warp_query(const glm::dvec3* points, std::uint32_t N,
                                           double aperture_radius, const TileRegion& reg,
                                           std::uint32_t* out, int lane) {
  if (!reg.bounded) {
    for (std::uint32_t k = lane; k < N; k += 32) out[k] = k;
    return N;
  }
  double m2 = 1.0 / 0.0;
  for (std::uint32_t k = lane; k < N; k += 32)
    m2 = fmin(m2, page_tree::distance2(points[k], reg.q));
  const double r2 = query_reach2(aperture_radius, reg, warp_min(m2));
  if (!(r2 > 0.0)) return 0;
  std::uint32_t cnt = 0;
  for (std::uint32_t k0 = 0; k0 < N; k0 += 32) {
    const std::uint32_t k = k0 + lane;
    const bool in = k < N && page_tree::distance2(points[k], reg.q) < r2;
    const unsigned ballot = __ballot_sync(0xffffffffu, in);
    if (in) out[cnt + __popc(ballot & lanes_below(lane))] = k;
    cnt += __popc(ballot);
  }
  return cnt;
}

/// A tile's list from its block's list `block` (`bn` cameras; null: cameras 0 .. bn - 1),
/// for the tile's region `reg` (with rays), into `out`, by one warp; returns the count.
__device__ inline std::uint32_t warp_filter(const glm::dvec3* points, const std::uint32_t* block,
                                            std::uint32_t bn, double aperture_radius,
                                            const TileRegion& reg, std::uint32_t* out, int lane) {
  if (!reg.bounded) {
    for (std::uint32_t i = lane; i < bn; i += 32) out[i] = block ? block[i] : i;
    return bn;
  }
  double dub = 1e300;
  for (std::uint32_t i = lane; i < bn; i += 32)
    dub = fmin(dub, glm::length(points[block ? block[i] : i] - reg.q));
  const double reach = candidate_reach(aperture_radius, reg, warp_min(dub));
  std::uint32_t cnt = 0;
  for (std::uint32_t i0 = 0; i0 < bn; i0 += 32) {
    const std::uint32_t i = i0 + lane;
    const std::uint32_t k = i < bn ? (block ? block[i] : i) : 0u;
    const bool in = i < bn && glm::length(points[k] - reg.q) < reach;
    const unsigned ballot = __ballot_sync(0xffffffffu, in);
    if (in) out[cnt + __popc(ballot & lanes_below(lane))] = k;
    cnt += __popc(ballot);
  }
  return cnt;
}

}  // namespace lfc::cuda::detail
