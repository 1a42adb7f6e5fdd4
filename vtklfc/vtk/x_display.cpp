#include "vtklfc/vtk/x_display.h"

#include <cstdlib>

#include <X11/Xlib.h>

#include "vtklfc/core/error.h"

namespace lfc::scene {

bool x_display_available(std::string* why) {
  const char* name = std::getenv("DISPLAY");
  if (!name || !*name) {
    if (why) *why = "DISPLAY is not set";
    return false;
  }
  Display* display = XOpenDisplay(name);
  if (!display) {
    if (why) *why = std::string("cannot open X display '") + name + "'";
    return false;
  }
  XCloseDisplay(display);
  return true;
}

void require_x_display() {
  std::string why;
  if (x_display_available(&why)) return;
  throw Error("no X display for rendering (" + why +
              "). VTK here renders through X only, even offscreen; run under a virtual "
              "server, e.g. `xvfb-run -a -s '-screen 0 1280x1024x24' lfcvr ...`");
}

}  // namespace lfc::scene
