// `lfcvr bench pipeline`: the whole pipeline on one machine, side by side in one run. A
// z-stack is loaded, its light field built through VTK (or read from a store), and every
// frame of a navigation trace is rendered three ways: the VTK full-resolution frame (the
// reference), the VTK fast preview at several levels of detail, and the light-field frame at
// several apertures, through the engine's light-field backend (vtklfc/engine: CUDA when the
// binary has it and a device is present, else the CPU) with a cache that holds every stored
// page, each loaded the first time a view reads it (outside the timed render). Each frame's
// preview and light-field renderings are scored by SSIM against the full-resolution frame
// of the same view. Output: frames.csv (one row per frame and setting), summary.md and
// summary.json (per setting: median / p95 time, mean / min SSIM, mean object SSIM over the
// object's footprint, speed-up over full resolution) and speed_vs_accuracy.svg (DESIGN.md §4: time
// per frame against mean SSIM).
//
// Timing: all settings of a frame are rendered one after the other (side by side), each
// setting `--repeat` times with the frame's median kept, after `--warmup` untimed renders
// of every setting; VTK times are Render() plus the RGBA read-back (which waits for the
// GPU), light-field times the ray sampling plus the composition until the frame is in host
// memory. Summaries are over the trace's frames.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/depth_option.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/core/view.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/scene_store.h"
#include "vtklfc/io/svg_chart.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/lightfield_views.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/page_renderer.h"
#include "vtklfc/vtk/vtk_volume_renderer.h"

