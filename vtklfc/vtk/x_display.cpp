#include "vtklfc/vtk/x_display.h"

#include <cstdlib>
#include <mutex>

#include <X11/Xlib.h>

#include "vtklfc/core/error.h"

namespace lfc::scene {

namespace {
// The first successful probe keeps its connection open for the life of the process. An X
// server started without -noreset (xvfb-run's default) resets whenever its last client
// disconnects and refuses connections meanwhile; closing the probe, or a render window,
// could then make the next render window's XOpenDisplay fail, and VTK aborts the process.
// One idle connection keeps the server from ever reaching zero clients.
std::mutex probe_mutex;
Display* kept_display = nullptr;
std::string kept_display_name;
}  // namespace

bool x_display_available(std::string* why) {
  const char* name = std::getenv("DISPLAY");
  if (!name || !*name) {
    if (why) *why = "DISPLAY is not set";
    return false;
  }
  std::lock_guard<std::mutex> lock(probe_mutex);
  if (kept_display && kept_display_name == name) return true;
  Display* display = XOpenDisplay(name);
  if (!display) {
    if (why) *why = std::string("cannot open X display '") + name + "'";
    return false;
  }
  if (kept_display) XCloseDisplay(kept_display);
  kept_display = display;
  kept_display_name = name;
  return true;
}

void require_x_display() {
  std::string why;
  if (x_display_available(&why)) return;
  throw Error("no X display for rendering (" + why +
              "). VTK here renders through X only, even offscreen; run under a virtual "
              "server, e.g. `xvfb-run -a -s '-screen 0 1280x1024x24 -noreset' lfcvr ...`");
}

}  // namespace lfc::scene
