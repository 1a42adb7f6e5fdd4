// The views the engine refuses, with a message a user can act on: parameters that are not
// finite or out of range, and an eye inside the volume (no camera of the light field sees
// what such an eye sees, and the volume renderer's near plane would cut the volume).
#pragma once

#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/view.h"

namespace lfc::engine {

/// Throws lfc::Error naming the first problem of `view` for light field `lf`.
void check_view(const LightField& lf, const ViewParams& view);

}  // namespace lfc::engine
