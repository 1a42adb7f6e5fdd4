// A light field fitted to the scene (issue 14, item 3): instead of a fixed camera count,
// the count that reaches a target SSIM on views between cameras. Builds each candidate
// light field through VTK with its depth layers, scores depth-aware frames of several views
// between its cameras against VTK full resolution, and stops at the first candidate whose
// mean SSIM reaches the target, or when the caps leave none.
//
// The candidates: the camera count doubles from a first count; with `max_slabs` above the
// spec's slabs, the slab count doubles too (a thick translucent stack needs slabs where
// cameras alone stop paying, docs/lightfield.md "Depth slabs in the product"). They are
// tried smallest predicted size first (a camera doubling about doubles the stored bytes, a
// slab doubling multiplies them by the last slab doubling's measured ratio, 1.7 before
// one is measured), so the choice is the smallest light field found that reaches the
// target. Slabs stop being tried once a slab doubling gained less than `min_slab_gain`
// (a thin stack: they cost pages and register nothing new, and gain less with more
// cameras). A camera doubling predicted to stay short of the target (its parent's error
// 1 - SSIM divided as the doubling before divided it) is skipped, not built.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "vtklfc/core/lightfield/depth_render.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/vtk/lightfield_build.h"

namespace lfc::scene {

struct FitOptions {
  double target_ssim = 0.98;       ///< mean frame SSIM over the views
  bool object = false;             ///< the target is on the object SSIM instead
  std::uint32_t first_cameras = 64;
  std::uint32_t max_cameras = 4096;  ///< the size cap (cameras)
  int views = 6;                     ///< views between cameras per step
  /// Each step's light field: this spec with the step's camera count. Its viewport is the
  /// views' too, its default view their fov and distance.
  LightFieldSpec spec = [] {
    LightFieldSpec s;
    s.viewport_width = s.viewport_height = 320;
    return s;
  }();
  double aperture = 1.5;             ///< in mean camera spacings
  MapperKind mapper = MapperKind::Cpu;
  PageRenderOptions render;  ///< how the pages are rendered
  bool depth = true;  ///< depth-aware sampling (the scene must support it)
  DepthRenderOptions depth_options;
  int threads = 0;
  /// The most depth slabs a candidate may have; at most spec.slabs (or 0): the slabs are
  /// spec.slabs throughout and only the cameras are fitted.
  std::uint32_t max_slabs = 0;
  /// A slab doubling that raises the score by less than this stops the slab doublings.
  double min_slab_gain = 0.002;
};

struct FitStep {
  std::uint32_t cameras = 0, slabs = 1;
  double mean_ssim = 0, min_ssim = 0, mean_object = 0, min_object = 0;
  std::uint64_t pages = 0, stored_pages = 0, stored_bytes = 0, depth_bytes = 0;
  double build_seconds = 0;  ///< pages, fallback and depth layers
  bool reached = false;
  bool chosen = false;  ///< the fit's choice (exactly one step)
  /// Not built: a camera doubling predicted to stay short of the target by more than 0.02
  /// (its parent's error 1 - SSIM divided as the doubling before divided it); only cameras,
  /// slabs and predicted_ssim are set.
  bool skipped = false;
  double predicted_ssim = 0;  ///< the prediction (0: none), for built steps too
};

/// The step marked chosen.
const FitStep& chosen_step(const std::vector<FitStep>& steps);

/// Runs the fit; `log` gets each step as it finishes, in the order tried. The choice is the
/// step that reached the target, else the best-scoring step built (when the caps come
/// first, the skipped step predicted best is built at the end); its light field, built,
/// is moved into `chosen` if given.
std::vector<FitStep> fit_light_field(std::shared_ptr<VolumeScene> scene, const FitOptions& o,
                                     const std::function<void(const FitStep&)>& log = {},
                                     RenderedLightField* chosen = nullptr);

}  // namespace lfc::scene
