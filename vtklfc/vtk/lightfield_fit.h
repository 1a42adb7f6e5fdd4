// A light field fitted to the scene (issue 14, item 3): instead of a fixed camera count,
// the count that reaches a target SSIM on views between cameras. Doubles the cameras from
// a first count, builds each light field through VTK with its depth layers, scores
// depth-aware frames of several views between its cameras against VTK full resolution,
// and stops at the first count whose mean SSIM reaches the target, or at the cap.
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
};

struct FitStep {
  std::uint32_t cameras = 0;
  double mean_ssim = 0, min_ssim = 0, mean_object = 0, min_object = 0;
  std::uint64_t pages = 0, stored_pages = 0, stored_bytes = 0, depth_bytes = 0;
  double build_seconds = 0;  ///< pages, fallback and depth layers
  bool reached = false;
};

/// Runs the fit; `log` gets each step as it finishes. The last step is the choice (reached
/// or the cap). The light field of the last step, built, is moved into `chosen` if given.
std::vector<FitStep> fit_light_field(std::shared_ptr<VolumeScene> scene, const FitOptions& o,
                                     const std::function<void(const FitStep&)>& log = {},
                                     RenderedLightField* chosen = nullptr);

}  // namespace lfc::scene
