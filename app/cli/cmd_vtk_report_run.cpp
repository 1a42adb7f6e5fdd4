// `lfcvr report`: the measuring run (report_run.h). On the same views of every trace and
// the same idle clock: VTK full resolution (the reference), the VTK previews, the light
// field alone (every page rendered and resident) and the engine's LFCVR loop
// (lfc::engine::run_session) for each strategy and idle budget; every frame scored by SSIM
// against the reference of its view. A method that fails is recorded with the frame and the
// reason, and the run goes on; Ctrl-C (lfc::Cancelled) ends it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "app/cli/report_model.h"
#include "app/cli/report_run.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/session.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/vtk/lightfield_build.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/vtk_volume_renderer.h"

namespace lfcvr::report {

namespace {

using namespace vtkcli;
namespace fs = std::filesystem;
namespace le = lfc::engine;

struct Runner {
  Runner(ReportArgs& args, std::shared_ptr<lfc::scene::VolumeScene> s, int width, int height,
         lfc::scene::MapperKind m, StagedFolder& folder, lfc::io::CsvTable& table, Progress& p)
      : a(args),
        scene(std::move(s)),
        w(width),
        h(height),
        mapper(m),
        out(folder),
        csv(table),
        progress(p) {}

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
    return {std::max(0, c.x0 - margin), std::max(0, c.y0 - margin),
            std::min(a.width, c.x1 + margin), std::min(a.height, c.y1 + margin)};
  }
  static lfc::ImageRGBA8 crop(const lfc::ImageRGBA8& img, const Crop& c) {
    lfc::ImageRGBA8 out(c.x1 - c.x0, c.y1 - c.y0);
    for (int y = c.y0; y < c.y1; ++y)
      std::copy_n(&img.pixels[4 * (std::size_t(y) * std::size_t(img.width) + std::size_t(c.x0))],
                  4 * std::size_t(out.width),
                  &out.pixels[4 * std::size_t(y - c.y0) * std::size_t(out.width)]);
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
      ssim_colour(q.map.pixels[i], &map.pixels[4 * i]);
      map.pixels[4 * i + 3] = 255;
    }
    // Cropped to the object (either image's alpha > 0) with a margin: a small object on
    // black would otherwise be a few pixels of a large black frame.
    const Crop c = object_crop(images[worst], refs[worst], 24);
    const std::string stem = "images/" + t.name + "_" + m.id + "_frame" + std::to_string(worst);
    lfc::io::write_png(out.path(stem + "_reference.png"),
                       crop(lfc::scene::over_background(refs[worst], 0, 0, 0), c));
    lfc::io::write_png(out.path(stem + "_method.png"),
                       crop(lfc::scene::over_background(images[worst], 0, 0, 0), c));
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
      m.failure = "at frame " + std::to_string(at_frame) + " of " + std::to_string(of_frames) +
                  ": " + m.failure;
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
                           const std::string& label, bool worst_images,
                           bool depth_layers = true) {
    Method m;
    m.id = id;
    m.family = "light-field";
    m.label = label;
    m.timing = "ray sampling + composition (every page resident; loads not timed)";
    attempt(m, t.name, [&] {
      if (!built_ok && &lfb == &built)
        throw lfc::Error("the light-field build failed: " + build_failure);
      le::EngineSettings es = engine_settings(trace);
      es.strategy = "lru";
      es.preview = le::PreviewMode::Never;
      if (!depth_layers) es.depth_factor = 0;
      const std::uint64_t page_bytes = lfb.pages.page_bytes();
      es.cache_bytes = std::max<std::uint64_t>(page_bytes, lfb.pages.stored_count() * page_bytes);
      es.upload_budget = lfc::Budget::pages(double(lfb.lf.layout().page_count()));
      lfc::PageStore pages = lfb.pages;
      lfc::FallbackLightField fallback = lfb.fallback;
      lfc::scene::VtkVolumeRenderer vr(scene, lfb.lf, mapper);  // renders nothing here
      le::Engine engine(lfb.lf, vr, es, &pages, &fallback);
      engine.complete_fallback();  // the depth layers (the images are seeded)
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

}  // namespace

RunFacts measure(ReportArgs& a, const std::vector<TraceJob>& jobs,
                 const std::shared_ptr<lfc::scene::VolumeScene>& scene, StagedFolder& out,
                 lfc::io::CsvTable& csv, Report& rep) {
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  const auto mapper = lfc::scene::parse_mapper(a.mapper);
  Progress progress;
  progress.quiet = a.stack.quiet;
  Runner run(a, scene, w, h, mapper, out, csv, progress);

  const std::uint32_t default_cameras = a.cameras;
  std::vector<std::uint32_t> sweep = a.camera_sweep;
  sweep.erase(std::remove(sweep.begin(), sweep.end(), default_cameras), sweep.end());
  const std::size_t lfcvr_runs =
      a.strategies.size() + a.idle_sweep.size() + (a.few_cameras ? 1 : 0);
  // Per trace: the reference, the previews, the light field alone (and its focal-plane
  // row where the scene has depth layers), the strategies.
  const std::size_t light_field_rows = scene->depth_supported(nullptr) ? 2 : 1;
  progress.total = 1 + 2 * sweep.size() +
                   jobs.size() * (1 + a.lods.size() + light_field_rows + a.strategies.size()) +
                   (lfcvr_runs - a.strategies.size());

  const auto spec_for = [&](std::uint32_t n) {
    lfc::LightFieldSpec spec;
    spec.camera_count = n;
    spec.viewport_width = w;
    spec.viewport_height = h;
    spec.slabs = a.slabs;
    return spec;
  };
  const auto build = [&](std::uint32_t n, CameraPoint& p) {
    const auto t0 = Clock::now();
    lfc::scene::RenderedLightField b = lfc::scene::render_light_field(
        scene, lfc::build_light_field(scene->volume().grid(), spec_for(n)), mapper, {},
        [](lfc::scene::BuildStage, const lfc::scene::PageRenderProgress&) {
          return !g_interrupted;
        });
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
  CameraPoint main_point;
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
  const lfc::LightField lf_main =
      lfc::build_light_field(scene->volume().grid(), spec_for(default_cameras));
  lfc::scene::VtkVolumeRenderer vr(scene, lf_main, mapper);
  run.vtk_description = vr.description();
  // Warm-up: volume textures and shaders, before anything is timed.
  vr.render_full(jobs.front().trace.frames[0].view, w, h);
  for (double lod : a.lods) vr.render_preview(jobs.front().trace.frames[0].view, w, h, lod);

  const std::string default_id = "lfcvr-probability-" + a.idle;
  rep.default_method =
      std::find(a.strategies.begin(), a.strategies.end(), "probability") != a.strategies.end()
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
      t.methods.push_back(run.light_field_alone(
          t, job.trace, run.built, refs, "light-field",
          "light field alone, " + std::to_string(default_cameras) + " cameras", true));
      // The same pages sampled on the focal plane (the paper's method): what the depth
      // layers buy, on the same views and clock.
      if (scene->depth_supported(nullptr))
        t.methods.push_back(run.light_field_alone(
            t, job.trace, run.built, refs, "light-field-focal",
            "light field alone, focal plane, " + std::to_string(default_cameras) + " cameras",
            false, false));
      for (const std::string& s : a.strategies) {
        const std::string id = "lfcvr-" + s + "-" + a.idle;
        t.methods.push_back(run.lfcvr_loop(t, job.trace, lf_main, vr, refs, s, a.idle, "",
                                           id == rep.default_method));
      }
      if (job.main) {
        for (const std::string& idle : a.idle_sweep)
          if (idle != a.idle)  // the default budget ran above
            t.methods.push_back(
                run.lfcvr_loop(t, job.trace, lf_main, vr, refs, "probability", idle, "", false));
        if (a.few_cameras) {
          const lfc::LightField few =
              lfc::build_light_field(scene->volume().grid(), spec_for(a.few_cameras));
          lfc::scene::VtkVolumeRenderer vr_few(scene, few, mapper);
          t.methods.push_back(run.lfcvr_loop(t, job.trace, few, vr_few, refs, "probability", a.idle,
                                             "-" + std::to_string(a.few_cameras) + "cameras",
                                             true));
        }
      }
    }
    summarize(t, preview_id);
    run.csv_rows(t);
    if (job.main) main_refs = std::move(refs);
    rep.traces.push_back(std::move(t));
  }

  // What the scene needs: the light field alone on the main trace at each camera count.
  TraceResult& main = rep.traces.front();
  const lfc::Trace& main_trace = jobs.front().trace;
  for (std::uint32_t n : a.camera_sweep) {
    CameraPoint p;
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
      Method m = run.light_field_alone(
          scratch, main_trace, b, main_refs, "light-field-" + std::to_string(n) + "cameras",
          "light field alone, " + std::to_string(n) + " cameras", false);
      if (m.failed) throw lfc::Error(m.failure);
      scratch.methods.push_back(std::move(m));
      summarize(scratch, "");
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
  if (std::find(a.camera_sweep.begin(), a.camera_sweep.end(), default_cameras) ==
      a.camera_sweep.end()) {
    CameraPoint p = main_point;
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
            [](const CameraPoint& x, const CameraPoint& y) { return x.cameras < y.cameras; });
  RunFacts facts;
  facts.vtk_description = run.vtk_description;
  facts.backend_description = run.backend_description;
  facts.page_size = lf_main.page_size();
  facts.page_count = lf_main.layout().page_count();
  return facts;
}

}  // namespace lfcvr::report
