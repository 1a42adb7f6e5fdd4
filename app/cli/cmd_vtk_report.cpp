// `lfcvr report`: the SSIM comparison report. On the same views of every trace and the
// same idle clock (a model clock of pages per frame, reproducible), it measures VTK full
// resolution (the reference), VTK previews at several levels of detail, the light field
// alone (every page rendered, all resident) and the LFCVR loop of the engine
// (lfc::engine::run_session: cache, strategy, idle-time page rendering, compositor) for
// each strategy and several idle budgets; every frame is scored by SSIM against the
// reference of its view. The main trace feeds the speed-against-accuracy chart and the
// camera sweep (what the scene needs); the failure traces feed the stability section.
//
// Output goes to a temporary folder beside --out, renamed into place when complete, so
// Ctrl-C or an error leaves no half-written report. A method that fails is recorded with
// its reason and the rest is still measured and reported.
#include <sys/utsname.h>
#include <unistd.h>

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <new>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/report_model.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/session.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/vtk_volume_renderer.h"

#include "lfc_git_describe.h"  // generated at build time: LFC_GIT_DESCRIBE

namespace lfcvr {

namespace {

using namespace vtkcli;
namespace fs = std::filesystem;
namespace le = lfc::engine;
using report::FrameScore;
using report::Method;
using report::TraceResult;

struct ReportArgs {
  StackArgs stack;
  std::vector<std::string> traces;
  std::vector<std::string> compare;
  std::string size = "640x360";
  std::uint32_t cameras = 256;
  std::vector<std::uint32_t> camera_sweep{16, 32, 64, 128};
  std::uint32_t few_cameras = 16;
  int frames = 60;
  int failure_frames = 50;
  double fps = 25.0;
  std::vector<std::string> failures{"jumps", "reversal", "fast-spin", "zoom-in", "poles", "focus-far"};
  std::vector<double> lods{2.0, 4.0};
  std::vector<std::string> strategies{"on-demand", "lru", "perspective-dr", "probability"};
  std::string idle = "32pages";
  std::vector<std::string> idle_sweep{"8pages", "128pages"};
  std::string budget = "64pages";
  std::string cache_size = "256MB";
  std::string backend = "auto";
  std::string mapper = "gpu";
  int threads = 0;
  bool save_frames = false;
  std::string out;
};

std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// ------------------------------------------------------------------ traces

struct TraceJob {
  lfc::Trace trace;
  std::string name, description, source;
  bool main = false;
};

/// The failure traces by name: what breaks each method, on `frames` frames.
TraceJob failure_trace(const std::string& name, int frames, double fps) {
  lfc::TraceSpec s;
  s.frames = frames;
  s.fps = fps;
  std::string what;
  if (name == "jumps") {
    s.kind = "jumps";
    s.dwell = 0.4;
    what = "discontinuous jumps to far views (nothing predicted, nothing cached there)";
  } else if (name == "reversal") {
    s.kind = "reversal";
    s.speed = 90.0;
    what = "an orbit at 90 deg/s that reverses (the prediction points the wrong way)";
  } else if (name == "fast-spin") {
    s.kind = "orbit";
    s.speed = 360.0;
    what = "a spin at 360 deg/s, beyond what the idle budget renders";
  } else if (name == "zoom-in") {
    s.kind = "zoom-in";
    s.zoom_factor = 2.5;
    what = "a zoom from 3 to 1.2 bounding radii, past the light field's resolution";
  } else if (name == "poles") {
    s.kind = "orbit";
    s.start.elevation_deg = 84.0;
    s.speed = 60.0;
    what = "an orbit at elevation 84 deg, next to the pole of the camera sphere";
  } else if (name == "focus-far") {
    s.kind = "focus-sweep";
    s.start.aperture = 1.5;
    s.focus_min = -2.0;
    s.focus_max = 1.0;
    what = "aperture 1.5 with the focal plane swept from -2 to 1 bounding radii, far off the volume";
  } else {
    throw lfc::Error("--failures: unknown failure trace '" + name +
                     "' (jumps, reversal, fast-spin, zoom-in, poles, focus-far, or none)");
  }
  TraceJob j;
  j.trace = lfc::generate_trace(s);
  j.name = name;
  j.description = what;
  j.source = j.trace.generator;
  return j;
}

std::vector<TraceJob> trace_jobs(const ReportArgs& a) {
  std::vector<TraceJob> jobs;
  if (a.traces.empty()) {
    TraceJob m;
    m.trace = le::default_session_trace(a.frames, a.fps);
    m.name = "main";
    m.description = "the default session: an orbit at 30 deg/s with the elevation swinging, and "
                    "two 2-second rests";
    m.source = "lfcvr session's default trace, " + std::to_string(a.frames) + " moving frames at " +
               fmt_g(a.fps) + " fps";
    jobs.push_back(std::move(m));
  }
  for (std::size_t i = 0; i < a.traces.size(); ++i) {
    TraceJob t;
    t.trace = lfc::read_trace(a.traces[i]);  // names the file on error
    t.name = i == 0 ? "main" : "trace" + std::to_string(i) + "-" + fs::path(a.traces[i]).stem().string();
    t.description = "trace file " + a.traces[i] + (t.trace.name.empty() ? "" : " (" + t.trace.name + ")");
    t.source = a.traces[i];
    jobs.push_back(std::move(t));
  }
  jobs.front().main = true;
  for (const std::string& f : a.failures)
    if (f != "none") jobs.push_back(failure_trace(f, a.failure_frames, a.fps));
  for (TraceJob& j : jobs) lfc::validate_trace(j.trace, j.source);
  return jobs;
}

// ------------------------------------------------------------------ output folder

/// The report is written into a temporary sibling of --out and renamed over it at the end;
/// destroyed before commit() (an error, Ctrl-C), the temporary folder is removed.
class StagedFolder {
 public:
  explicit StagedFolder(const std::string& out) : out_(fs::absolute(out).lexically_normal()) {
    if (out_.filename().empty()) out_ = out_.parent_path();
    std::error_code ec;
    if (!fs::is_directory(out_.parent_path(), ec))
      throw lfc::Error(out + ": the folder '" + out_.parent_path().string() + "' does not exist");
    if (fs::exists(out_, ec)) {
      if (!fs::is_directory(out_, ec)) throw lfc::Error(out + ": exists and is not a folder");
      const bool empty = fs::is_empty(out_, ec);
      if (!empty && !fs::exists(out_ / "report.html") && !fs::exists(out_ / "summary.json"))
        throw lfc::Error(out + ": exists and holds no earlier report; refusing to replace it");
    }
    temp_ = out_.parent_path() / (out_.filename().string() + ".tmp-" + std::to_string(::getpid()));
    fs::remove_all(temp_, ec);
    fs::create_directories(temp_ / "images", ec);
    if (ec) throw lfc::Error(temp_.string() + ": cannot create the folder: " + ec.message());
  }
  ~StagedFolder() {
    std::error_code ec;
    if (!committed_) fs::remove_all(temp_, ec);
  }
  std::string path(const std::string& rel = "") const { return (temp_ / rel).string(); }
  void commit() {
    std::error_code ec;
    const fs::path old = out_.parent_path() / (out_.filename().string() + ".old-" + std::to_string(::getpid()));
    if (fs::exists(out_, ec)) fs::rename(out_, old, ec);
    if (ec) throw lfc::Error(out_.string() + ": cannot move the earlier report aside: " + ec.message());
    fs::rename(temp_, out_, ec);
    if (ec) throw lfc::Error(out_.string() + ": cannot rename the new report into place: " + ec.message());
    committed_ = true;
    fs::remove_all(old, ec);
  }

