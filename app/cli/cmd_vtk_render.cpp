// `lfcvr render --stack S --out FILE.png`: one volume rendering of a z-stack from an orbit
// view, at full resolution or as the fast preview, with either VTK ray caster, composited
// over a background colour and written atomically. Prints the render time; --repeat
// renders again to time warm frames (the first frame also uploads the volume and compiles
// shaders). Needs an X display (VTK here renders through X only): without one it stops
// with advice before loading anything.
#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "app/cli/spacing_option.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/view.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/zstack_reader.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/x_display.h"

namespace lfcvr {

namespace {

struct RenderArgs {
  std::string stack;
  std::int64_t channel = 0, time = 0;
  std::string spacing;  // --spacing X,Y,Z (empty: the file's)
  lfc::ViewParams view;
  std::string quality = "full";
  double lod = 0.0;  // 0: not given
  std::string size = "512x512";
  std::string mapper = "gpu";
  std::string preset = "green";
  std::string window;  // "LO,HI" or empty: percentile window
  std::string background = "0,0,0";
  std::string out;
  int repeat = 1;
  bool quiet = false;
};

// "WxH", 1..kMaxRenderSize each; empty string on success.
std::string parse_size(const std::string& s, int& w, int& h) {
  char x = 0, tail = 0;
  long long a = 0, b = 0;
  if (std::sscanf(s.c_str(), "%lld%c%lld%c", &a, &x, &b, &tail) != 3 || (x != 'x' && x != 'X'))
    return "expected an image size WxH such as 512x512, got '" + s + "'";
  if (a < 1 || b < 1 || a > lfc::scene::kMaxRenderSize || b > lfc::scene::kMaxRenderSize)
    return "image width and height must be between 1 and " +
           std::to_string(lfc::scene::kMaxRenderSize) + ", got '" + s + "'";
  w = int(a);
  h = int(b);
  return {};
}

// "R,G,B" in 0..1, or in 0..255 when any component is above 1, or "#rrggbb".
std::string parse_background(const std::string& s, double rgb[3]) {
  if (!s.empty() && s[0] == '#') {
    unsigned v = 0;
    char tail = 0;
    if (s.size() != 7 || std::sscanf(s.c_str() + 1, "%6x%c", &v, &tail) != 1)
      return "expected a colour #rrggbb, got '" + s + "'";
    rgb[0] = ((v >> 16) & 255) / 255.0;
    rgb[1] = ((v >> 8) & 255) / 255.0;
    rgb[2] = (v & 255) / 255.0;
    return {};
  }
  std::string t = s;
  std::replace(t.begin(), t.end(), ',', ' ');
  char tail = 0;
  if (std::sscanf(t.c_str(), "%lf %lf %lf %c", &rgb[0], &rgb[1], &rgb[2], &tail) != 3)
    return "expected a background colour R,G,B (0..1 or 0..255) or #rrggbb, got '" + s + "'";
  const bool bytes = rgb[0] > 1.0 || rgb[1] > 1.0 || rgb[2] > 1.0;
  for (int i = 0; i < 3; ++i) {
    if (!(rgb[i] >= 0.0) || rgb[i] > (bytes ? 255.0 : 1.0))
      return "background components must be in 0..1 (or 0..255), got '" + s + "'";
    if (bytes) rgb[i] /= 255.0;
  }
  return {};
}

// "LO,HI" with LO < HI.
std::string parse_window(const std::string& s, double& lo, double& hi) {
  std::string t = s;
  std::replace(t.begin(), t.end(), ',', ' ');
  char tail = 0;
  if (std::sscanf(t.c_str(), "%lf %lf %c", &lo, &hi, &tail) != 2)
    return "expected a value window LO,HI such as 100,4000, got '" + s + "'";
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi))
    return "the window needs LO < HI, got '" + s + "'";
  return {};
}

