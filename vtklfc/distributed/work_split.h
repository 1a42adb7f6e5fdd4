// Splitting a light-field build over ranks: camera images are the unit of work (a rank
// renders whole cameras, so its renders and pages are exactly those of the one-process
// build), weighted by the texels each costs (its full-resolution image plus its fallback
// image), and dealt out longest-first to the least loaded rank (LPT: within 4/3 of the best
// split). A pure function of the light field and the rank count, so every rank computes the
// same split without talking to the others. No MPI here; it builds everywhere.
#pragma once

#include <cstdint>
#include <vector>

#include "vtklfc/core/lightfield/light_field.h"

namespace lfc::dist {

/// Estimated cost of rendering camera k: texels of its full-resolution image and of its
/// fallback image (ray casting costs about the same per texel; renders are tiled, so a
/// render's fixed cost is small next to its texels).
std::uint64_t camera_cost(const LightField& lf, std::uint32_t k);

/// Which rank renders which cameras.
struct WorkSplit {
  std::vector<std::vector<std::uint32_t>> cameras;  ///< per rank, in increasing order
  std::vector<std::uint64_t> cost;                  ///< per rank: summed camera_cost
  std::vector<std::uint32_t> owner;                 ///< per camera: its rank
  /// Largest rank cost over the mean: 1 is a perfect balance.
  double imbalance() const;
};

/// Deals `costs` (one per camera) to `ranks` ranks, costliest first, each to the rank with
/// the least cost so far (ties: lower camera index first, lower rank first).
WorkSplit split_by_cost(const std::vector<std::uint64_t>& costs, std::uint32_t ranks);

/// split_by_cost over camera_cost of every camera of `lf`.
WorkSplit split_cameras(const LightField& lf, std::uint32_t ranks);

}  // namespace lfc::dist