 private:
  fs::path out_, temp_;
  bool committed_ = false;
};

// ------------------------------------------------------------------ the run

struct Progress {
  Clock::time_point start = Clock::now();
  std::size_t done = 0, total = 0;
  bool quiet = false;
  void begin(const std::string& what) {
    if (g_interrupted) throw lfc::Cancelled();
    if (!quiet)
      std::fprintf(stderr, "report [%zu/%zu, %.0f s]: %s\n", done + 1, total, since(start), what.c_str());
  }
  void end() { ++done; }
};

struct Runner {
  Runner(ReportArgs& args, std::shared_ptr<lfc::scene::VolumeScene> s, int width, int height,
         lfc::scene::MapperKind m, StagedFolder& folder, lfc::io::CsvTable& table, Progress& p)
      : a(args), scene(std::move(s)), w(width), h(height), mapper(m), out(folder), csv(table), progress(p) {}

  ReportArgs& a;
  std::shared_ptr<lfc::scene::VolumeScene> scene;
  int w = 0, h = 0;
  lfc::scene::MapperKind mapper{};
  const glm::vec3 background{0.f};
  StagedFolder& out;
  lfc::io::CsvTable& csv;
  Progress& progress;
  std::string backend_description, vtk_description;
  // The frame a method is at, so that a failure names it.
  std::size_t at_frame = 0, of_frames = 0;

  // The main light field, fully rendered: the light-field-alone method of every trace.
  lfc::scene::RenderedLightField built;
  bool built_ok = false;
  std::string build_failure;

  le::EngineSettings engine_settings(const lfc::Trace& t) const {
    le::EngineSettings es;
    es.width = w;
    es.height = h;
    es.backend = a.backend;
    es.upload_budget = lfc::Budget::parse(a.budget);
    es.cache_bytes = lfc::parse_byte_size(a.cache_size);
    es.preview_lod = a.lods.front();
    es.threads = a.threads;
    es.frame_rate = t.frame_rate;
    return es;
  }

  /// Scores `images` against `refs` into m.frames (which already hold the timings).
  void score(Method& m, const std::vector<lfc::ImageRGBA8>& images,
             const std::vector<lfc::ImageRGBA8>& refs, const TraceResult& t) {
    for (std::size_t i = 0; i < images.size(); ++i) {
      const lfc::SsimResult q = lfc::ssim(images[i], refs[i], background);
      m.frames[i].ssim = q.mean;
      m.frames[i].ssim_object = q.object_mean;
      if (a.save_frames) save_frame(t.name + "/" + m.id, i, images[i]);
    }
  }
  /// frames/<folder>/<i>.png, the premultiplied RGBA as scored (for the cross-check).
  void save_frame(const std::string& folder, std::size_t i, const lfc::ImageRGBA8& image) {
    const fs::path dir = out.path("frames/" + folder);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw lfc::Error(dir.string() + ": cannot create the folder: " + ec.message());
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.png", i);
    lfc::io::write_png((dir / name).string(), image);
  }

