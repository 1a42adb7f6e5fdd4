// `lfcvr session`: the LFCVR loop headless (vtklfc/engine/session.h). The stack is loaded,
// the light field's geometry chosen for the viewport (no pages are precomputed unless
// --lf seeds the store), and a navigation trace is replayed through the engine with VTK
// as its volume renderer; per frame the composed frame's SSIM against VTK's
// full-resolution frame of the same view, the preview's, the source fractions, the missing
// ray contribution, pages rendered at idle time and uploaded, frame and idle times.
// Output: frames.csv, summary.md, summary.json, trace.json (and PNGs with --images), each
// written atomically after the run; Ctrl-C leaves none.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli/commands.h"
#include "app/cli/depth_option.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/engine/engine.h"
#include "vtklfc/engine/session.h"
#include "vtklfc/io/csv.h"
#include "vtklfc/io/image_io.h"
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/vtk/scene_store.h"
#include "vtklfc/vtk/offscreen_renderer.h"
#include "vtklfc/vtk/vtk_volume_renderer.h"

namespace lfcvr {

namespace {

using namespace vtkcli;
namespace fs = std::filesystem;

struct SessionArgs {
  StackArgs stack;
  std::string lf_dir;
  std::uint32_t cameras = 256;
  std::uint32_t slabs = 1;
  std::string trace;
  int frames = 150;
  double fps = 25.0;
  std::string size = "640x360";
  std::string strategy = "probability";
  std::string budget = "64pages";
  std::string idle = "50%";
  double render_rate = 0.0;
  std::string cache_size = "256MB";
  std::string backend = "auto";
  std::string mapper = "gpu";
  std::string preview = "auto";
  double lod = 2.0;
  int threads = 0;
  int rest_rings = lfc::engine::EngineSettings{}.rest_rings;
  std::uint32_t depth_factor = lfc::engine::EngineSettings{}.depth_factor;
  std::string depth_estimate = "half-opacity";
  bool whole_box = false;
  bool no_quartiles = false;
  std::string spread_blend = "0.01,0.03";
  bool images = false;
  int images_every = 0;
  bool no_score = false;
  std::string out;
};

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

void prepare_out_dir(const std::string& dir, bool images) {
  std::error_code ec;
  const fs::path out(dir);
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw lfc::Error(dir + ": exists and is not a folder");
  if (!fs::is_directory(parent, ec))
    throw lfc::Error(dir + ": the folder '" + parent.string() + "' does not exist");
  fs::create_directories(out, ec);
  if (ec) throw lfc::Error(dir + ": cannot create the folder: " + ec.message());
  if (images) fs::create_directories(out / "images", ec);
}

void write_outputs(const SessionArgs& a, const lfc::engine::Engine& engine,
                   const lfc::engine::SessionResult& r, const lfc::Trace& trace,
                   const std::string& vtk_desc, double setup_s) {
  namespace le = lfc::engine;
  const le::SessionSummary s = le::summarize(r);
  const lfc::LightField& lf = engine.light_field();
  const std::string out = a.out + "/";

  lfc::io::CsvTable csv(
      {"frame", "time_s", "azimuth", "elevation", "distance", "fov", "focus", "aperture",
       "resting", "ssim", "preview_ssim", "object_ssim", "preview_object_ssim", "missing_fraction", "none_pixels", "full_volume",
       "full_light_field", "fallback", "preview", "frame_ms", "cache_ms", "light_field_ms", "preview_ms",
       "compose_ms", "required_pages", "missing_pages", "not_rendered_planned", "uploaded",
       "idle_budget", "idle_clock", "idle_wall_ms", "idle_pages_rendered", "idle_pages_loaded",
       "idle_fallback_images", "full_frame_rendered", "resident_pages", "stored_pages",
       "fallback_complete", "reference_ms"});
  for (const le::SessionFrame& f : r.frames) {
    const le::FrameResult& fr = f.frame;
    csv.row()
        .add(fr.index)
        .add(fr.time_s)
        .add(fr.view.azimuth_deg)
        .add(fr.view.elevation_deg)
        .add(fr.view.distance)
        .add(fr.view.fov_deg)
        .add(fr.view.focus)
        .add(fr.view.aperture)
        .add(int(f.resting))
        .add(f.ssim)
        .add(f.preview_ssim)
        .add(f.object_ssim)
        .add(f.preview_object_ssim)
        .add(fr.missing_fraction)
        .add(fr.counts[lfc::CompositorSource::None])
        .add(fr.source_fraction(lfc::CompositorSource::FullVolume))
        .add(fr.source_fraction(lfc::CompositorSource::FullLightField))
        .add(fr.source_fraction(lfc::CompositorSource::Fallback))
        .add(fr.source_fraction(lfc::CompositorSource::Preview))
        .add(fr.total_ms)
        .add(fr.cache_ms)
        .add(fr.light_field_ms)
        .add(fr.preview_ms)
        .add(fr.compose_ms)
        .add(std::uint64_t(fr.cache.required))
        .add(std::uint64_t(fr.cache.missing))
        .add(std::uint64_t(fr.cache.not_rendered))
        .add(std::uint64_t(fr.cache.loaded))
        .add(f.idle_budget_ms)
        .add(f.idle.clock_ms)
        .add(f.idle.wall_ms)
        .add(f.idle.pages_rendered)
        .add(f.idle.pages_loaded)
        .add(f.idle.fallback_images)
        .add(int(f.idle.full_frame_rendered))
        .add(f.resident_pages)
        .add(f.stored_pages)
        .add(int(f.fallback_complete))
        .add(f.reference_ms);
  }

  nlohmann::json j;
  j["stack"] = a.stack.stack;
  j["frame_size"] = a.size;
  j["volume_renderer"] = vtk_desc;
  j["backend"] = engine.backend().description();
  if (!engine.backend_note().empty()) j["backend_note"] = engine.backend_note();
  j["depth_layers"] = engine.depth_layers()
                          ? nlohmann::json{{"factor", a.depth_factor},
                                           {"estimate", a.depth_estimate},
                                           {"bytes", engine.fallback().depth().bytes()}}
                          : nlohmann::json(engine.depth_note());
  j["settings"] = {{"strategy", a.strategy},       {"upload_budget", a.budget},
                   {"idle", a.idle},               {"idle_clock", r.clock},
                   {"cache_bytes", engine.cache().slot_count() * engine.cache().page_bytes()},
                   {"cache_slots", engine.cache().slot_count()},
                   {"frame_rate", a.fps},          {"preview", a.preview},
                   {"preview_lod", a.lod},         {"mapper", a.mapper},
                   {"seed_store", a.lf_dir}};
  j["light_field"] = {{"cameras", lf.camera_count()},
                      {"depth_slabs", lf.slab_count()},
                      {"pages", lf.layout().page_count()},
                      {"page_size", lf.page_size()},
                      {"fallback_factor", lf.fallback_factor()},
                      {"stored_at_end", engine.store().stored_count()},
                      {"empty_at_end", engine.store().empty_count()}};
  j["trace"] = {{"name", trace.name}, {"frames", trace.frames.size()}, {"generator", trace.generator}};
  j["ssim"] = lfc::ssim_variant({}, glm::vec3(0.f));
  j["setup_seconds"] = setup_s;
  j["summary"] = {{"frames", s.frames},
                  {"scored", s.scored},
                  {"mean_ssim", s.mean_ssim},
                  {"min_ssim", s.min_ssim},
                  {"mean_preview_ssim", s.mean_preview_ssim},
                  {"mean_object_ssim", s.mean_object_ssim},
                  {"min_object_ssim", s.min_object_ssim},
                  {"mean_preview_object_ssim", s.mean_preview_object_ssim},
                  {"frames_after_fallback", s.after_fallback},
                  {"frames_below_preview_by_0.01", s.below_preview},
                  {"worst_below_preview", s.worst_below_preview},
                  {"median_frame_ms", s.median_frame_ms},
                  {"p95_frame_ms", s.p95_frame_ms},
                  {"max_frame_ms", s.max_frame_ms},
                  {"median_cache_ms", s.median_cache_ms},
                  {"median_light_field_ms", s.median_light_field_ms},
                  {"median_compose_ms", s.median_compose_ms},
                  {"median_preview_ms", s.median_preview_ms},
                  {"preview_frames", s.preview_frames},
                  {"median_vtk_full_ms", s.median_reference_ms},
                  {"mean_missing_fraction", s.mean_missing},
                  {"source_full_volume", s.fraction[int(lfc::CompositorSource::FullVolume)]},
                  {"source_full_light_field", s.fraction[int(lfc::CompositorSource::FullLightField)]},
                  {"source_fallback", s.fraction[int(lfc::CompositorSource::Fallback)]},
                  {"source_preview", s.fraction[int(lfc::CompositorSource::Preview)]},
                  {"pages_rendered_idle", s.pages_rendered},
                  {"pages_uploaded", s.pages_uploaded},
                  {"full_frames", s.full_frames},
                  {"fallback_complete_at_s", s.first_complete_fallback_s}};

  std::ostringstream md;
  md << "# lfcvr session: " << fs::path(a.stack.stack).filename().string() << "\n\n";
  md << "- frames " << a.size << ", trace: " << trace.name << " (" << trace.frames.size()
     << " frames at " << a.fps << " fps)\n";
  md << "- volume renderer: " << vtk_desc << "\n- light field: " << lf.camera_count()
     << " cameras"
     << (lf.slab_count() > 1 ? " of " + std::to_string(lf.slab_count()) + " depth slabs" : "")
     << ", " << lf.layout().page_count() << " pages of " << lf.page_size() << " x "
     << lf.page_size() << (a.lf_dir.empty() ? ", nothing precomputed" : ", seeded from " + a.lf_dir)
     << "\n- backend: " << engine.backend().description() << "\n";
  md << "- strategy " << a.strategy << ", upload budget " << a.budget << " per frame, cache "
     << engine.cache().slot_count() << " slots, idle " << a.idle << " (" << r.clock << ")\n";
  md << "- SSIM: " << lfc::ssim_variant({}, glm::vec3(0.f)) << "\n\n";
  md << "| figure | value |\n|---|---|\n";
  md << "| mean composed SSIM | " << fmt(s.mean_ssim, 4) << " |\n";
  md << "| min composed SSIM | " << fmt(s.min_ssim, 4) << " |\n";
  md << "| mean preview SSIM (lod " << a.lod << ") | " << fmt(s.mean_preview_ssim, 4) << " |\n";
  md << "| object SSIM: composed mean (min) / preview mean | " << fmt(s.mean_object_ssim, 4) << " ("
     << fmt(s.min_object_ssim, 4) << ") / " << fmt(s.mean_preview_object_ssim, 4) << " |\n";
  md << "| frames after the fallback was complete | " << s.after_fallback << " |\n";
  md << "| of those below the preview by > 0.01 | " << s.below_preview << " (worst "
     << fmt(s.worst_below_preview, 4) << ") |\n";
  md << "| frame ms median / p95 / max | " << fmt(s.median_frame_ms, 2) << " / "
     << fmt(s.p95_frame_ms, 2) << " / " << fmt(s.max_frame_ms, 2) << " |\n";
  md << "| median ms: cache step / light field / compose / preview (" << s.preview_frames
     << " frames) | " << fmt(s.median_cache_ms, 3) << " / " << fmt(s.median_light_field_ms, 3)
     << " / " << fmt(s.median_compose_ms, 3) << " / " << fmt(s.median_preview_ms, 3) << " |\n";
  md << "| VTK full-resolution frame, same views (median ms) | " << fmt(s.median_reference_ms, 2)
     << " |\n";
  md << "| mean missing ray contribution | " << fmt(100.0 * s.mean_missing, 2) << " % |\n";
  md << "| sources: full volume / light field / fallback / preview | "
     << fmt(100 * s.fraction[1], 1) << " / " << fmt(100 * s.fraction[2], 1) << " / "
     << fmt(100 * s.fraction[3], 1) << " / " << fmt(100 * s.fraction[4], 1) << " % |\n";
  md << "| pages rendered at idle time / uploaded | " << s.pages_rendered << " / "
     << s.pages_uploaded << " |\n";
  md << "| full-resolution frames at rest | " << s.full_frames << " |\n";
  md << "| fallback complete at | " << fmt(s.first_complete_fallback_s, 2) << " s |\n";

  csv.write(out + "frames.csv");
  lfc::write_text_file(out + "summary.json", j.dump(2) + "\n");
  lfc::write_text_file(out + "summary.md", md.str());
  lfc::write_trace(out + "trace.json", trace);
  if (a.images) {
    const std::size_t every = a.images_every > 0 ? std::size_t(a.images_every) : 1;
    for (std::size_t i = 0; i < r.composed.size(); i += every) {
      char name[64];
      std::snprintf(name, sizeof name, "images/%04zu_", i);
      lfc::io::write_png(out + name + "composed.png",
                         lfc::scene::over_background(r.composed[i], 0, 0, 0));
      lfc::io::write_png(out + name + "sources.png", r.sources[i]);
      if (i < r.references.size())
        lfc::io::write_png(out + name + "reference.png",
                           lfc::scene::over_background(r.references[i], 0, 0, 0));
    }
  }
  std::printf("\n%-34s %s\n", "figure", "value");
  std::printf("%-34s %.4f (min %.4f)\n", "mean composed SSIM", s.mean_ssim, s.min_ssim);
  std::printf("%-34s %.4f\n", "mean preview SSIM", s.mean_preview_ssim);
  std::printf("%-34s %.4f (min %.4f), preview %.4f\n", "mean object SSIM", s.mean_object_ssim,
              s.min_object_ssim, s.mean_preview_object_ssim);
  std::printf("%-34s %zu of %zu (worst %.4f)\n", "below preview by >0.01, fallback done",
              s.below_preview, s.after_fallback, s.worst_below_preview);
  std::printf("%-34s %.2f / %.2f / %.2f\n", "frame ms median / p95 / max", s.median_frame_ms,
              s.p95_frame_ms, s.max_frame_ms);
  std::printf("%-34s %.3f / %.3f / %.3f / %.3f\n", "median ms cache/LF/compose/preview",
              s.median_cache_ms, s.median_light_field_ms, s.median_compose_ms,
              s.median_preview_ms);
  std::printf("%-34s %.2f\n", "VTK full-res frame, median ms", s.median_reference_ms);
  std::printf("%-34s %.1f / %.1f / %.1f / %.1f %%\n", "full vol / LF / fallback / preview",
              100 * s.fraction[1], 100 * s.fraction[2], 100 * s.fraction[3], 100 * s.fraction[4]);
  std::printf("%-34s %" PRIu64 " / %" PRIu64 "\n", "pages rendered idle / uploaded",
              s.pages_rendered, s.pages_uploaded);
  std::printf("wrote %sframes.csv, summary.md, summary.json, trace.json%s\n", out.c_str(),
              a.images ? ", images/" : "");
}

void run_session_command(SessionArgs& a) {
  namespace le = lfc::engine;
  int w = 0, h = 0;
  parse_size(a.size, w, h);
  le::EngineSettings es;
  es.width = w;
  es.height = h;
  es.backend = a.backend;
  es.strategy = a.strategy;
  lfc::make_strategy(a.strategy);  // a bad name is refused before the load
  es.upload_budget = lfc::Budget::parse(a.budget);
  es.cache_bytes = lfc::parse_byte_size(a.cache_size);
  es.preview = le::parse_preview_mode(a.preview);
  es.preview_lod = a.lod;
  es.threads = a.threads;
  es.rest_rings = a.rest_rings;
  es.depth_factor = a.depth_factor;
  es.depth_estimate = lfc::parse_depth_estimate(a.depth_estimate);
  es.spread_blend = parse_spread_blend(a.spread_blend);
  es.depth_quartiles = !a.no_quartiles;
  le::SessionSettings ss;
  ss.idle = le::IdleBudget::parse(a.idle);
  ss.model_texels_per_ms = a.render_rate;
  if (a.images_every > 0) a.images = true;
  ss.keep_images = a.images;
  ss.score = !a.no_score;

  lfc::Trace trace = a.trace.empty() ? le::default_session_trace(a.frames, a.fps)
                                     : lfc::read_trace(a.trace);
  es.frame_rate = a.trace.empty() ? a.fps : trace.frame_rate;
  prepare_out_dir(a.out, a.images);

  const auto t0 = Clock::now();
  auto scene = load_scene(a.stack);
  const auto mapper = lfc::scene::parse_mapper(a.mapper);

  lfc::LightField lf;
  lfc::PageStore seed;
  lfc::FallbackLightField seed_fallback;
  bool seeded = false;
  if (!a.lf_dir.empty()) {
    lfc::io::StoredLightField d =
        lfc::io::read_light_field_store(a.lf_dir, lfc::scene::store_expectation(*scene));
    lf = std::move(d.light_field);
    seed = std::move(d.pages);
    seed_fallback = std::move(d.fallback);
    seeded = true;
  } else {
    lfc::LightFieldSpec spec;
    spec.camera_count = a.cameras;
    spec.viewport_width = w;
    spec.viewport_height = h;
    spec.content = content_window(*scene, a.whole_box, a.stack.quiet);
    spec.slabs = a.slabs;
    lf = lfc::build_light_field(scene->volume().grid(), spec);
  }
  // Every view of the trace is checked before anything renders: an error refuses the run
  // (naming the frame), each kind of warning is printed once.
  ServableViews servable(lf);
  for (std::size_t i = 0; i < trace.frames.size(); ++i)
    servable.check(trace.frames[i].view, "trace frame " + std::to_string(i));
  servable.print_warnings();
  lfc::scene::VtkVolumeRenderer vr(scene, lf, mapper);
  std::printf("volume renderer: %s\n", vr.description().c_str());
  // Warm-up before the engine sizes its cache: the volume's textures (full resolution and
  // the preview's downsampled copy) are on the GPU after a full and a preview render, so a
  // device cache takes what is left (one memory budget), and shaders are compiled.
  vr.render_full(trace.frames[0].view, w, h);
  vr.render_preview(trace.frames[0].view, w, h, a.lod);
  const double volume_mib = double(scene->volume().bytes()) / (1 << 20);
  le::Engine engine(lf, vr, es, seeded ? &seed : nullptr, seeded ? &seed_fallback : nullptr);
  std::printf("light field: %u cameras%s, %u pages of %u x %u (%s); backend: %s%s\n",
              lf.camera_count(),
              lf.slab_count() > 1 ? (" of " + std::to_string(lf.slab_count()) + " depth slabs").c_str()
                                  : "",
              lf.layout().page_count(), lf.page_size(), lf.page_size(),
              seeded ? ("seeded from " + a.lf_dir).c_str() : "nothing precomputed",
              engine.backend().description().c_str(),
              engine.backend_note().empty() ? "" : (" (" + engine.backend_note() + ")").c_str());
  if (engine.depth_layers())
    std::printf("depth layers: 1/%u resolution, %s depth, %.1f MiB (rendered with the fallback)\n",
                a.depth_factor, a.depth_estimate.c_str(),
                double(engine.fallback().depth().bytes()) / (1 << 20));
  else
    std::printf("depth layers: none (%s): focal-plane sampling\n", engine.depth_note().c_str());
  std::printf("trace: %s, %zu frames; strategy %s, upload budget %s, idle %s\n",
              trace.name.c_str(), trace.frames.size(), a.strategy.c_str(), a.budget.c_str(),
              a.idle.c_str());
  std::printf("memory: volume %.1f MiB (+ about 1/8 for the preview's copy, on the GPU with the "
              "gpu mapper), page cache %d slots = %.1f MiB (%s)\n",
              volume_mib, engine.cache().slot_count(),
              double(engine.cache().slot_count()) * double(engine.cache().page_bytes()) / (1 << 20),
              engine.backend().name().c_str());
  const double setup_s = since(t0);

  InterruptGuard interrupt;
  const bool tty = isatty(fileno(stderr));
  auto last = Clock::now() - std::chrono::seconds(1);
  ss.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    if (g_interrupted) return false;
    if (!a.stack.quiet && (done == total || since(last) > 0.5)) {
      last = Clock::now();
      std::fprintf(stderr, "%s%s: %zu/%zu%s", tty ? "\r" : "", stage.c_str(), done, total,
                   tty && done != total ? "   " : "\n");
    }
    return true;
  };
  const le::SessionResult r = le::run_session(engine, vr, trace, ss);
  if (r.cancelled) throw lfc::Cancelled();
  write_outputs(a, engine, r, trace, vr.description(), setup_s);
}

}  // namespace

