// `lfcvr report`: the SSIM comparison report, the command. It checks the arguments and the
// traces before any work, loads the stack, lets the run (cmd_vtk_report_run.cpp) measure
// every method on the same views and the same idle clock, adds the facts of the run (stack,
// machine, commit, command line, settings) and writes report.html, frames.csv and
// summary.json. The main trace feeds the speed-against-accuracy chart and the camera sweep
// (what the scene needs); the failure traces feed the stability section.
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
#include "app/cli/depth_option.h"
#include "app/cli/report_model.h"
#include "app/cli/report_run.h"
#include "app/cli/vtk_cli_common.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/cache/budget.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/metrics/ssim.h"
#include "vtklfc/core/trace/trace.h"
#include "vtklfc/core/trace/trace_generate.h"
#include "vtklfc/core/trace/trace_json.h"
#include "vtklfc/engine/session.h"
#include "vtklfc/io/csv.h"

#include "lfc_git_describe.h"  // generated at build time: LFC_GIT_DESCRIBE

namespace lfcvr::report {

using namespace vtkcli;
namespace fs = std::filesystem;
namespace le = lfc::engine;

// ------------------------------------------------------------------ traces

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
    what =
        "aperture 1.5 with the focal plane swept from -2 to 1 bounding radii, far off the volume";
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

namespace {

std::vector<TraceJob> trace_jobs(const ReportArgs& a) {
  std::vector<TraceJob> jobs;
  if (a.traces.empty()) {
    TraceJob m;
    m.trace = le::default_session_trace(a.frames, a.fps);
    m.name = "main";
    m.description =
        "the default session: an orbit at 30 deg/s with the elevation swinging, and "
        "two 2-second rests";
    m.source = "lfcvr session's default trace, " + std::to_string(a.frames) + " moving frames at " +
               fmt_g(a.fps) + " fps";
    jobs.push_back(std::move(m));
  }
  for (std::size_t i = 0; i < a.traces.size(); ++i) {
    TraceJob t;
    t.trace = lfc::read_trace(a.traces[i]);  // names the file on error
    t.name =
        i == 0 ? "main" : "trace" + std::to_string(i) + "-" + fs::path(a.traces[i]).stem().string();
    t.description =
        "trace file " + a.traces[i] + (t.trace.name.empty() ? "" : " (" + t.trace.name + ")");
    t.source = a.traces[i];
    jobs.push_back(std::move(t));
  }
  jobs.front().main = true;
  for (const std::string& f : a.failures)
    if (f != "none") jobs.push_back(failure_trace(f, a.failure_frames, a.fps));
  for (TraceJob& j : jobs) lfc::validate_trace(j.trace, j.source);
  return jobs;
}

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

StackInfo stack_info(const ReportArgs& a, const lfc::Volume& v) {
  StackInfo s;
  const lfc::VolumeGrid& g = v.grid();
  s.path = a.stack.stack;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%" PRId64 " x %" PRId64 " x %" PRId64 " (x, y, z)", g.nx, g.ny,
                g.nz);
  s.shape = buf;
  s.type = lfc::to_string(v.type());
  std::snprintf(buf, sizeof buf, "%g x %g x %g %s", g.spacing.x, g.spacing.y, g.spacing.z,
                g.unit.c_str());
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
  m["memory"] = kb == "unknown"
                    ? kb
                    : fmt_g(std::round(std::atof(kb.c_str()) / (1 << 20) * 10) / 10) + " GiB";
  m["system"] =
      read_first_line_with("/etc/os-release", "PRETTY_NAME") + ", " + u.sysname + " " + u.release;
  m["VTK frames (GPU / OpenGL)"] = vtk_desc;
  m["light-field backend"] = backend.empty() ? "not reached" : backend;
  return m;
}

// ------------------------------------------------------------------ the command

void run_report(ReportArgs& a) {
  if (!a.compare.empty()) {
    StagedFolder out(a.out);
    write_compare_page(a.compare[0], a.compare[1], out.path());
    out.commit();
    std::printf("wrote %s/report.html (comparison of %s and %s)\n", a.out.c_str(),
                a.compare[0].c_str(), a.compare[1].c_str());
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
  lfc::io::CsvTable csv({"trace", "method", "frame", "time_s", "ms", "ssim", "ssim_object",
                         "full_volume", "light_field", "fallback", "preview", "resting",
                         "idle_pages_rendered", "pages_uploaded", "missing_fraction"});
  Report rep;
  const RunFacts facts = measure(a, jobs, scene, out, csv, rep);

  // Facts of the run.
  rep.title = "lfcvr report: " + fs::path(a.stack.stack).filename().string() + ", " + a.size;
  rep.stack = stack_info(a, scene->volume());
  rep.machine = machine_info(facts.vtk_description, facts.backend_description);
  rep.commit = LFC_GIT_DESCRIBE;
  rep.command_line = command_line();
  rep.date = utc_now();
  rep.ssim_variant = lfc::ssim_variant({}, glm::vec3(0.f));  // the run scores over black
  const auto join = [](const auto& v) {
    std::ostringstream s;
    for (std::size_t i = 0; i < v.size(); ++i) s << (i ? "," : "") << v[i];
    return s.str();
  };
  rep.settings = nlohmann::ordered_json{
      {"frame size", a.size},
      {"light-field cameras", std::to_string(a.cameras)},
      {"depth slabs per camera", a.slabs > 1 ? std::to_string(a.slabs) : "1 (whole images)"},
      {"camera sweep", join(a.camera_sweep)},
      {"very few cameras (LFCVR on the main trace)", std::to_string(a.few_cameras)},
      {"page size", std::to_string(facts.page_size)},
      {"main trace", jobs.front().source},
      {"failure traces",
       join(a.failures) + ", " + std::to_string(a.failure_frames) + " frames each"},
      {"VTK preview levels of detail", join(a.lods)},
      {"strategies", join(a.strategies)},
      {"idle budget (model clock)", a.idle + " per frame interval; a rest is all idle"},
      {"idle budgets swept (probability, main trace)", join(a.idle_sweep)},
      {"upload budget per frame", a.budget},
      {"LFCVR page cache", a.cache_size + " (" + std::to_string(facts.page_count) + " pages of " +
                               std::to_string(facts.page_size) + " x " +
                               std::to_string(facts.page_size) + " in the light field)"},
      {"LFCVR preview", "auto, LOD " + fmt_g(a.lods.front())},
      {"light-field backend", a.backend},
      {"VTK mapper", a.mapper},
      {"transfer function", lfc::scene::describe(scene->transfer_function())},
      {"background", "black"},
      {"below the preview", "more than 0.01 below the SSIM of the VTK preview at LOD " +
                                fmt_g(a.lods.front()) + " of the same frame"}};
  rep.run_seconds = since(t_start);

  csv.write(out.path("frames.csv"));
  lfc::write_text_file(out.path("summary.json"), to_json(rep).dump(2) + "\n");
  write_report_page(rep, out.path());
  out.commit();
  std::printf("wrote %s/report.html, frames.csv, summary.json, images/%s in %.0f s\n",
              a.out.c_str(), a.save_frames ? ", frames/" : "", since(t_start));
  for (const TraceResult& t : rep.traces) {
    std::printf("%s%s\n", t.name.c_str(), t.failed ? (": FAILED: " + t.failure).c_str() : "");
    for (const Method& m : t.methods)
      if (m.failed)
        std::printf("  %-40s FAILED: %s\n", m.id.c_str(), m.failure.c_str());
      else
        std::printf("  %-40s mean SSIM %.4f (min %.4f), frame ms mean %.2f, median %.2f\n",
                    m.id.c_str(), m.mean_ssim, m.min_ssim, m.mean_ms, m.median_ms);
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  auto* cmd = app.add_subcommand(
      "report",
      "SSIM comparison report (report.html): VTK full resolution, previews, the light field and "
      "the LFCVR loop on the same views and clock; speed against accuracy, stability, cameras");
  add_stack_options(cmd, a->stack, false);  // --compare needs no stack
  cmd->add_option("--trace", a->traces,
                  "navigation trace(s) (JSON); the first is the main trace (default: an orbit with "
                  "rests); more are added to the stability section");
  cmd->add_option("--compare", a->compare, "two earlier report folders A B, side by side")
      ->expected(2)
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--size", a->size, "frame size WxH")
      ->check(size_validator(16))
      ->capture_default_str();
  cmd->add_option("--cameras,-n", a->cameras, "light-field cameras")
      ->check(CLI::Range(3u, 100000u))
      ->capture_default_str();
  add_slabs_option(cmd, a->slabs,
                   "depth slabs per camera of every light field (1 to 8; thick translucent "
                   "stacks; CPU light-field renderer)");
  cmd->add_option("--camera-sweep", a->camera_sweep, "camera counts of 'what the scene needs'")
      ->delimiter(',')
      ->check(CLI::Range(3u, 100000u))
      ->capture_default_str();
  cmd->add_option("--few-cameras", a->few_cameras,
                  "LFCVR with very few cameras on the main trace (0: off)")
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
  cmd->add_option("--idle-sweep", a->idle_sweep,
                  "more idle budgets for probability on the main trace")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--budget", a->budget, "upload budget per frame: 64pages, 4MB or 2ms")
      ->capture_default_str();
  cmd->add_option("--cache-size", a->cache_size,
                  "LFCVR page cache: 256MB, 2GB (below the light field's size, strategies matter)")
      ->capture_default_str();
  cmd->add_option("--backend", a->backend, "light-field backend: auto, cpu, cuda")
      ->check(CLI::IsMember({"auto", "cpu", "cuda"}))
      ->capture_default_str();
  cmd->add_option("--mapper", a->mapper, "VTK ray caster: gpu or cpu")
      ->check(CLI::IsMember({"gpu", "cpu"}))
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "CPU light-field threads (0: all)")
      ->check(CLI::Range(0, 1024));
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
      if (!fs::exists(a->stack.stack, ec))
        throw lfc::Error(a->stack.stack + ": no such file or folder");
    }
    run_report(*a);
  });
}
LFCVR_COMMAND(add_report_command);

}  // namespace lfcvr::report