  struct Crop {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };
  static Crop object_crop(const lfc::ImageRGBA8& a, const lfc::ImageRGBA8& b, int margin) {
    Crop c{a.width, a.height, -1, -1};
    for (int y = 0; y < a.height; ++y)
      for (int x = 0; x < a.width; ++x) {
        const std::size_t i = 4 * (std::size_t(y) * std::size_t(a.width) + std::size_t(x)) + 3;
        if (a.pixels[i] == 0 && b.pixels[i] == 0) continue;
        c.x0 = std::min(c.x0, x), c.y0 = std::min(c.y0, y);
        c.x1 = std::max(c.x1, x + 1), c.y1 = std::max(c.y1, y + 1);
      }
    if (c.x1 < 0) return {0, 0, a.width, a.height};  // nothing to frame: the whole image
    return {std::max(0, c.x0 - margin), std::max(0, c.y0 - margin), std::min(a.width, c.x1 + margin),
            std::min(a.height, c.y1 + margin)};
  }
  static lfc::ImageRGBA8 crop(const lfc::ImageRGBA8& img, const Crop& c) {
    lfc::ImageRGBA8 out(c.x1 - c.x0, c.y1 - c.y0);
    for (int y = c.y0; y < c.y1; ++y)
      std::copy_n(&img.pixels[4 * (std::size_t(y) * std::size_t(img.width) + std::size_t(c.x0))],
                  4 * std::size_t(out.width), &out.pixels[4 * std::size_t(y - c.y0) * std::size_t(out.width)]);
    return out;
  }

  /// The worst frame's reference, image and SSIM map as PNGs under images/.
  void save_worst(Method& m, const std::vector<lfc::ImageRGBA8>& images,
                  const std::vector<lfc::ImageRGBA8>& refs, const TraceResult& t) {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < m.frames.size(); ++i)
      if (m.frames[i].ssim < m.frames[worst].ssim) worst = i;
    lfc::SsimOptions o;
    o.full_map = true;
    const lfc::ImageF& lum_a = lfc::luminance(images[worst], background);
    const lfc::SsimResult q = lfc::ssim(lum_a, lfc::luminance(refs[worst], background), o);
    lfc::ImageRGBA8 map(q.map.width, q.map.height);
    for (std::size_t i = 0; i < q.map.pixels.size(); ++i) {
      report::ssim_colour(q.map.pixels[i], &map.pixels[4 * i]);
      map.pixels[4 * i + 3] = 255;
    }
    // Cropped to the object (either image's alpha > 0) with a margin: a small object on
    // black would otherwise be a few pixels of a large black frame.
    const Crop c = object_crop(images[worst], refs[worst], 24);
    const std::string stem = "images/" + t.name + "_" + m.id + "_frame" + std::to_string(worst);
    lfc::io::write_png(out.path(stem + "_reference.png"), crop(lfc::scene::over_background(refs[worst], 0, 0, 0), c));
    lfc::io::write_png(out.path(stem + "_method.png"), crop(lfc::scene::over_background(images[worst], 0, 0, 0), c));
    lfc::io::write_png(out.path(stem + "_ssim.png"), crop(map, c));
    m.worst_images = {stem + "_reference.png", stem + "_method.png", stem + "_ssim.png"};
  }

  /// Runs one method; an error is recorded as its failure (Ctrl-C is not).
  template <typename Fn>
  void attempt(Method& m, const std::string& trace_name, Fn&& fn) {
    progress.begin(trace_name + ": " + m.label);
    at_frame = of_frames = 0;
    try {
      fn();
    } catch (const lfc::Cancelled&) {
      throw;
    } catch (const std::bad_alloc&) {
      m.failed = true;
      m.failure = "out of memory";
    } catch (const std::exception& e) {
      m.failed = true;
      m.failure = e.what();
    }
    if (m.failed && of_frames > 0)
      m.failure = "at frame " + std::to_string(at_frame) + " of " + std::to_string(of_frames) + ": " + m.failure;
    if (m.failed) {
      m.frames.clear();
      m.worst_images.clear();
      std::fprintf(stderr, "report: %s: %s failed: %s\n", trace_name.c_str(), m.label.c_str(),
                   m.failure.c_str());
    }
    progress.end();
  }