void add_session_command(CLI::App& app) {
  auto a = std::make_shared<SessionArgs>();
  auto* cmd = app.add_subcommand(
      "session",
      "The LFCVR loop headless: replay a navigation trace through the engine (pages rendered "
      "at idle time by probability, per-pixel compositor), scored against VTK full resolution");
  add_stack_options(cmd, a->stack);
  auto* lf_opt =
      cmd->add_option("--lf", a->lf_dir, "light-field store that seeds the page store (optional)")
          ->check(CLI::ExistingDirectory);
  cmd->add_option("--cameras,-n", a->cameras, "light-field cameras (without --lf)")
      ->check(CLI::Range(3u, 1000000u))
      ->capture_default_str()
      ->excludes(lf_opt);
  add_slabs_option(cmd, a->slabs,
                   "depth slabs per camera (1 to 8; without --lf): each camera also imaged as "
                   "N slabs, composited per pixel (a multi-plane image: thick translucent "
                   "stacks between cameras; N times the pages at most, CPU backend)")
      ->excludes(lf_opt);
  auto* trace_opt = cmd->add_option("--trace", a->trace,
                                    "navigation trace (JSON; default: an orbit with pauses)")
                        ->check(CLI::ExistingFile);
  cmd->add_option("--frames", a->frames, "frames of the default trace")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str()
      ->excludes(trace_opt);
  cmd->add_option("--fps", a->fps, "frame rate of the default trace")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str()
      ->excludes(trace_opt);
  cmd->add_option("--size", a->size, "frame size WxH (also the light field's resolution choice)")
      ->check(size_validator(16))
      ->capture_default_str();
  cmd->add_option("--strategy", a->strategy, "caching strategy: " + lfc::strategy_help())
      ->capture_default_str();
  cmd->add_option("--budget", a->budget, "upload budget per frame: 64pages, 4MB or 2ms")
      ->capture_default_str();
  cmd->add_option("--idle", a->idle,
                  "idle time per frame interval: 50% (of the interval, wall clock), 8ms (wall "
                  "clock) or 32pages (model clock: reproducible); a pause is all idle")
      ->capture_default_str();
  cmd->add_option("--render-rate", a->render_rate,
                  "texels per ms of a model clock for --idle in ms or % (reproducible)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--cache-size", a->cache_size, "page cache: 256MB, 2GB")->capture_default_str();
  cmd->add_option("--backend", a->backend, "light-field backend: auto, cpu, cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--preview", a->preview, "preview in a frame: auto, always, never")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  cmd->add_option("--lod", a->lod, "preview level of detail (1 to 16)")
      ->check(CLI::Range(1.0, 16.0))
      ->capture_default_str();
  cmd->add_option("--rest-rings", a->rest_rings,
                  "at rest, after the strategy's pages: rings of views around the resting view "
                  "whose pages are rendered too (0: none)")
      ->check(CLI::Range(0, 360))
      ->capture_default_str();
  add_depth_factor_option(cmd, a->depth_factor,
                          "depth layers at 1/N resolution for depth-aware sampling (0: none, "
                          "the focal plane only)",
                          0u);
  add_depth_estimate_option(cmd, a->depth_estimate);
  add_whole_box_flag(cmd, a->whole_box);
  add_no_depth_quartiles_flag(cmd, a->no_quartiles);
  cmd->add_option("--spread-blend", a->spread_blend,
                  "LO,HI: light-field pixels whose samples' luminance spreads by more than LO "
                  "(fraction of full scale) are blended with the preview, fully from HI; "
                  "'off': never")
      ->check([](const std::string& s) {
        try {
          parse_spread_blend(s);
          return std::string();
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
      })
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field threads (0: all)")
      ->check(CLI::Range(0, 1024));
  cmd->add_flag("--images", a->images, "also write every frame's composed, source and reference PNGs");
  cmd->add_option("--images-every", a->images_every,
                  "write the PNGs of every N-th frame only (implies --images)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_flag("--no-score", a->no_score, "skip the SSIM scoring against full resolution");
  cmd->add_option("--out,-o", a->out, "output folder (created; its files are replaced)")
      ->required();
  cmd->callback([a] { run_session_command(*a); });
}
LFCVR_COMMAND(add_session_command);

}  // namespace lfcvr