namespace lfcvr {

namespace {

using namespace vtkcli;
namespace fs = std::filesystem;

// ------------------------------------------------------------------ arguments

struct PipelineArgs {
  StackArgs stack;
  std::string lf_dir;
  std::uint32_t cameras = 256;
  std::uint32_t slabs = 1;
  std::string save_lf;
  std::string trace;
  int frames = 36;
  std::string size = "1280x720";
  std::vector<double> apertures{0.0, 1.5, 3.0};
  std::vector<double> lods{2.0, 4.0, 8.0};
  std::string mapper = "gpu";
  std::string views;  // between | as-is; empty: between for a generated trace, as-is for a file
  std::string lf_renderer = "auto";
  int repeat = 3;
  int warmup = 2;
  int threads = 0;
  std::uint32_t depth_factor = lfc::engine::EngineSettings{}.depth_factor;
  bool images = false;
  std::string out;
};

// ------------------------------------------------------------------ trace and views

/// The default trace: one turn around the stack in `frames` frames at 25 frames/s, the
/// elevation swinging between 10 and 60 degrees (two periods), so that the views cover the
/// sides and the top, at the default distance and field of view.
lfc::Trace default_trace(int frames) {
  lfc::TraceSpec spec;
  spec.kind = "orbit";
  spec.frames = frames;
  spec.fps = 25.0;
  spec.speed = 360.0 * spec.fps / frames;
  lfc::Trace t = lfc::generate_trace(spec);
  for (int i = 0; i < frames; ++i)
    t.frames[i].view.elevation_deg = 35.0 + 25.0 * std::sin(4.0 * M_PI * i / frames);
  t.name = "orbit with elevation changes";
  t.generator = "lfcvr bench pipeline: orbit of 360 degrees in " + std::to_string(frames) +
                " frames, elevation 35 + 25 sin(4 pi i / frames)";
  lfc::validate_trace(t, "default trace");
  return t;
}

/// Where the eye's line from C meets U (sphere) or its foot on the camera plane.
glm::dvec3 eye_on_surface(const lfc::LightField& lf, const glm::dvec3& eye) {
  const lfc::SurfaceU& u = lf.surface();
  const glm::dvec3 c(u.centre);
  if (lf.parameterization() == lfc::Parameterization::Spherical) {
    const glm::dvec3 d = eye - c;
    const double n = glm::length(d);
    return n > 0.0 ? c + double(u.radius) * d / n : c;
  }
  const glm::dvec3 n(u.normal);
  return eye - glm::dot(eye - c, n) * n;
}

struct FrameView {
  lfc::ViewParams view;
  double eye_to_nearest = 0.0;  ///< eye (on U) to its nearest camera, mean camera spacings
};

/// The trace's views; with `between`, each eye moves to the point between cameras (a vertex
/// of their Voronoi diagram on U) nearest to it, keeping the frame's distance, fov, focus.
std::vector<FrameView> frame_views(const lfc::Trace& trace, const lfc::LightField& lf,
                                   bool between) {
  std::vector<FrameView> out;
  const glm::dvec3 c = lf.bounds().center();
  const double R = lf.bounding_radius();
  const double spacing = lf.mean_spacing() > 0.0 ? lf.mean_spacing() : 1.0;
  for (const lfc::TraceFrame& f : trace.frames) {
    FrameView fv;
    fv.view = f.view;
    const glm::dvec3 eye =
        c + f.view.distance * R * lfc::orbit_direction(f.view.azimuth_deg, f.view.elevation_deg);
    double d = 0.0;
    if (between && lf.camera_count() >= 3) {
      const glm::dvec3 p = lfc::scene::point_between_cameras(lf, eye, &d);
      fv.view = lfc::scene::view_from_eye(lf, p, f.view);
      fv.view.distance = f.view.distance;
    } else {
      lf.index().nearest(eye_on_surface(lf, eye), &d);
    }
    fv.eye_to_nearest = d / spacing;
    out.push_back(fv);
  }
  return out;
}

/// The default trace with views between cameras, all distinct: consecutive frames of the
/// orbit often share their nearest point between cameras (a few degrees apart on U), so the
/// path is sampled 8 times more densely, its distinct points between cameras are kept in
/// path order and `frames` of them are taken evenly along it (repeating some only when the
/// path passes fewer). `trace` receives the views as rendered, at 25 frames/s.
std::vector<FrameView> distinct_views_between(const lfc::LightField& lf, int frames,
                                              lfc::Trace& trace) {
  const lfc::Trace dense = default_trace(frames * 8);
  const std::vector<FrameView> all = frame_views(dense, lf, true);
  std::vector<FrameView> unique;
  for (const FrameView& fv : all) {
    const glm::dvec3 d = lfc::orbit_direction(fv.view.azimuth_deg, fv.view.elevation_deg);
    bool seen = false;
    for (const FrameView& u : unique)
      seen = seen ||
             glm::length(d - lfc::orbit_direction(u.view.azimuth_deg, u.view.elevation_deg)) < 1e-6;
    if (!seen) unique.push_back(fv);
  }
  std::vector<FrameView> out;
  trace = default_trace(frames);
  for (int i = 0; i < frames; ++i) {
    out.push_back(unique[std::size_t(i) * unique.size() / std::size_t(frames)]);
    trace.frames[i].view = out.back().view;
  }
  trace.name = "orbit with elevation changes, between cameras";
  trace.generator += "; each view moved to a distinct point between light-field cameras";
  return out;
}

// ------------------------------------------------------------------ results

struct Setting {
  std::string method;   ///< "vtk-full", "vtk-preview", "light-field"
  std::string setting;  ///< "full", "lod 2", "aperture 1.5"
  double value = 0.0;   ///< lod or aperture (0 for full)
  std::vector<double> ms, device_ms, ssim, ssim_object, missing;
};

double p95(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t rank = std::size_t(std::ceil(0.95 * double(v.size())));
  return v[std::min(v.size(), std::max<std::size_t>(rank, 1)) - 1];
}
double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}
double minimum(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string fmt_g(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// "full", "lod 2", "a=1.5": point labels of the chart.
std::string short_name(const Setting& s) {
  return s.method == "light-field" ? "a=" + fmt_g(s.value) : s.setting;
}

struct Summary {
  std::string label;
  double median_ms = 0, p95_ms = 0, median_device_ms = -1, speedup = 0, device_speedup = 0;
  double mean_ssim = 0, min_ssim = 0, mean_ssim_object = 0, mean_missing = 0;
};

std::vector<Summary> summarize(const std::vector<Setting>& settings) {
  std::vector<Summary> out;
  const double full = median(settings.front().ms);
  for (const Setting& s : settings) {
    Summary m;
    m.label = s.method + " " + s.setting;
    m.median_ms = median(s.ms);
    m.p95_ms = p95(s.ms);
    if (!s.device_ms.empty()) {
      m.median_device_ms = median(s.device_ms);
      m.device_speedup = m.median_device_ms > 0 ? full / m.median_device_ms : 0.0;
    }
    m.speedup = m.median_ms > 0 ? full / m.median_ms : 0.0;
    m.mean_ssim = mean(s.ssim);
    m.min_ssim = minimum(s.ssim);
    m.mean_ssim_object = mean(s.ssim_object);
    m.mean_missing = mean(s.missing);
    out.push_back(m);
  }
  return out;
}

lfc::io::Chart speed_accuracy_chart(const std::vector<Setting>& settings,
                                    const std::vector<Summary>& sums, const std::string& title) {
  lfc::io::Chart c;
  c.title = title;
  c.x_label = "time per frame, ms (median over the trace)";
  c.log_x = true;
  c.y_label = "mean SSIM vs VTK full resolution";
  c.width = 1100;
  c.height = 650;
  struct Group {
    const char* method;
    const char* name;
    bool device;
  } groups[] = {{"vtk-full", "VTK full resolution", false},
                {"vtk-preview", "VTK preview (LOD)", false},
                {"light-field", "light field (frame in host memory)", false},
                {"light-field", "light field (GPU events)", true}};
  for (const Group& g : groups) {
    lfc::io::ChartSeries s;
    s.name = g.name;
    s.style = lfc::io::SeriesStyle::LineAndPoints;
    for (std::size_t i = 0; i < settings.size(); ++i) {
      if (settings[i].method != g.method) continue;
      const double ms = g.device ? sums[i].median_device_ms : sums[i].median_ms;
      if (!(ms > 0.0)) continue;
      s.x.push_back(ms);
      s.y.push_back(sums[i].mean_ssim);
      // The GPU-event points sit just left of the host-frame points: short labels.
      const std::string t = fmt(ms, ms < 10 ? 2 : 1);
      s.point_labels.push_back(g.device ? t : short_name(settings[i]) + ": " + t + " ms");
    }
    if (!s.x.empty()) c.series.push_back(std::move(s));
  }
  // Room on the right for the point labels (a log axis: in decades).
  double lo = 1e300, hi = -1e300;
  for (const auto& s : c.series)
    for (double x : s.x) lo = std::min(lo, std::log10(x)), hi = std::max(hi, std::log10(x));
  if (lo <= hi) {
    const double span = std::max(hi - lo, 0.5);
    c.x_range = std::make_pair(std::pow(10.0, lo - 0.05 * span), std::pow(10.0, hi + 0.35 * span));
  }
  return c;
}

// ------------------------------------------------------------------ run

void run_pipeline(PipelineArgs& a) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  const auto mapper = lfc::scene::parse_mapper(a.mapper);
  const glm::vec3 background(0.f);
  // The output folder first: a bad one is refused before the (long) build.
  {
    std::error_code ec;
    const fs::path out(a.out);
    const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
    if (fs::exists(out, ec) && !fs::is_directory(out, ec))
      throw lfc::Error(a.out + ": exists and is not a folder");
    if (!fs::is_directory(parent, ec))
      throw lfc::Error(a.out + ": the folder '" + parent.string() + "' does not exist");
    fs::create_directories(out, ec);
    if (ec) throw lfc::Error(a.out + ": cannot create the folder: " + ec.message());
    if (a.images) fs::create_directories(out / "images", ec);
  }
  if (!a.save_lf.empty() && !a.lf_dir.empty())
    throw lfc::Error("--save-lf writes a light field this run builds; it cannot be used with --lf");

  {
    const auto names = lfc::engine::backend_names();
    if (a.lf_renderer == "cuda" && std::find(names.begin(), names.end(), "cuda") == names.end())
      throw lfc::Error("--lf-renderer cuda: this lfcvr is built without CUDA");
  }

  auto scene = load_scene(a.stack);
  lfc::scene::OffscreenRenderer vtk(scene, mapper);
  const std::string gl = vtk.opengl_renderer();
  const std::string gl_name = gl.empty() ? "unknown" : gl;
  const std::string vtk_desc =
      mapper == lfc::scene::MapperKind::Gpu
          ? "vtkGPUVolumeRayCastMapper (OpenGL: " + gl_name + ")"
          : "vtkFixedPointVolumeRayCastMapper (CPU; OpenGL " + gl_name + " only shows it)";
  std::printf("VTK frames: %s\n", vtk_desc.c_str());

  // 1. The light field: built through VTK, or read from a store made for this stack.
  lfc::LightField lf;
  lfc::PageStore pages;
  lfc::FallbackLightField fallback;
  nlohmann::json build_json;
  if (!a.lf_dir.empty()) {
    const auto t0 = Clock::now();
    lfc::io::StoredLightField d =
        lfc::io::read_light_field_store(a.lf_dir, lfc::scene::store_expectation(*scene));
    const double s = since(t0);
    lf = std::move(d.light_field);
    pages = std::move(d.pages);
    fallback = std::move(d.fallback);
    std::printf("light field: read %s in %.2f s\n", a.lf_dir.c_str(), s);
    build_json = {{"source", a.lf_dir}, {"read_seconds", s}};
  } else {
    lfc::LightFieldSpec spec;
    spec.camera_count = a.cameras;
    spec.viewport_width = w;
    spec.viewport_height = h;
    spec.slabs = a.slabs;
    lfc::LightField geometry = lfc::build_light_field(scene->volume().grid(), spec);
    const std::uint32_t n = geometry.camera_count();
    std::printf("building %u cameras, %u pages of %u x %u through VTK (%s mapper)\n", n,
                geometry.layout().page_count(), geometry.page_size(), geometry.page_size(),
                a.mapper.c_str());
    ProgressPrinter printer(a.stack.quiet);
    InterruptGuard interrupt;
    const auto t0 = Clock::now();
    lfc::scene::RenderedLightField built = lfc::scene::render_light_field(
        scene, std::move(geometry), mapper, {},
        [&](lfc::scene::BuildStage st, const lfc::scene::PageRenderProgress& p) {
          return printer(st == lfc::scene::BuildStage::Fallback ? "fallback images" : "pages", p);
        });
    const double total = since(t0);
    if (!built.complete()) throw lfc::Cancelled();
    const auto& pr = built.page_result;
    const auto& fr = built.fallback_result;
    std::printf(
        "build (%s mapper): total %.2f s = fallback %.2f s (%u images, %.2f ms each) + pages "
        "%.2f s (%" PRIu64 " VTK renders, %.2f ms per camera image, %.3f ms per page of %" PRIu64
        ", %" PRIu64 " non-empty); VTK render + read-back %.0f %% of it\n",
        a.mapper.c_str(), total, fr.seconds, n, 1e3 * fr.seconds / n, pr.seconds, pr.renders,
        1e3 * pr.seconds / n, 1e3 * pr.seconds / std::max<double>(1.0, double(pr.pages)), pr.pages,
        pr.stored, 100.0 * (pr.render_seconds + fr.render_seconds) / std::max(1e-9, total));
    build_json = {{"source", "built"},
                  {"mapper", a.mapper},
                  {"total_seconds", total},
                  {"fallback_seconds", fr.seconds},
                  {"pages_seconds", pr.seconds},
                  {"vtk_renders", pr.renders + fr.renders},
                  {"ms_per_camera_image", 1e3 * pr.seconds / n},
                  {"ms_per_fallback_image", 1e3 * fr.seconds / n},
                  {"ms_per_page", 1e3 * pr.seconds / std::max<double>(1.0, double(pr.pages))},
                  {"vtk_render_seconds", pr.render_seconds + fr.render_seconds}};
    lf = std::move(built.lf);
    pages = std::move(built.pages);
    fallback = std::move(built.fallback);
    if (!a.save_lf.empty()) {
      lfc::io::write_light_field_store(a.save_lf, lf, pages, fallback,
                                       lfc::scene::store_metadata(*scene), true);
      std::printf("wrote %s\n", a.save_lf.c_str());
    }
  }
  if (!fallback.complete())
    std::fprintf(stderr, "lfcvr: warning: the fallback light field is incomplete\n");
  print_shape(lf, pages.stored_count(), pages.empty_count(), pages.missing_count(),
              fallback.bytes(), scene->volume().grid().unit);

  // 2. The light-field renderer: the engine's backend (CUDA when built in and a device
  // answers, else the CPU), seeded with the store and a cache that holds all of it; no
  // preview, no idle rendering: every pixel is the light field's.
  lfc::engine::EngineSettings es;
  es.width = w;
  es.height = h;
  es.backend = a.lf_renderer;
  es.threads = a.threads;
  es.depth_factor = a.depth_factor;
  es.strategy = "lru";
  es.preview = lfc::engine::PreviewMode::Never;
  const std::uint64_t page_bytes = std::uint64_t(lf.page_size()) * lf.page_size() * 4u;
  es.cache_bytes = std::max<std::uint64_t>(page_bytes, pages.stored_count() * page_bytes);
  es.upload_budget = lfc::Budget::pages(double(lf.layout().page_count()));
  const std::uint32_t stored_pages = pages.stored_count();
  const std::size_t stored_bytes = pages.stored_bytes();       // the engine takes the store
  lfc::scene::VtkVolumeRenderer engine_vr(scene, lf, mapper);  // unused: nothing to render
  lfc::engine::Engine engine(lf, engine_vr, es, &pages, &fallback);
  {
    const lfc::engine::IdleResult layers = engine.complete_fallback();
    if (engine.depth_layers())
      std::printf("depth layers: %" PRIu64 " rendered in %.2f s, %.2f MB (depth-aware sampling)\n",
                  layers.depth_images, layers.wall_ms / 1e3,
                  double(engine.fallback().depth().bytes()) / 1e6);
    else
      std::printf("depth layers: none (%s)\n", engine.depth_note().c_str());
  }
  if (!engine.backend_note().empty())
    std::printf("light field on the CPU: %s\n", engine.backend_note().c_str());
  const std::string lf_desc = engine.backend().description() + "; all " +
                              std::to_string(stored_pages) +
                              " stored pages in the cache, each loaded the first time a view "
                              "reads it (not timed)";
  std::printf("light-field frames: %s\n", lf_desc.c_str());
  double engine_time = 0.0;
  // One light-field frame: the cache step (loads, not timed), then render + compose.
  const auto lf_frame = [&](const lfc::ViewParams& v) {
    engine_time += 1e-3;
    const lfc::engine::FrameResult& r = engine.frame(v, engine_time);
    return r;
  };

  // 3. The trace and its views.
  const std::string views = a.views.empty() ? (a.trace.empty() ? "between" : "as-is") : a.views;
  lfc::Trace trace;
  std::vector<FrameView> fviews;
  if (a.trace.empty() && views == "between" && lf.camera_count() >= 3) {
    fviews = distinct_views_between(lf, a.frames, trace);
  } else {
    trace = a.trace.empty() ? default_trace(a.frames) : lfc::read_trace(a.trace);
    fviews = frame_views(trace, lf, views == "between");
    for (std::size_t i = 0; i < fviews.size(); ++i) trace.frames[i].view = fviews[i].view;
  }
  // The views as rendered, so that another run (or another renderer) can replay them.
  lfc::write_trace(a.out + "/trace.json", trace);
  std::printf("trace: %s, %zu frames; views %s\n", trace.name.c_str(), fviews.size(),
              views == "between" ? "moved between light-field cameras" : "as recorded");
  {
    ServableViews servable(lf);  // refuses before the first frame, warns once per kind
    for (std::size_t f = 0; f < fviews.size(); ++f)
      for (double ap : a.apertures) {
        lfc::ViewParams v = fviews[f].view;
        v.aperture = ap;
        servable.check(v, "frame " + std::to_string(f) + ", aperture " + fmt_g(ap));
      }
    servable.print_warnings();
  }

  std::vector<Setting> settings;
  settings.push_back({"vtk-full", "full", 0.0, {}, {}, {}, {}, {}});
  for (double lod : a.lods)
    settings.push_back({"vtk-preview", "lod " + fmt_g(lod), lod, {}, {}, {}, {}, {}});
  for (double ap : a.apertures)
    settings.push_back({"light-field", "aperture " + fmt_g(ap), ap, {}, {}, {}, {}, {}});

  const auto with_aperture = [](lfc::ViewParams v, double ap) {
    v.aperture = ap;
    return v;
  };
  // Warm-up: volume upload, shader compilation, downsampled copies, device buffers.
  {
    const lfc::PinholeCamera pin = lfc::make_pinhole(fviews[0].view, scene->bounds(), w, h);
    for (int i = 0; i < a.warmup; ++i) {
      vtk.render(pin, lfc::scene::RenderQuality::full());
      for (double lod : a.lods) vtk.render(pin, lfc::scene::RenderQuality::preview(lod));
      for (double ap : a.apertures) lf_frame(with_aperture(fviews[0].view, ap));
    }
  }

  lfc::io::CsvTable csv({"frame", "time_s", "azimuth", "elevation", "distance", "fov",
                         "eye_to_nearest_spacings", "method", "setting", "lod_or_aperture", "ms",
                         "device_ms", "ssim", "ssim_object", "missing_fraction", "backend"});
  InterruptGuard interrupt;
  for (std::size_t f = 0; f < fviews.size(); ++f) {
    if (g_interrupted) throw lfc::Cancelled();
    const lfc::ViewParams& view = fviews[f].view;
    const lfc::PinholeCamera pin = lfc::make_pinhole(view, scene->bounds(), w, h);
    std::string line;
    const auto add_row = [&](const Setting& s, double ms, double dev_ms, double ssim,
                             double ssim_object, double miss, const std::string& who) {
      csv.row()
          .add(std::uint64_t(f))
          .add(trace.frames[f].time_s)
          .add(view.azimuth_deg)
          .add(view.elevation_deg)
          .add(view.distance)
          .add(view.fov_deg)
          .add(fviews[f].eye_to_nearest)
          .add(s.method)
          .add(s.setting)
          .add(s.value)
          .add(ms)
          .add(dev_ms >= 0 ? lfc::io::csv_number(dev_ms) : std::string())
          .add(ssim)
          .add(ssim_object)
          .add(miss)
          .add(who);
    };
    std::size_t si = 0;
    // Full resolution: the reference of this view.
    lfc::ImageRGBA8 reference;
    {
      Setting& s = settings[si++];
      std::vector<double> t;
      for (int r = 0; r < a.repeat; ++r) {
        reference = vtk.render(pin, lfc::scene::RenderQuality::full());
        t.push_back(1e3 * vtk.last_render_seconds());
      }
      s.ms.push_back(median(t));
      s.ssim.push_back(1.0);
      s.ssim_object.push_back(1.0);
      add_row(s, s.ms.back(), -1, 1.0, 1.0, 0.0, "vtk");
      line += "full " + fmt(s.ms.back(), 2) + " ms";
      if (a.images && f == 0)
        lfc::io::write_png(a.out + "/images/frame0_vtk_full.png",
                           lfc::scene::over_background(reference, 0, 0, 0));
    }
    for (double lod : a.lods) {
      Setting& s = settings[si++];
      std::vector<double> t;
      lfc::ImageRGBA8 img;
      for (int r = 0; r < a.repeat; ++r) {
        img = vtk.render(pin, lfc::scene::RenderQuality::preview(lod));
        t.push_back(1e3 * vtk.last_render_seconds());
      }
      const lfc::SsimResult q = lfc::ssim(img, reference, background);
      s.ms.push_back(median(t));
      s.ssim.push_back(q.mean);
      s.ssim_object.push_back(q.object_mean);
      add_row(s, s.ms.back(), -1, q.mean, q.object_mean, 0.0, "vtk");
      line += "; lod " + fmt_g(lod) + " " + fmt(s.ms.back(), 2) + " ms (" + fmt(q.mean, 3) + "/" +
              fmt(q.object_mean, 3) + ")";
      if (a.images && f == 0)
        lfc::io::write_png(a.out + "/images/frame0_vtk_lod" + fmt_g(lod) + ".png",
                           lfc::scene::over_background(img, 0, 0, 0));
    }
    for (double ap : a.apertures) {
      Setting& s = settings[si++];
      std::vector<double> t;
      const lfc::ViewParams v = with_aperture(view, ap);
      double missing = 0.0;
      for (int r = 0; r < a.repeat; ++r) {
        const lfc::engine::FrameResult& fr = lf_frame(v);
        t.push_back(fr.light_field_ms + fr.compose_ms);
        missing = fr.missing_fraction;
      }
      const lfc::ImageRGBA8& colour = engine.composed().colour;
      const lfc::SsimResult q = lfc::ssim(colour, reference, background);
      s.ms.push_back(median(t));
      s.ssim.push_back(q.mean);
      s.ssim_object.push_back(q.object_mean);
      s.missing.push_back(missing);
      add_row(s, s.ms.back(), -1.0, q.mean, q.object_mean, s.missing.back(),
              engine.backend().name());
      line += "; LF a" + fmt_g(ap) + " " + fmt(s.ms.back(), 2) + " ms (" + fmt(q.mean, 3) + "/" +
              fmt(q.object_mean, 3) + ")";
      if (a.images && f == 0)
        lfc::io::write_png(a.out + "/images/frame0_lf_a" + fmt_g(ap) + ".png",
                           lfc::scene::over_background(colour, 0, 0, 0));
    }
    if (!a.stack.quiet)
      std::printf("frame %zu/%zu az %.1f el %.1f: %s\n", f + 1, fviews.size(), view.azimuth_deg,
                  view.elevation_deg, line.c_str());
    std::fflush(stdout);
  }

  // 4. Summaries, chart, files.
  const std::vector<Summary> sums = summarize(settings);
  const lfc::VolumeGrid& g = scene->volume().grid();
  char shape[128];
  std::snprintf(shape, sizeof shape, "%" PRId64 " x %" PRId64 " x %" PRId64 " %s", g.nx, g.ny, g.nz,
                lfc::to_string(scene->volume().type()));
  double nearest_mean = 0.0;
  for (const FrameView& fv : fviews) nearest_mean += fv.eye_to_nearest;
  nearest_mean /= double(fviews.size());
  const std::string stack_name = fs::path(a.stack.stack).filename().string();

  nlohmann::json j;
  j["stack"] = {{"path", a.stack.stack}, {"shape", shape}};
  j["frame_size"] = {{"width", w}, {"height", h}};
  j["vtk"] = vtk_desc;
  j["light_field_renderer"] = lf_desc;
  j["light_field"] = {
      {"cameras", lf.camera_count()}, {"pages", lf.layout().page_count()},
      {"stored_pages", stored_pages}, {"page_size", lf.page_size()},
      {"texel", lf.texel_size()},     {"stored_mib", double(stored_bytes) / (1 << 20)},
      {"build", build_json}};
  j["trace"] = {{"name", trace.name},
                {"frames", fviews.size()},
                {"views", views},
                {"mean_eye_to_nearest_spacings", nearest_mean}};
  j["timing"] = {{"repeat", a.repeat},
                 {"warmup", a.warmup},
                 {"note",
                  "per frame: median of repeat renders; summary: over the frames; VTK: Render() + "
                  "RGBA read-back; light field: ray sampling and composition until the frame is "
                  "in host memory"}};
  j["ssim"] = lfc::ssim_variant({}, background);
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Summary& m = sums[i];
    nlohmann::json r = {{"method", settings[i].method}, {"setting", settings[i].setting},
                        {"median_ms", m.median_ms},     {"p95_ms", m.p95_ms},
                        {"speedup_vs_full", m.speedup}, {"mean_ssim", m.mean_ssim},
                        {"min_ssim", m.min_ssim},       {"mean_ssim_object", m.mean_ssim_object}};
    if (m.median_device_ms >= 0) {
      r["median_device_ms"] = m.median_device_ms;
      r["device_speedup_vs_full"] = m.device_speedup;
    }
    if (settings[i].method == "light-field") r["mean_missing_fraction"] = m.mean_missing;
    rows.push_back(r);
  }
  j["methods"] = rows;

  std::ostringstream md;
  md << "# lfcvr bench pipeline: " << stack_name << "\n\n";
  md << "- stack: `" << a.stack.stack << "` (" << shape << "), frames " << w << " x " << h << "\n";
  md << "- VTK frames: " << vtk_desc << "\n";
  md << "- light field: " << lf.camera_count() << " cameras, " << stored_pages
     << " stored pages of " << lf.page_size() << " x " << lf.page_size() << " ("
     << fmt(double(stored_bytes) / (1 << 20), 1) << " MiB); "
     << (a.lf_dir.empty()
             ? "built in " + fmt(build_json["total_seconds"].get<double>(), 2) + " s (" +
                   fmt(build_json["ms_per_camera_image"].get<double>(), 2) + " ms per camera image)"
             : "read from " + a.lf_dir)
     << "\n";
  md << "- light-field frames: " << lf_desc << "\n";
  md << "- trace: " << trace.name << ", " << fviews.size() << " frames, views " << views
     << " (eye to nearest camera: " << fmt(nearest_mean, 2) << " spacings on average)\n";
  md << "- timing: per frame the median of " << a.repeat << " renders after " << a.warmup
     << " warm-up renders of every setting; below, over the frames\n";
  md << "- SSIM: " << lfc::ssim_variant({}, background) << "\n\n";
  md << "| method | setting | median ms | p95 ms | GPU ms (events) | speed-up vs full | mean "
        "SSIM | min SSIM | mean object SSIM |\n|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Summary& m = sums[i];
    md << "| " << settings[i].method << " | " << settings[i].setting << " | " << fmt(m.median_ms, 3)
       << " | " << fmt(m.p95_ms, 3) << " | "
       << (m.median_device_ms >= 0 ? fmt(m.median_device_ms, 3) : std::string("")) << " | "
       << fmt(m.speedup, 1) << "x"
       << (m.median_device_ms >= 0 ? " (" + fmt(m.device_speedup, 1) + "x)" : std::string(""))
       << " | " << fmt(m.mean_ssim, 4) << " | " << fmt(m.min_ssim, 4) << " | "
       << fmt(m.mean_ssim_object, 4) << " |\n";
  }