  void vtk_methods(TraceResult& t, const lfc::Trace& trace, lfc::scene::VtkVolumeRenderer& vr,
                   std::vector<lfc::ImageRGBA8>& refs) {
    Method full;
    full.id = "vtk-full";
    full.family = "vtk-full";
    full.label = "VTK full resolution (reference)";
    full.timing = "VTK render + RGBA read-back";
    attempt(full, t.name, [&] {
      of_frames = trace.frames.size();
      for (std::size_t i = 0; i < trace.frames.size(); ++i) {
        if (g_interrupted) throw lfc::Cancelled();
        at_frame = i;
        const auto t0 = Clock::now();
        refs.push_back(vr.render_full(trace.frames[i].view, w, h));
        FrameScore f;
        f.time_s = trace.frames[i].time_s;
        f.ms = 1e3 * since(t0);
        f.ssim = f.ssim_object = 1.0;
        f.full = 1.0;
        full.frames.push_back(f);
        if (a.save_frames) save_frame(t.name + "/reference", i, refs.back());
      }
    });
    t.methods.push_back(full);
    if (full.failed) {
      t.failed = true;
      t.failure = "the reference (VTK full resolution) failed: " + full.failure;
      refs.clear();
      return;
    }
    for (double lod : a.lods) {
      Method m;
      m.id = "vtk-preview-lod" + fmt_g(lod);
      m.family = "vtk-preview";
      m.label = "VTK preview, LOD " + fmt_g(lod);
      m.timing = "VTK render + RGBA read-back";
      attempt(m, t.name, [&] {
        std::vector<lfc::ImageRGBA8> images;
        of_frames = trace.frames.size();
        for (const lfc::TraceFrame& tf : trace.frames) {
          if (g_interrupted) throw lfc::Cancelled();
          at_frame = images.size();
          const auto t0 = Clock::now();
          images.push_back(vr.render_preview(tf.view, w, h, lod));
          FrameScore f;
          f.time_s = tf.time_s;
          f.ms = 1e3 * since(t0);
          f.preview = 1.0;
          m.frames.push_back(f);
        }
        of_frames = 0;  // scoring is not a frame
        score(m, images, refs, t);
      });
      t.methods.push_back(std::move(m));
    }
  }

  /// The light field alone: every page rendered and resident, no preview, no idle time.
  Method light_field_alone(const TraceResult& t, const lfc::Trace& trace,
                           const lfc::scene::RenderedLightField& lfb,
                           const std::vector<lfc::ImageRGBA8>& refs, const std::string& id,
                           const std::string& label, bool worst_images) {
    Method m;
    m.id = id;
    m.family = "light-field";
    m.label = label;
    m.timing = "ray sampling + composition (every page resident; loads not timed)";
    attempt(m, t.name, [&] {
      if (!built_ok && &lfb == &built) throw lfc::Error("the light-field build failed: " + build_failure);
      le::EngineSettings es = engine_settings(trace);
      es.strategy = "lru";
      es.preview = le::PreviewMode::Never;
      const std::uint64_t page_bytes = lfb.pages.page_bytes();
      es.cache_bytes = std::max<std::uint64_t>(page_bytes, lfb.pages.stored_count() * page_bytes);
      es.upload_budget = lfc::Budget::pages(double(lfb.lf.layout().page_count()));
      lfc::PageStore pages = lfb.pages;
      lfc::FallbackLightField fallback = lfb.fallback;
      lfc::scene::VtkVolumeRenderer vr(scene, lfb.lf, mapper);  // renders nothing here
      le::Engine engine(lfb.lf, vr, es, &pages, &fallback);
      std::vector<lfc::ImageRGBA8> images;
      of_frames = trace.frames.size();
      for (std::size_t i = 0; i < trace.frames.size(); ++i) {
        if (g_interrupted) throw lfc::Cancelled();
        at_frame = i;
        const le::FrameResult& r = engine.frame(trace.frames[i].view, trace.frames[i].time_s);
        FrameScore f;
        f.time_s = r.time_s;
        f.ms = r.light_field_ms + r.compose_ms;
        f.light_field = r.source_fraction(lfc::CompositorSource::FullLightField);
        f.fallback = r.source_fraction(lfc::CompositorSource::Fallback);
        f.missing = r.missing_fraction;
        m.frames.push_back(f);
        images.push_back(engine.composed().colour);
      }
      of_frames = 0;
      score(m, images, refs, t);
      if (worst_images) save_worst(m, images, refs, t);
    });
    return m;
  }

  /// The LFCVR loop of the engine on this trace, fresh (cold cache, nothing rendered).
  Method lfcvr_loop(const TraceResult& t, const lfc::Trace& trace, const lfc::LightField& lf,
               lfc::scene::VtkVolumeRenderer& vr, const std::vector<lfc::ImageRGBA8>& refs,
               const std::string& strategy, const std::string& idle, const std::string& suffix,
               bool worst_images) {
    Method m;
    m.id = "lfcvr-" + strategy + "-" + idle + suffix;
    m.family = "lfcvr";
    m.label = "LFCVR " + strategy + ", idle " + idle +
              (suffix.empty() ? "" : ", " + std::to_string(lf.camera_count()) + " cameras");
    m.timing = "the engine's frame: cache step + light field + preview + compose";
    attempt(m, t.name, [&] {
      le::EngineSettings es = engine_settings(trace);
      es.strategy = strategy;
      le::SessionSettings ss;
      ss.idle = le::IdleBudget::parse(idle);
      ss.score = false;  // scored here against the shared references
      ss.keep_images = true;
      ss.background = background;
      ss.progress = [this](const std::string&, std::size_t done, std::size_t) {
        at_frame = done;  // the frame after the last one done
        return !g_interrupted;
      };
      le::Engine engine(lf, vr, es);
      if (backend_description.empty()) backend_description = engine.backend().description();
      of_frames = trace.frames.size();
      le::SessionResult r = le::run_session(engine, vr, trace, ss);
      if (r.cancelled) throw lfc::Cancelled();
      of_frames = 0;
      for (const le::SessionFrame& sf : r.frames) {
        FrameScore f;
        f.time_s = sf.frame.time_s;
        f.ms = sf.frame.total_ms;
        f.full = sf.frame.source_fraction(lfc::CompositorSource::FullVolume);
        f.light_field = sf.frame.source_fraction(lfc::CompositorSource::FullLightField);
        f.fallback = sf.frame.source_fraction(lfc::CompositorSource::Fallback);
        f.preview = sf.frame.source_fraction(lfc::CompositorSource::Preview);
        f.resting = sf.resting;
        f.pages_rendered = sf.idle.pages_rendered;
        f.pages_uploaded = sf.frame.cache.loaded + sf.idle.pages_loaded;
        f.missing = sf.frame.missing_fraction;
        m.frames.push_back(f);
      }
      score(m, r.composed, refs, t);
      if (worst_images) save_worst(m, r.composed, refs, t);
    });
    return m;
  }

