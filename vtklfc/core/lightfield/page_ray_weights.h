// How much of a view's ray weight each page carries: ray sampling (the renderer's own
// per-pixel code, ray_sampling.h) of a coarse grid of the view's pixels, where every ray
// adds its tent weight to the pages its bilinear taps read. A strategy that must load a
// frame's missing pages in some order loads the heaviest first, so a starved frame misses
// the least ray contribution (DESIGN.md §3) it can; page order would be arbitrary.
#pragma once

#include <vector>

#include "vtklfc/core/lightfield/page_layout.h"
#include "vtklfc/core/view.h"

namespace lfc {

class LightField;

/// weights[i] = sum of the ray weights that read pages[i] over about `samples` pixels of
/// the width x height view (evenly strided; each ray's weight split over its four taps).
/// Pages no sampled ray reads get 0. Candidate lists are built at tile_size. Thread-safe
/// (scratch is per thread).
void page_ray_weights(const LightField& lf, const ViewParams& view, int width, int height,
                      std::uint32_t tile_size, const std::vector<PageIndex>& pages,
                      std::vector<float>& weights, int samples = 768);

}  // namespace lfc