void run_render(const RenderArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  double bg[3];
  parse_background(a.background, bg);
  const lfc::scene::MapperKind mapper = lfc::scene::parse_mapper(a.mapper);
  const lfc::scene::Preset preset = lfc::scene::parse_preset(a.preset);
  if (a.lod != 0.0 && a.quality != "preview")
    throw lfc::Error("--lod sets the preview's level of detail: use it with --quality preview");
  const lfc::scene::RenderQuality quality =
      a.quality == "preview" ? lfc::scene::RenderQuality::preview(a.lod > 0 ? a.lod : 2.0)
                             : lfc::scene::RenderQuality::full();

  // Before the (possibly long) load: rendering needs a display.
  lfc::scene::require_x_display();

  lfc::io::ReadOptions opt;
  opt.channel = a.channel;
  opt.time = a.time;
  apply_spacing(a.spacing, opt);
  const auto t_load = std::chrono::steady_clock::now();
  // Progress only for loads that take a while, every 10 %; in place on a terminal.
  int last_tenth = -1;
  bool shown = false;
  const bool tty = isatty(fileno(stderr));
  opt.progress = [&](std::int64_t done, std::int64_t total) {
    const int tenth = int(10 * done / std::max<std::int64_t>(total, 1));
    if (a.quiet || tenth == last_tenth || (!shown && vtkcli::since(t_load) < 0.5)) return true;
    last_tenth = tenth;
    shown = true;
    std::fprintf(stderr, "%sloading %s: slice %" PRId64 "/%" PRId64 " (%.1f s)%s", tty ? "\r" : "",
                 a.stack.c_str(), done, total, vtkcli::since(t_load),
                 tty && done < total ? "" : "\n");
    return true;
  };
  lfc::io::StackInfo info;
  lfc::VolumePtr volume = lfc::io::read_stack(a.stack, opt, &info);
  const double load_s = vtkcli::since(t_load);
  if (!a.quiet) vtkcli::print_stack_notes(a.stack, info.notes);
  const lfc::VolumeGrid& g = volume->grid();

  lfc::scene::TransferFunction tf = lfc::scene::default_transfer_function(*volume, preset);
  if (!a.window.empty()) parse_window(a.window, tf.window.lo, tf.window.hi);
  auto scene = std::make_shared<lfc::scene::VolumeScene>(volume, tf);
  if (!a.quiet)
    std::printf("stack %s: %" PRId64 " x %" PRId64 " x %" PRId64
                " %s, spacing %g x %g x %g %s, loaded in %.2f s; window [%g, %g]%s\n",
                a.stack.c_str(), g.nx, g.ny, g.nz, lfc::to_string(volume->type()), g.spacing.x,
                g.spacing.y, g.spacing.z, g.unit.c_str(), load_s, tf.window.lo, tf.window.hi,
                a.window.empty() ? " (0.5-99.8 percentile)" : "");

  lfc::scene::OffscreenRenderer renderer(scene, mapper);
  const lfc::PinholeCamera camera = lfc::make_pinhole(a.view, scene->bounds(), w, h);
  lfc::ImageRGBA8 image;
  std::vector<double> times;
  for (int i = 0; i < a.repeat; ++i) {
    image = renderer.render(camera, quality);
    times.push_back(renderer.last_render_seconds());
  }
  lfc::io::write_png(a.out, lfc::scene::over_background(image, bg[0], bg[1], bg[2]));

  std::printf("wrote %s: %d x %d, %s mapper, %s quality", a.out.c_str(), w, h, a.mapper.c_str(),
              a.quality.c_str());
  if (a.quality == "preview") std::printf(" (lod %g)", quality.image_sample_distance);
  std::printf("\nrender time: first frame %.3f s (includes volume upload and setup)", times[0]);
  if (times.size() > 1) {
    double sum = 0, lo = times[1], hi = times[1];
    for (std::size_t i = 1; i < times.size(); ++i) {
      sum += times[i];
      lo = std::min(lo, times[i]);
      hi = std::max(hi, times[i]);
    }
    std::printf(", then %.3f s mean over %zu frames (%.3f - %.3f)", sum / double(times.size() - 1),
                times.size() - 1, lo, hi);
  }
  std::printf("\n");
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand(
      "render", "Volume-render a z-stack from an orbit view into a PNG (needs an X display)");
  cmd->add_option("--stack,-s", args->stack, "multi-page TIFF, or a folder of single-slice TIFFs")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--channel,-c", args->channel, "channel to render")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--time,-t", args->time, "time point (frame)")->check(CLI::NonNegativeNumber);
  add_spacing_option(cmd, args->spacing);
  cmd->add_option("--azimuth", args->view.azimuth_deg, "degrees around the stack (z) axis")
      ->check(CLI::Range(-3600.0, 3600.0));
  cmd->add_option("--elevation", args->view.elevation_deg,
                  "degrees above the xy plane (90 looks down the stack)")
      ->check(CLI::Range(-90.0, 90.0));
  cmd->add_option("--distance", args->view.distance,
                  "eye to volume centre, in bounding radii (default 3)")
      ->check(CLI::Range(0.05, 1000.0));
  cmd->add_option("--fov", args->view.fov_deg, "vertical field of view, degrees (default 30)")
      ->check(CLI::Range(0.1, 170.0));
  cmd->add_option("--quality", args->quality, "full (default) or preview")
      ->check(CLI::IsMember({"full", "preview"}));
  cmd->add_option("--lod", args->lod,
                  "preview level of detail: ray spacing in pixels and step factor (default 2)")
      ->check(CLI::Range(1.0, 16.0));
  cmd->add_option("--size", args->size, "image size WxH (default 512x512)")
      ->check(CLI::Validator(
          [](std::string& s) {
            int w, h;
            return parse_size(s, w, h);
          },
          "WxH"));
  cmd->add_option("--mapper", args->mapper,
                  "gpu: VTK's GPU ray caster (default); cpu: the fixed-point CPU ray caster")
      ->check(CLI::IsMember({"gpu", "cpu"}));
  cmd->add_option("--preset", args->preset,
                  "transfer function: green (default), grey, fire, em (inverted grey)")
      ->check(CLI::IsMember(lfc::scene::preset_names()));
  cmd->add_option("--window", args->window,
                  "value window LO,HI (default: 0.5 - 99.8 percentile of the stack)")
      ->check(CLI::Validator(
          [](std::string& s) {
            double lo, hi;
            return parse_window(s, lo, hi);
          },
          "LO,HI"));
  cmd->add_option("--background", args->background,
                  "background colour R,G,B in 0..1 (or 0..255), or #rrggbb (default black)")
      ->check(CLI::Validator(
          [](std::string& s) {
            double rgb[3];
            return parse_background(s, rgb);
          },
          "R,G,B"));
  cmd->add_option("--repeat", args->repeat, "render N times and report warm-frame times")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--out,-o", args->out, "output PNG (written atomically)")
      ->required()
      ->check(vtkcli::png_validator());
  cmd->add_flag("--quiet", args->quiet, "no progress or stack summary");
  cmd->callback([args] { run_render(*args); });
}
LFCVR_COMMAND(add_render_command);

}  // namespace lfcvr
