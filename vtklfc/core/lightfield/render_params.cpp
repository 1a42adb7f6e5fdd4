#include "vtklfc/core/lightfield/render_params.h"

#include <algorithm>
#include <cmath>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"

namespace lfc {

RenderParams make_render_params(const ViewParams& view, const LightField& lf, int width,
                                int height) {
  LFC_CHECK_MSG(std::isfinite(view.distance) && std::isfinite(view.focus) &&
                    std::isfinite(view.aperture) && std::isfinite(view.azimuth_deg) &&
                    std::isfinite(view.elevation_deg),
                "view parameters are not finite");
  LFC_CHECK_MSG(view.distance > 0.0, "view distance " << view.distance);
  RenderParams p;
  p.camera = make_pinhole(view, lf.bounds(), width, height);
  const double radius = lf.bounding_radius();
  p.focal_depth = float(std::max(view.distance - view.focus, kMinFocalDepth) * radius);
  p.aperture_radius = float(lf.aperture_radius(view.aperture));
  return p;
}

}  // namespace lfc