  const std::string out = a.out + "/";
  csv.write(out + "frames.csv");
  lfc::write_text_file(out + "summary.json", j.dump(2) + "\n");
  lfc::write_text_file(out + "summary.md", md.str());
  lfc::io::write_chart_svg(
      out + "speed_vs_accuracy.svg",
      speed_accuracy_chart(settings, sums,
                           "Speed vs accuracy: " + stack_name + " " + a.size + ", " +
                               std::to_string(fviews.size()) + " frames"));
  std::printf("wrote %sframes.csv, summary.md, summary.json, speed_vs_accuracy.svg, trace.json%s\n",
              out.c_str(), a.images ? ", images/" : "");

  // The table last.
  std::printf("\n%-12s %-13s %10s %10s %10s %9s %9s %9s %9s\n", "method", "setting", "median_ms",
              "p95_ms", "gpu_ms", "speedup", "mean_ssim", "min_ssim", "obj_ssim");
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Summary& m = sums[i];
    std::printf("%-12s %-13s %10.3f %10.3f %10s %8.1fx %9.4f %9.4f %9.4f\n",
                settings[i].method.c_str(), settings[i].setting.c_str(), m.median_ms, m.p95_ms,
                m.median_device_ms >= 0 ? fmt(m.median_device_ms, 3).c_str() : "-", m.speedup,
                m.mean_ssim, m.min_ssim, m.mean_ssim_object);
  }
}

}  // namespace

