// lfcvr-view: the Qt viewer (`lfcvr view` runs it). A separate program so that the command
// line links no Qt (README "Architecture") and runs where no Qt libraries are installed.
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>
#include <QApplication>
#include <QSurfaceFormat>

#include "app/cli/size_option.h"
#include "app/cli/spacing_option.h"
#include "app/viewer/frame_widget.h"
#include "app/viewer/viewer_window.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/depth_slab.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/transfer_function.h"

// Last: Xlib defines macros (None, Always) that the headers above use as names.
#include <X11/Xlib.h>


int main(int argc, char** argv) {
  lfcvr::viewer::ViewerOptions o;
  std::string size = "960x540", spacing;
  bool no_hud = false;
  CLI::App app{"lfcvr view: the light-field-cached volume viewer (Qt)"};
  app.add_option("stack", o.load.path, "multi-page TIFF or folder of slices to open");
  app.add_option("--size", size,
                 "render resolution WxH, fixed (the light field is chosen for it); without it "
                 "the resolution follows the window")
      ->capture_default_str()
      ->check(lfcvr::vtkcli::size_validator(16));
  app.add_option("--cameras,-n", o.session.cameras, "light-field cameras")
      ->check(CLI::Range(3u, 100000u))
      ->capture_default_str();
  app.add_option("--slabs", o.session.slabs,
                 "depth slabs per camera (1 to 8): sharper views between cameras of thick "
                 "translucent stacks, up to N times the pages (CPU light-field renderer)")
      ->check(CLI::Range(1u, lfc::kMaxDepthSlabs))
      ->capture_default_str();
  app.add_option("--strategy", o.session.strategy, "caching strategy: " + lfc::strategy_help())
      ->capture_default_str();
  app.add_option("--budget", o.session.budget, "upload budget per frame: 64pages, 4MB or 2ms")
      ->capture_default_str();
  app.add_option("--cache-size", o.session.cache_size, "page cache: 512MB, 2GB")->capture_default_str();
  app.add_option("--backend", o.session.backend, "light-field backend: auto, cpu, cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  app.add_option("--mapper", o.session.mapper, "VTK ray caster: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  app.add_option("--lod", o.session.preview_lod, "preview level of detail")
      ->check(CLI::Range(1.0, 16.0))
      ->capture_default_str();
  app.add_option("--lf", o.load.light_field,
                 "light-field store to start from (lfcvr lightfield build, e.g. with "
                 "--target-ssim --max-slabs 8): its cameras, slabs and pages, when built for "
                 "this stack and look")
      ->check(CLI::ExistingDirectory);
  app.add_option("--preset", o.load.preset, "transfer function preset")
      ->check(CLI::IsMember(lfc::scene::preset_names()))
      ->capture_default_str();
  app.add_option("--channel", o.load.channel, "hyperstack channel")->check(CLI::NonNegativeNumber);
  app.add_option("--time", o.load.time, "hyperstack time point")->check(CLI::NonNegativeNumber);
  app.add_flag("--composite", o.load.composite,
               "show the channels together (up to 4: red, green, blue, grey), as Fiji's composite");
  lfcvr::add_spacing_option(&app, spacing);
  app.add_option("--idle-slice", o.idle_slice_ms, "longest idle call, ms (keeps the window responsive)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--play", o.play, "replay this navigation trace (JSON) once the stack is open")
      ->check(CLI::ExistingFile);
  app.add_option("--play-rate", o.play_rate, "replay pace: 1 the trace's own, 0 every frame at once")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--play-delay", o.play_delay_s, "seconds at rest after loading before the replay")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--baseline", o.baseline, "after the replay, replay it with VTK full resolution");
  app.add_option("--record", o.record, "record the navigation into this trace file, written on quit");
  app.add_option("--screenshot", o.screenshot, "PNG of the last frame, written on quit");
  app.add_option("--window-shot", o.window_shot, "PNG of the whole window, written on quit");
  app.add_option("--compare", o.compare, "folder for 'compare this view' of the last view, on quit");
  app.add_flag("--quit", o.quit, "quit after the replay (or after the first full-resolution frame)");
  app.add_option("--quit-after", o.quit_after_s, "with --quit and no --play: stay this many seconds")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_flag("--no-hud", no_hud, "start with the HUD hidden");
  app.add_flag("--sources", o.sources, "start in the source-colour view");
  app.add_flag("--no-dialogs", [&o](std::int64_t) { o.dialogs = false; },
               "errors on stderr instead of message boxes (scripts)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  lfcvr::vtkcli::parse_size(size, o.session.width, o.session.height);
  // Without --size the render resolution follows the window; with it, it stays fixed.
  o.follow_window = app.count("--size") == 0;
  o.hud = !no_hud;
  try {
    if (!spacing.empty()) o.load.spacing = lfc::io::parse_spacing(spacing);
    lfc::make_strategy(o.session.strategy);
    if (!o.load.light_field.empty() && o.load.path.empty())
      throw lfc::Error("--lf " + o.load.light_field +
                       ": a store is opened with its stack (lfcvr view STACK --lf STORE)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfcvr view: error: %s\n", e.what());
    return 1;
  }
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) {
    std::fprintf(stderr,
                 "lfcvr view: error: no display (DISPLAY is not set). Run it on a desktop, under "
                 "xvfb-run for scripts, or use the headless `lfcvr session`.\n");
    return 1;
  }
  // Qt aborts the process when it cannot reach the display: say which one, and exit.
  if (Display* x = XOpenDisplay(display)) {
    XCloseDisplay(x);
  } else {
    std::fprintf(stderr, "lfcvr view: error: cannot open the X display '%s'\n", display);
    return 1;
  }
  QSurfaceFormat::setDefaultFormat(lfcvr::viewer::FrameWidget::surface_format());
  QApplication qapp(argc, argv);
  QApplication::setApplicationName("lfcvr");
  lfcvr::viewer::ViewerWindow window(o);
  window.show();
  const int rc = QApplication::exec();
  return rc != 0 ? rc : window.exit_code();
}
