// Pieces that the VTK-area commands share (`lfcvr lightfield ...`, `lfcvr bench pipeline`):
// argument parsing and validators (sizes, colours, residency, PNG and output paths, view
// options), loading a stack into a VolumeScene with the usual options, Ctrl-C as a clean
// cancel, page-rendering progress lines, the printed shape of a light field and the check of
// the views a command will render (lfc::check_view_servable). Header
// only, because the command files are the only translation units of their area.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "app/cli/interrupt.h"
#include "app/cli/size_option.h"
#include "app/cli/spacing_option.h"
#include "vtklfc/core/compositor/compositor.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/view_check.h"
#include "vtklfc/core/stats.h"
#include "vtklfc/core/view.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/page_renderer.h"
#include "vtklfc/vtk/stack_scene.h"
#include "vtklfc/vtk/x_display.h"

namespace lfcvr::vtkcli {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ------------------------------------------------------------------ argument parsing

// "R,G,B" in 0..1 (or 0..255 when any is above 1).
inline std::string parse_rgb(const std::string& s, glm::vec3& out) {
  double v[3];
  char extra = 0;
  if (std::sscanf(s.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &extra) != 3)
    return "expected a colour R,G,B such as 0,0,0 or 255,255,255, got '" + s + "'";
  const bool bytes = v[0] > 1.0 || v[1] > 1.0 || v[2] > 1.0;
  for (double& c : v) {
    if (!(c >= 0.0) || c > (bytes ? 255.0 : 1.0))
      return "colour components must be in 0..1 (or 0..255), got '" + s + "'";
    if (bytes) c /= 255.0;
  }
  out = glm::vec3(float(v[0]), float(v[1]), float(v[2]));
  return {};
}

// "all", "none" or a fraction in [0, 1].
inline std::string parse_resident(const std::string& s, double& f) {
  if (s == "all") return f = 1.0, std::string();
  if (s == "none") return f = 0.0, std::string();
  char extra = 0;
  if (std::sscanf(s.c_str(), "%lf%c", &f, &extra) != 1 || !(f >= 0.0 && f <= 1.0))
    return "expected all, none or a fraction 0..1 of the stored pages, got '" + s + "'";
  return {};
}

// A PNG path in an existing folder.
inline std::string check_png(const std::string& s) {
  const std::filesystem::path p(s);
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".png") return "expected a .png file name, got '" + s + "'";
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    return "the folder '" + dir.string() + "' does not exist";
  return {};
}
inline CLI::Validator png_validator() {
  return CLI::Validator([](std::string& s) { return check_png(s); }, "FILE.png");
}

// A file in an existing folder.
inline CLI::Validator out_file_validator(const char* what) {
  return CLI::Validator(
      [](std::string& s) {
        const std::filesystem::path p(s);
        const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
        std::error_code ec;
        if (!std::filesystem::is_directory(dir, ec))
          return "the folder '" + dir.string() + "' does not exist";
        return std::string();
      },
      what);
}

