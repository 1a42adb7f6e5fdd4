// What ray sampling and page testing need of a view: the rendering pinhole, the focal
// plane depth t_F and the aperture radius r in world units. ViewParams (scene-free) becomes
// RenderParams for one light field and viewport.
#pragma once

#include "vtklfc/core/view.h"

namespace lfc {

class LightField;

struct RenderParams {
  PinholeCamera camera;
  /// t_F: the focal plane F is perpendicular to camera.forward at this depth (world units).
  float focal_depth = 1.f;
  /// r: cameras with |u_k - p_i| < r contribute with tent weights; 0 = nearest camera only.
  float aperture_radius = 0.f;
  /// Depth-aware sampling (README "Depth-aware sampling"): fixed-point steps from the
  /// focal plane to each candidate's depth layer, where it has one; 0 = the focal plane.
  int depth_iterations = kDefaultDepthIterations;
  static constexpr int kDefaultDepthIterations = 3;
};

/// Smallest focal depth, in bounding radii: a focus at or beyond the eye is clamped to
/// just in front of it (the focal plane cannot lie behind the viewer).
constexpr double kMinFocalDepth = 0.01;

/// t_F = (distance - focus) * R (at least kMinFocalDepth * R), r = aperture * mean spacing.
RenderParams make_render_params(const ViewParams& view, const LightField& lf, int width,
                                int height);

}  // namespace lfc
