// VTK 9.1 on Debian is built for X only (no EGL, no OSMesa): a render window, even an
// offscreen one, needs an X server, and without one VTK aborts the process. Renderers call
// require_x_display() first so that a missing display is an lfc::Error with advice instead.
#pragma once

#include <string>

namespace lfc::scene {

/// True when an X display can be opened ($DISPLAY set and the server answers); otherwise
/// false with the reason in `why` (if given).
bool x_display_available(std::string* why = nullptr);

/// Throws lfc::Error explaining how to run under Xvfb when no X display can be opened.
void require_x_display();

}  // namespace lfc::scene