inline void add_view_options(CLI::App* cmd, lfc::ViewParams& v) {
  cmd->add_option("--azimuth", v.azimuth_deg, "view: degrees around the stack (z) axis")
      ->check(CLI::Range(-3600.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--elevation", v.elevation_deg, "view: degrees above the xy plane")
      ->check(CLI::Range(-90.0, 90.0))
      ->capture_default_str();
  cmd->add_option("--fov", v.fov_deg, "view: vertical field of view, degrees")
      ->check(CLI::Range(0.1, 170.0))
      ->capture_default_str();
}

// ------------------------------------------------------------------ stack and scene

struct StackArgs {
  std::string stack;
  std::int64_t channel = 0, time = 0;
  std::string spacing;  ///< --spacing X,Y,Z (empty: the file's)
  std::string preset = "green";
  bool quiet = false;
};

// `required` false: --stack may be left out (a command with another mode, e.g. report
// --compare, which then checks the stack itself).
inline void add_stack_options(CLI::App* cmd, StackArgs& a, bool required = true) {
  auto* stack =
      cmd->add_option("--stack,-s", a.stack, "multi-page TIFF, or a folder of single-slice TIFFs");
  if (required) stack->required()->check(CLI::ExistingPath);
  cmd->add_option("--channel,-c", a.channel, "channel")->check(CLI::NonNegativeNumber);
  cmd->add_option("--time,-t", a.time, "time point (frame)")->check(CLI::NonNegativeNumber);
  add_spacing_option(cmd, a.spacing);
  cmd->add_option("--preset", a.preset, "transfer function: green, grey, fire, em")
      ->check(CLI::IsMember(lfc::scene::preset_names()))
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", a.quiet, "no progress lines");
}

// What `lfcvr info` notes about a stack (uncalibrated, no z spacing, a flat stack, ignored
// tags), one line each on stderr: worth saying on every load, since it can change what the
// user is looking at.
inline void print_stack_notes(const std::string& path, const std::vector<std::string>& notes) {
  for (const std::string& n : notes)
    std::fprintf(stderr, "note: %s: %s\n", path.c_str(), n.c_str());
}

// `read`: how the stack is read (empty: lfc::io::read_stack).
inline std::shared_ptr<lfc::scene::VolumeScene> load_scene(
    const StackArgs& a, const lfc::scene::StackReadFn& read = {}) {
  lfc::scene::require_x_display();  // before a possibly long load
  double seconds = 0.0;
  lfc::scene::StackSceneOptions load;
  load.path = a.stack;
  load.channel = a.channel;
  load.time = a.time;
  load.preset = a.preset;
  load.read = read;
  if (!a.spacing.empty()) load.spacing = lfc::io::parse_spacing(a.spacing);
  std::vector<std::string> notes;
  auto scene = lfc::scene::load_stack_scene(load, &seconds, &notes);
  const lfc::VolumeGrid& g = scene->volume().grid();
  if (!a.quiet) print_stack_notes(a.stack, notes);
  if (!a.quiet)
    std::printf("stack %s: %" PRId64 " x %" PRId64 " x %" PRId64
                " %s, spacing %g x %g x %g %s, loaded in %.2f s; transfer function %s\n",
                a.stack.c_str(), g.nx, g.ny, g.nz, lfc::to_string(scene->volume().type()),
                g.spacing.x, g.spacing.y, g.spacing.z, g.unit.c_str(), seconds,
                lfc::scene::describe(scene->transfer_function()).c_str());
  return scene;
}

// ------------------------------------------------------------------ progress, Ctrl-C

/// `--whole-box`: camera images over the volume's whole box instead of the part the
/// transfer function can show (LightFieldSpec::content).
inline void add_whole_box_flag(CLI::App* cmd, bool& whole_box) {
  cmd->add_flag("--whole-box", whole_box,
                "camera images cover the volume's whole box (default: only the part the "
                "transfer function can show, found from the voxels)");
}

/// What the scene can show, for LightFieldSpec::content (none with whole_box), saying how
/// much of the box that is.
inline std::optional<lfc::Box> content_window(const lfc::scene::VolumeScene& scene,
                                              bool whole_box, bool quiet) {
  if (whole_box) return std::nullopt;
  const auto t0 = Clock::now();
  const lfc::Box box = scene.bounds(), c = scene.content_bounds();
  if (quiet) return c;
  auto volume = [](const lfc::Box& b) {
    const glm::dvec3 s = b.size();
    return std::max(s.x, 1e-300) * std::max(s.y, 1e-300) * std::max(s.z, 1e-300);
  };
  std::printf("content: (%.4g, %.4g, %.4g) to (%.4g, %.4g, %.4g), %.1f %% of the box (%.2f s)\n",
              c.lo.x, c.lo.y, c.lo.z, c.hi.x, c.hi.y, c.hi.z, 100.0 * volume(c) / volume(box),
              std::chrono::duration<double>(Clock::now() - t0).count());
  return c;
}

/// `--spread-blend LO,HI` (fractions of full scale, 0 <= LO < HI <= 1) or "off", as the
/// compositor's SpreadBlend in byte units.
inline lfc::SpreadBlend parse_spread_blend(const std::string& s) {
  lfc::SpreadBlend b;
  if (s == "off") {
    b.lo = b.hi = 0.f;
    return b;
  }
  double lo = 0.0, hi = 0.0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%lf,%lf%c", &lo, &hi, &tail) != 2 || !(lo >= 0.0) || !(hi > lo) ||
      hi > 1.0)
    throw lfc::Error("spread blend '" + s + "': expected LO,HI with 0 <= LO < HI <= 1, or off");
  b.lo = float(lo * 255.0);
  b.hi = float(hi * 255.0);
  return b;
}

// Progress lines at most every half second, in place on a terminal.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet), tty_(isatty(fileno(stderr))) {}
  bool operator()(const char* what, const lfc::scene::PageRenderProgress& p) {
    if (g_interrupted) return false;
    const bool last = p.pages_done == p.pages_total;
    if (quiet_ || (!last && since(last_) < 0.5)) return true;
    last_ = Clock::now();
    std::fprintf(stderr, "%s%s: %" PRIu64 "/%" PRIu64 " (%.0f/s, %.1f s, ETA %.1f s)%s",
                 tty_ ? "\r" : "", what, p.pages_done, p.pages_total, p.pages_per_second(),
                 p.seconds, p.eta_seconds(), tty_ && !last ? "   " : "\n");
    std::fflush(stderr);
    return true;
  }

 private:
  bool quiet_, tty_;
  Clock::time_point last_ = Clock::now() - std::chrono::seconds(1);
};

// ------------------------------------------------------------------ shape printing

inline std::string mib(double bytes) {
  char buf[64];
  if (bytes < 1024.0 * 1024.0)
    std::snprintf(buf, sizeof buf, "%.1f KiB", bytes / 1024.0);
  else
    std::snprintf(buf, sizeof buf, "%.1f MiB", bytes / (1024.0 * 1024.0));
  return buf;
}