  void csv_rows(const TraceResult& t) {
    for (const Method& m : t.methods)
      for (std::size_t i = 0; i < m.frames.size(); ++i) {
        const FrameScore& f = m.frames[i];
        csv.row()
            .add(t.name)
            .add(m.id)
            .add(std::uint64_t(i))
            .add(f.time_s)
            .add(f.ms)
            .add(f.ssim)
            .add(f.ssim_object)
            .add(f.full)
            .add(f.light_field)
            .add(f.fallback)
            .add(f.preview)
            .add(std::uint64_t(f.resting ? 1 : 0))
            .add(f.pages_rendered)
            .add(f.pages_uploaded)
            .add(f.missing);
      }
  }
};

// ------------------------------------------------------------------ report facts

std::string read_first_line_with(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const std::size_t c = line.find_first_of(":=");
      std::string v = c == std::string::npos ? line : line.substr(c + 1);
      v.erase(0, v.find_first_not_of(" \t\""));
      while (!v.empty() && (v.back() == '"' || v.back() == ' ')) v.pop_back();
      return v;
    }
  return "unknown";
}

std::string command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out;
  for (char c : all) out += c == '\0' ? ' ' : c;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out.empty() ? "unknown" : out;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&now));
  return buf;
}

report::StackInfo stack_info(const ReportArgs& a, const lfc::Volume& v) {
  report::StackInfo s;
  const lfc::VolumeGrid& g = v.grid();
  s.path = a.stack.stack;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%" PRId64 " x %" PRId64 " x %" PRId64 " (x, y, z)", g.nx, g.ny, g.nz);
  s.shape = buf;
  s.type = lfc::to_string(v.type());
  std::snprintf(buf, sizeof buf, "%g x %g x %g %s", g.spacing.x, g.spacing.y, g.spacing.z, g.unit.c_str());
  s.spacing = buf;
  const lfc::Volume::Range r = v.value_range();
  std::snprintf(buf, sizeof buf, "%g .. %g", r.min, r.max);
  s.value_range = buf;
  // 64 bins over the value range, from at most ~2 M voxels (a stride through the volume).
  constexpr int kBins = 64;
  const double total = double(g.nx) * double(g.ny) * double(g.nz);
  const std::int64_t stride = std::max<std::int64_t>(1, std::int64_t(std::cbrt(total / 2e6)));
  std::vector<double> count(kBins, 0.0);
  const double span = r.max > r.min ? r.max - r.min : 1.0;
  for (std::int64_t z = 0; z < g.nz; z += stride)
    for (std::int64_t y = 0; y < g.ny; y += stride)
      for (std::int64_t x = 0; x < g.nx; x += stride) {
        const double val = v.value(x, y, z);
        if (!std::isfinite(val)) continue;
        count[std::min(kBins - 1, int((val - r.min) / span * kBins))] += 1.0;
      }
  for (int b = 0; b < kBins; ++b) {
    s.histogram_x.push_back(r.min + (b + 0.5) * span / kBins);
    s.histogram_count.push_back(count[b]);
  }
  return s;
}

nlohmann::ordered_json machine_info(const std::string& vtk_desc, const std::string& backend) {
  utsname u{};
  ::uname(&u);
  nlohmann::ordered_json m;
  m["CPU"] = read_first_line_with("/proc/cpuinfo", "model name");
  m["hardware threads"] = std::to_string(std::thread::hardware_concurrency());
  const std::string kb = read_first_line_with("/proc/meminfo", "MemTotal");
  m["memory"] = kb == "unknown" ? kb : fmt_g(std::round(std::atof(kb.c_str()) / (1 << 20) * 10) / 10) + " GiB";
  m["system"] = read_first_line_with("/etc/os-release", "PRETTY_NAME") + ", " + u.sysname + " " + u.release;
  m["VTK frames (GPU / OpenGL)"] = vtk_desc;
  m["light-field backend"] = backend.empty() ? "not reached" : backend;
  return m;
}

// ------------------------------------------------------------------ the command