void add_bench_pipeline_command(CLI::App& app) {
  auto a = std::make_shared<PipelineArgs>();
  auto* cmd = bench_group(app)->add_subcommand(
      "pipeline",
      "Whole pipeline: VTK full-resolution and preview frames against light-field frames, "
      "time and SSIM per frame of a trace, side by side in one run");
  add_stack_options(cmd, a->stack);
  auto* lf_opt = cmd->add_option("--lf", a->lf_dir, "light-field store of this stack (else built)")
                     ->check(CLI::ExistingDirectory);
  cmd->add_option("--cameras,-n", a->cameras, "cameras of the light field built (no --lf)")
      ->check(CLI::Range(3u, 1000000u))
      ->capture_default_str()
      ->excludes(lf_opt);
  add_slabs_option(cmd, a->slabs, "depth slabs per camera of the light field built (1 to 8; no --lf)")
      ->excludes(lf_opt);
  cmd->add_option("--save-lf", a->save_lf, "also write the light field built to this store")
      ->excludes(lf_opt);
  auto* trace_opt =
      cmd->add_option("--trace", a->trace, "navigation trace (JSON; default: a generated orbit)")
          ->check(CLI::ExistingFile);
  cmd->add_option("--frames", a->frames, "frames of the generated orbit")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str()
      ->excludes(trace_opt);
  cmd->add_option("--views", a->views,
                  "between: move each eye between light-field cameras; as-is: the trace's views "
                  "(default: between for the generated orbit, as-is for --trace)")
      ->check(CLI::IsMember({"between", "as-is"}));
  cmd->add_option("--size", a->size, "frame size WxH (also the light field's resolution choice)")
      ->check(size_validator(16))
      ->capture_default_str();
  cmd->add_option("--apertures", a->apertures,
                  "light-field apertures, mean camera spacings (full is 3)")
      ->delimiter(',')
      ->check(CLI::Range(0.0, lfc::kFullAperture))
      ->capture_default_str();
  cmd->add_option("--lods", a->lods, "VTK preview levels of detail (1 to 16)")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 16.0))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster for the build and the frames: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--lf-renderer", a->lf_renderer,
                  "light-field renderer: auto (CUDA when available), cuda or cpu")
      ->check(CLI::IsMember({"auto", "cuda", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--repeat", a->repeat, "timed renders per frame and setting (median kept)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--warmup", a->warmup, "untimed renders of every setting before the trace")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  add_depth_factor_option(cmd, a->depth_factor,
                          "depth layers at 1/N resolution, rendered before the frames (0: none, "
                          "the focal plane)",
                          0u);
  cmd->add_option("--threads", a->threads, "CPU light-field renderer threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--images", a->images, "also write the first frame of every setting as PNGs");
  cmd->add_option("--out,-o", a->out, "output folder (created; its files are replaced)")
      ->required();
  cmd->callback([a] { run_pipeline(*a); });
}
LFCVR_COMMAND(add_bench_pipeline_command);

}  // namespace lfcvr