inline void print_shape(const lfc::LightField& lf, std::uint64_t stored, std::uint64_t empty,
                        std::uint64_t missing, std::uint64_t fallback_bytes,
                        const std::string& unit) {
  std::uint32_t wmin = ~0u, wmax = 0, hmin = ~0u, hmax = 0;
  std::vector<std::uint32_t> ws, hs;
  for (const lfc::LFCamera& c : lf.cameras()) {
    wmin = std::min(wmin, c.width);
    wmax = std::max(wmax, c.width);
    hmin = std::min(hmin, c.height);
    hmax = std::max(hmax, c.height);
    ws.push_back(c.width);
    hs.push_back(c.height);
  }
  std::nth_element(ws.begin(), ws.begin() + ws.size() / 2, ws.end());
  std::nth_element(hs.begin(), hs.begin() + hs.size() / 2, hs.end());
  const double R = lf.bounding_radius();
  std::printf("light field: %s, %u cameras, texel %.4g %s", lfc::to_string(lf.parameterization()),
              lf.camera_count(), lf.texel_size(), unit.c_str());
  if (lf.parameterization() == lfc::Parameterization::Spherical)
    std::printf(", sphere U radius %.4g (%.3g bounding radii)\n", double(lf.surface().radius),
                double(lf.surface().radius) / R);
  else
    std::printf(", camera plane %.4g from the centre\n",
                glm::dot(glm::dvec3(lf.surface().centre) - lf.bounds().center(),
                         -glm::dvec3(lf.surface().normal)));
  std::printf("camera images: %u x %u texels typical (%u..%u x %u..%u), pages %u x %u\n",
              ws[ws.size() / 2], hs[hs.size() / 2], wmin, wmax, hmin, hmax, lf.page_size(),
              lf.page_size());
  const double pb = double(lf.page_size()) * lf.page_size() * 4.0;
  std::printf("pages: %u, non-empty %" PRIu64 ", empty %" PRIu64 ", missing %" PRIu64
              "; %s of texels (%.1f %% of all pages)\n",
              lf.layout().page_count(), stored, empty, missing, mib(double(stored) * pb).c_str(),
              100.0 * double(stored) / std::max(1.0, double(lf.layout().page_count())));
  std::printf("fallback: factor %u, %s\n", lf.fallback_factor(),
              mib(double(fallback_bytes)).c_str());
  const lfc::LayoutStats& st = lf.stats();
  std::printf("layout: mean camera spacing %.4g %s", st.mean_spacing, unit.c_str());
  if (lf.parameterization() == lfc::Parameterization::Spherical)
    std::printf(" (%.3g deg)",
                2.0 * std::asin(std::min(1.0, st.mean_spacing / (2.0 * lf.surface().radius))) *
                    180.0 / M_PI);
  std::printf(
      ", uniformity %.3f (largest / smallest nearest-neighbour spacing), "
      "covering radius <= %.4g (%.2f spacings)\n",
      st.uniformity(), lf.covering_radius_bound(),
      st.mean_spacing > 0 ? lf.covering_radius_bound() / st.mean_spacing : 0.0);
}

// ------------------------------------------------------------------ servable views

/// The views of one command checked with lfc::check_view_servable: the first error is
/// thrown as lfc::Error("<where>: <reason>") (so nothing is rendered), each kind of
/// warning is printed to stderr once, with the number of views it concerns.
class ServableViews {
 public:
  /// `lf` must outlive this object.
  explicit ServableViews(const lfc::LightField& lf) : lf_(lf) {}
  ServableViews(lfc::LightField&&) = delete;  // a temporary would dangle

  void check(const lfc::ViewParams& view, const std::string& where) {
    ++views_;
    for (const lfc::ViewProblem& p :
         lfc::require_servable(lfc::check_view_servable(lf_, view), where)) {
      auto it = std::find_if(warnings_.begin(), warnings_.end(),
                             [&](const Seen& s) { return s.kind == p.kind; });
      if (it == warnings_.end())
        warnings_.push_back({p.kind, where + ": " + p.message, 1});
      else
        ++it->count;
    }
  }
  /// Prints the warnings (stderr, "lfcvr: warning: ..."); returns how many kinds there were.
  std::size_t print_warnings() const {
    for (const Seen& s : warnings_) {
      std::fprintf(stderr, "lfcvr: warning: %s", s.first.c_str());
      if (views_ > 1) std::fprintf(stderr, " (%d of %d views)", s.count, views_);
      std::fprintf(stderr, "\n");
    }
    return warnings_.size();
  }

 private:
  struct Seen {
    std::string kind, first;
    int count = 0;
  };
  const lfc::LightField& lf_;
  std::vector<Seen> warnings_;
  int views_ = 0;
};

using lfc::median;  // the upper median (vtklfc/core/stats.h)

}  // namespace lfcvr::vtkcli