void run_report(ReportArgs& a) {
  if (!a.compare.empty()) {
    StagedFolder out(a.out);
    report::write_compare_page(a.compare[0], a.compare[1], out.path());
    out.commit();
    std::printf("wrote %s/report.html (comparison of %s and %s)\n", a.out.c_str(), a.compare[0].c_str(),
                a.compare[1].c_str());
    return;
  }
  if (a.stack.stack.empty()) throw lfc::Error("report: --stack is required (or --compare A B)");
  const auto t_start = Clock::now();
  int w = 0, h = 0;
  if (const std::string e = parse_size(a.size, w, h); !e.empty()) throw lfc::Error("--size: " + e);
  for (const std::string& s : a.strategies) lfc::make_strategy(s);  // bad names before any work
  le::IdleBudget::parse(a.idle);
  for (const std::string& s : a.idle_sweep) le::IdleBudget::parse(s);
  lfc::Budget::parse(a.budget);
  lfc::parse_byte_size(a.cache_size);
  const std::vector<TraceJob> jobs = trace_jobs(a);  // bad trace files before the load
  StagedFolder out(a.out);
  if (a.save_frames) {
    std::error_code ec;
    fs::create_directories(out.path("frames"), ec);
  }

  InterruptGuard interrupt;
  auto scene = load_scene(a.stack);  // names the file on error
  std::fflush(stdout);
  const auto mapper = lfc::scene::parse_mapper(a.mapper);
  lfc::io::CsvTable csv({"trace", "method", "frame", "time_s", "ms", "ssim", "ssim_object",
                         "full_volume", "light_field", "fallback", "preview", "resting",
                         "idle_pages_rendered", "pages_uploaded", "missing_fraction"});
  Progress progress;
  progress.quiet = a.stack.quiet;
  Runner run(a, scene, w, h, mapper, out, csv, progress);

  const std::uint32_t default_cameras = a.cameras;
  std::vector<std::uint32_t> sweep = a.camera_sweep;
  sweep.erase(std::remove(sweep.begin(), sweep.end(), default_cameras), sweep.end());
  const std::size_t lfcvr_runs = a.strategies.size() + a.idle_sweep.size() + (a.few_cameras ? 1 : 0);
  progress.total = 1 + 2 * sweep.size() +
                   jobs.size() * (1 + a.lods.size() + 1 + a.strategies.size()) +
                   (lfcvr_runs - a.strategies.size());

  const auto spec_for = [&](std::uint32_t n) {
    lfc::LightFieldSpec spec;
    spec.camera_count = n;
    spec.viewport_width = w;
    spec.viewport_height = h;
    return spec;
  };
  const auto build = [&](std::uint32_t n, report::CameraPoint& p) {
    const auto t0 = Clock::now();
    lfc::scene::RenderedLightField b = lfc::scene::render_light_field(
        scene, lfc::build_light_field(scene->volume().grid(), spec_for(n)), mapper, {},
        [](lfc::scene::BuildStage, const lfc::scene::PageRenderProgress&) { return !g_interrupted; });
    if (!b.complete()) throw lfc::Cancelled();
    p.cameras = n;
    p.build_s = since(t0);
    p.pages = b.lf.layout().page_count();
    p.stored = b.pages.stored_count();
    p.empty = b.pages.empty_count();
    p.bytes = b.pages.stored_bytes() + b.fallback.bytes();
    return b;
  };

  // The main light field, fully rendered (the light field alone, and the sweep's point).
  report::CameraPoint main_point;
  progress.begin("light field of " + std::to_string(default_cameras) + " cameras, every page");
  try {
    run.built = build(default_cameras, main_point);
    run.built_ok = true;
  } catch (const lfc::Cancelled&) {
    throw;
  } catch (const std::exception& e) {
    run.build_failure = e.what();
    main_point.cameras = default_cameras;
    main_point.failed = true;
    main_point.failure = e.what();
  }
  progress.end();
  const lfc::LightField lf_main = lfc::build_light_field(scene->volume().grid(), spec_for(default_cameras));
  lfc::scene::VtkVolumeRenderer vr(scene, lf_main, mapper);
  run.vtk_description = vr.description();
  // Warm-up: volume textures and shaders, before anything is timed.
  vr.render_full(jobs.front().trace.frames[0].view, w, h);
  for (double lod : a.lods) vr.render_preview(jobs.front().trace.frames[0].view, w, h, lod);

  report::Report rep;
  const std::string default_id = "lfcvr-probability-" + a.idle;
  rep.default_method = std::find(a.strategies.begin(), a.strategies.end(), "probability") != a.strategies.end()
                           ? default_id
                           : "lfcvr-" + a.strategies.front() + "-" + a.idle;
  const std::string preview_id = "vtk-preview-lod" + fmt_g(a.lods.front());
  std::vector<lfc::ImageRGBA8> main_refs;
  for (const TraceJob& job : jobs) {
    TraceResult t;
    t.name = job.name;
    t.description = job.description;
    t.source = job.source;
    t.fps = job.trace.frame_rate;
    t.frames = job.trace.frames.size();
    t.main = job.main;
    std::vector<lfc::ImageRGBA8> refs;
    run.vtk_methods(t, job.trace, vr, refs);
    if (!t.failed) {
      t.methods.push_back(run.light_field_alone(t, job.trace, run.built, refs, "light-field",
                                                "light field alone, " + std::to_string(default_cameras) +
                                                    " cameras",
                                                true));
      for (const std::string& s : a.strategies) {
        const std::string id = "lfcvr-" + s + "-" + a.idle;
        t.methods.push_back(run.lfcvr_loop(t, job.trace, lf_main, vr, refs, s, a.idle, "",
                                      id == rep.default_method));
      }
      if (job.main) {
        for (const std::string& idle : a.idle_sweep)
          if (idle != a.idle)  // the default budget ran above
            t.methods.push_back(run.lfcvr_loop(t, job.trace, lf_main, vr, refs, "probability", idle, "", false));
        if (a.few_cameras) {
          const lfc::LightField few = lfc::build_light_field(scene->volume().grid(), spec_for(a.few_cameras));
          lfc::scene::VtkVolumeRenderer vr_few(scene, few, mapper);
          t.methods.push_back(run.lfcvr_loop(t, job.trace, few, vr_few, refs, "probability", a.idle,
                                        "-" + std::to_string(a.few_cameras) + "cameras", true));
        }
      }
    }
    report::summarize(t, preview_id);
    run.csv_rows(t);
    if (job.main) main_refs = std::move(refs);
    rep.traces.push_back(std::move(t));
  }

  // What the scene needs: the light field alone on the main trace at each camera count.
  TraceResult& main = rep.traces.front();
  const lfc::Trace& main_trace = jobs.front().trace;
  for (std::uint32_t n : a.camera_sweep) {
    report::CameraPoint p;
    p.cameras = n;
    if (n == default_cameras) {
      p = main_point;
      for (const Method& m : main.methods)
        if (m.id == "light-field" && !m.failed) {
          p.mean_ssim = m.mean_ssim;
          p.mean_ssim_object = m.mean_ssim_object;
          p.min_ssim = m.min_ssim;
          p.median_ms = m.median_ms;
        } else if (m.id == "light-field") {
          p.failed = true;
          p.failure = m.failure;
        }
      rep.sweep.push_back(p);
      continue;
    }
    if (main.failed) {
      p.failed = true;
      p.failure = main.failure;
      rep.sweep.push_back(p);
      continue;
    }
    progress.begin("camera sweep: light field of " + std::to_string(n) + " cameras");
    try {
      lfc::scene::RenderedLightField b = build(n, p);
      progress.end();
      TraceResult scratch = main;
      scratch.methods.clear();
      Method m = run.light_field_alone(scratch, main_trace, b, main_refs,
                                       "light-field-" + std::to_string(n) + "cameras",
                                       "light field alone, " + std::to_string(n) + " cameras", false);
      if (m.failed) throw lfc::Error(m.failure);
      scratch.methods.push_back(std::move(m));
      report::summarize(scratch, "");
      run.csv_rows(scratch);
      p.mean_ssim = scratch.methods[0].mean_ssim;
      p.mean_ssim_object = scratch.methods[0].mean_ssim_object;
      p.min_ssim = scratch.methods[0].min_ssim;
      p.median_ms = scratch.methods[0].median_ms;
    } catch (const lfc::Cancelled&) {
      throw;
    } catch (const std::exception& e) {
      p.failed = true;
      p.failure = e.what();
      progress.end();  // the light field alone of this count is skipped
    }
    rep.sweep.push_back(p);
  }
  if (std::find(a.camera_sweep.begin(), a.camera_sweep.end(), default_cameras) == a.camera_sweep.end()) {
    report::CameraPoint p = main_point;
    for (const Method& m : main.methods)
      if (m.id == "light-field" && !m.failed) {
        p.mean_ssim = m.mean_ssim;
        p.mean_ssim_object = m.mean_ssim_object;
        p.min_ssim = m.min_ssim;
        p.median_ms = m.median_ms;
      }
    rep.sweep.push_back(p);
  }
  std::sort(rep.sweep.begin(), rep.sweep.end(),
            [](const report::CameraPoint& x, const report::CameraPoint& y) { return x.cameras < y.cameras; });

  // Facts of the run.
  rep.title = "lfcvr report: " + fs::path(a.stack.stack).filename().string() + ", " + a.size;
  rep.stack = stack_info(a, scene->volume());
  rep.machine = machine_info(run.vtk_description, run.backend_description);
  rep.commit = LFC_GIT_DESCRIBE;
  rep.command_line = command_line();
  rep.date = utc_now();
  rep.ssim_variant = lfc::ssim_variant({}, run.background);
  const auto join = [](const auto& v) {
    std::ostringstream s;
    for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
    return s.str();
  };
  rep.settings = nlohmann::ordered_json{{"frame size", a.size},
                  {"light-field cameras", std::to_string(default_cameras)},
                  {"camera sweep", join(a.camera_sweep)},
                  {"very few cameras (LFCVR on the main trace)", std::to_string(a.few_cameras)},
                  {"page size", std::to_string(lf_main.page_size())},
                  {"main trace", jobs.front().source},
                  {"failure traces", join(a.failures) + ", " + std::to_string(a.failure_frames) + " frames each"},
                  {"VTK preview levels of detail", join(a.lods)},
                  {"strategies", join(a.strategies)},
                  {"idle budget (model clock)", a.idle + " per frame interval; a rest is all idle"},
                  {"idle budgets swept (probability, main trace)", join(a.idle_sweep)},
                  {"upload budget per frame", a.budget},
                  {"LFCVR page cache", a.cache_size + " (" + std::to_string(lf_main.layout().page_count()) +
                                           " pages of " + std::to_string(lf_main.page_size()) + " x " +
                                           std::to_string(lf_main.page_size()) + " in the light field)"},
                  {"LFCVR preview", "auto, LOD " + fmt_g(a.lods.front())},
                  {"light-field backend", a.backend},
                  {"VTK mapper", a.mapper},
                  {"transfer function", lfc::scene::describe(scene->transfer_function())},
                  {"background", "black"},
                  {"below the preview", "more than 0.01 below the SSIM of the VTK preview at LOD " +
                                            fmt_g(a.lods.front()) + " of the same frame"}};
  rep.run_seconds = since(t_start);

  csv.write(out.path("frames.csv"));
  lfc::write_text_file(out.path("summary.json"), report::to_json(rep).dump(2) + "\n");
  report::write_report_page(rep, out.path());
  out.commit();
  std::printf("wrote %s/report.html, frames.csv, summary.json, images/%s in %.0f s\n", a.out.c_str(),
              a.save_frames ? ", frames/" : "", since(t_start));
  for (const TraceResult& t : rep.traces) {
    std::printf("%s%s\n", t.name.c_str(), t.failed ? (": FAILED: " + t.failure).c_str() : "");
    for (const Method& m : t.methods)
      if (m.failed)
        std::printf("  %-40s FAILED: %s\n", m.id.c_str(), m.failure.c_str());
      else
        std::printf("  %-40s mean SSIM %.4f (min %.4f), frame ms mean %.2f, median %.2f\n", m.id.c_str(),
                    m.mean_ssim, m.min_ssim, m.mean_ms, m.median_ms);
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand(
      "report",
      "SSIM comparison report (report.html): VTK full resolution, previews, the light field and "
      "the LFCVR loop on the same views and clock; speed against accuracy, stability, cameras");
  cmd->add_option("--stack,-s", a->stack.stack, "multi-page TIFF, or a folder of single-slice TIFFs");
  cmd->add_option("--channel,-c", a->stack.channel, "channel")->check(CLI::NonNegativeNumber);
  cmd->add_option("--time,-t", a->stack.time, "time point (frame)")->check(CLI::NonNegativeNumber);
  add_spacing_option(cmd, a->stack.spacing);
  cmd->add_option("--preset", a->stack.preset, "transfer function: green, grey, fire, em")
      ->check(CLI::IsMember(lfc::scene::preset_names()))
      ->capture_default_str();
  cmd->add_flag("--quiet,-q", a->stack.quiet, "no progress lines");
  cmd->add_option("--trace", a->traces,
                  "navigation trace(s) (JSON); the first is the main trace (default: an orbit with "
                  "rests); more are added to the stability section");
  cmd->add_option("--compare", a->compare, "two earlier report folders A B, side by side")
      ->expected(2)
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--size", a->size, "frame size WxH")->check(size_validator(16))->capture_default_str();
  cmd->add_option("--cameras,-n", a->cameras, "light-field cameras")
      ->check(CLI::Range(3u, 100000u))
      ->capture_default_str();
  cmd->add_option("--camera-sweep", a->camera_sweep, "camera counts of 'what the scene needs'")
      ->delimiter(',')
      ->check(CLI::Range(3u, 100000u))
      ->capture_default_str();
  cmd->add_option("--few-cameras", a->few_cameras, "LFCVR with very few cameras on the main trace (0: off)")
      ->check(CLI::Range(0u, 100000u))
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "moving frames of the default main trace")
      ->check(CLI::Range(3, 100000))
      ->capture_default_str();
  cmd->add_option("--failure-frames", a->failure_frames, "frames of each failure trace")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  cmd->add_option("--fps", a->fps, "frame rate of the generated traces")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--failures", a->failures,
                  "failure traces: jumps, reversal, fast-spin, zoom-in, poles, focus-far, or none")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--lods", a->lods, "VTK preview levels of detail; the first is LFCVR's preview")
      ->delimiter(',')
      ->check(CLI::Range(1.0, 16.0))
      ->capture_default_str();
  cmd->add_option("--strategies", a->strategies, "caching strategies: " + lfc::strategy_help())
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--idle", a->idle, "idle budget of every LFCVR run (model clock: 32pages)")
      ->capture_default_str();
  cmd->add_option("--idle-sweep", a->idle_sweep, "more idle budgets for probability on the main trace")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--budget", a->budget, "upload budget per frame: 64pages, 4MB or 2ms")->capture_default_str();
  cmd->add_option("--cache-size", a->cache_size,
                  "LFCVR page cache: 256MB, 2GB (below the light field's size, strategies matter)")
      ->capture_default_str();
  cmd->add_option("--backend", a->backend, "light-field backend: auto, cpu, cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field threads (0: all)")->check(CLI::Range(0, 1024));
  cmd->add_flag("--save-frames", a->save_frames,
                "also write every scored frame and its reference (premultiplied RGBA PNG) under "
                "frames/, for the SSIM cross-check");
  cmd->add_option("--out,-o", a->out, "report folder (written whole, replacing an earlier report)")
      ->required();
  cmd->callback([a] {
    if (!a->compare.empty() && !a->stack.stack.empty())
      throw lfc::Error("report: --compare reads two earlier reports; it takes no --stack");
    if (!a->stack.stack.empty()) {
      std::error_code ec;
      if (!fs::exists(a->stack.stack, ec)) throw lfc::Error(a->stack.stack + ": no such file or folder");
    }
    run_report(*a);
  });
}
LFCVR_COMMAND(add_report_command);

}  // namespace lfcvr
