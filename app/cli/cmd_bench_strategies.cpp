// `lfcvr bench strategies`: replays a navigation trace through every caching strategy at
// the same per-frame budget and cache size (paper sec. 6, fig. 9) and writes, per frame
// and strategy, the degradation, pages loaded, hit rate and strategy time (frames.csv,
// timings.csv), a chart of degradation per frame with one line per strategy
// (degradation.svg) and a summary table (summary.md, summary.json; also printed).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli/commands.h"
#include "bench/cache/bench_light_field.h"
#include "bench/cache/strategy_bench.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/atomic_file.h"
#include "vtklfc/core/cache/strategy.h"
#include "vtklfc/core/cache/upload_cost.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/trace/trace_json.h"
#if LFC_HAVE_CUDA
#include "bench/cuda/bench_strategies_backend.cuh"
#endif
#if LFC_HAVE_IO
#include "vtklfc/io/lightfield_store.h"
#include "vtklfc/io/svg_chart.h"
#endif

namespace lfcvr {

namespace {

struct Args {
  std::string lf_dir;
  std::string synthetic;
  std::string trace;
  std::vector<std::string> strategies;
  std::string budget = "64pages";
  std::string cache_size = "256MB";
  std::string out;
  double frame_rate = 0.0;
  int future = -1;
  int neighbours = -1;
  bool no_texels = false;
  std::string meter = "rays";
  std::string viewport = "320x180";
  int tile = 64;
  int page_test_threads = 0;
  std::string upload_cost = "cpu";
  std::string plan_ahead = "auto";
  std::string backend = "cpu";
  // Which options the command line named (an option a light field ignores is refused).
  bool given_viewport = false, given_tile = false, given_meter = false, given_threads = false;
};

/// Page texels from a store; pages never rendered read as zeros (a partly filled store
/// still benchmarks: texel values do not enter the degradation).
class StoreSource : public lfc::PageSource {
 public:
  explicit StoreSource(const lfc::PageStore& store) : store_(store) {}
  const lfc::PageLayout& layout() const override { return store_.layout(); }
  bool page_is_empty(lfc::PageIndex page) const override {
    return store_.state(page) == lfc::PageState::Empty;
  }
  void read_page(lfc::PageIndex page, std::uint8_t* dst) const override {
    if (store_.state(page) == lfc::PageState::Stored)
      std::memcpy(dst, store_.texels(page), store_.page_bytes());
    else
      std::memset(dst, 0, store_.page_bytes());
  }

 private:
  const lfc::PageStore& store_;
};

#if LFC_HAVE_IO
lfc::io::Chart degradation_chart(const lfc::StrategyBenchResult& r) {
  lfc::io::Chart c;
  c.title = "Degradation per frame: " + r.trace_name + ", budget " + r.budget.to_string();
  c.x_label = "frame";
  c.y_label = r.metric == "missing_page_fraction" ? "missing pages, % (not ray-weighted)"
                                                  : "missing ray contribution, %";
  c.width = 1000;
  c.height = 500;
  c.y_range = std::make_pair(0.0, 100.0);
  for (const lfc::StrategyBenchRun& run : r.runs) {
    lfc::io::ChartSeries s;
    s.name = run.strategy;
    for (const lfc::BenchFrame& f : run.frames) {
      s.x.push_back(double(f.index));
      s.y.push_back(100.0 * f.degradation);
    }
    c.series.push_back(std::move(s));
  }
  return c;
}
#endif

/// Parses --viewport (64-bit reads and a trailing-character check: "4294967297x100" or
/// "320x180abc" are refused, not wrapped or truncated).
void parse_viewport(const std::string& text, int& w, int& h) {
  long long lw = 0, lh = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%lld%c%lld%c", &lw, &x, &lh, &extra) != 3 || x != 'x' || lw < 1 ||
      lh < 1 || lw > 16384 || lh > 16384)
    throw lfc::Error("bench strategies: --viewport must be WxH, got '" + text + "'");
  w = int(lw);
  h = int(lh);
}

/// Creates the output folder before any work, and proves it writable, so that a run of
/// many minutes cannot fail at its end.
void prepare_out_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw lfc::Error("bench strategies: cannot create " + dir + ": " + ec.message());
  const std::filesystem::path probe = std::filesystem::path(dir) / ".lfcvr-write-test";
  std::FILE* f = std::fopen(probe.string().c_str(), "wb");
  if (!f)
    throw lfc::Error("bench strategies: cannot write in " + dir + ": " + std::strerror(errno));
  std::fclose(f);
  std::filesystem::remove(probe, ec);
}

/// The query the strategies use on the chosen backend: the CPU page tests, or (cuda) the
/// GPU's, with the device page cache as uploader. `holder` keeps a device query alive.
const lfc::ViewPageQuery& backend_query(const Args& a, const lfc::LightFieldPageQuery& cpu,
                                        lfc::StrategyBenchConfig& cfg,
                                        std::unique_ptr<lfc::ViewPageQuery>& holder) {
  if (a.backend != "cuda") return cpu;
#if LFC_HAVE_CUDA
  holder = std::make_unique<lfc::cuda::BenchDeviceQuery>(cpu);
  cfg.make_uploader = lfc::cuda::device_uploader_factory();
  cfg.backend =
      "cuda (page tests on the GPU, uploads through the device page cache, each batch waited for)";
  return *holder;
#else
  (void)cfg;
  (void)holder;
  throw lfc::Error("bench strategies: --backend cuda needs lfcvr built with CUDA");
#endif
}

void run(const Args& a) {
  // Every argument is checked before any work and before the output folder exists.
  if (a.lf_dir.empty() == a.synthetic.empty())
    throw lfc::Error("bench strategies: give exactly one of --lf DIR and --synthetic SPEC");
  if (a.meter != "rays" && a.meter != "pages")
    throw lfc::Error("bench strategies: --meter must be 'rays' or 'pages', got '" + a.meter + "'");
  const bool model = !a.synthetic.empty() && a.synthetic.rfind("model", 0) == 0;
  if (!a.synthetic.empty()) {
    // Options that only a stored light field reads would be ignored: refuse them.
    if (a.given_viewport)
      throw lfc::Error(
          "bench strategies: --viewport applies to --lf only; with --synthetic give "
          "viewport=WxH in the spec");
    if (a.given_tile)
      throw lfc::Error(
          "bench strategies: --tile applies to --lf only; with --synthetic give tile=T in the "
          "spec");
    if (model && a.given_meter && a.meter == "rays")
      throw lfc::Error(
          "bench strategies: --meter rays needs ray sampling, which the closed-form model "
          "(--synthetic model:...) does not have; use --meter pages");
    if (model && a.given_threads)
      throw lfc::Error(
          "bench strategies: --page-test-threads applies to the product's page testing, not "
          "the closed-form model's");
  }
  if (a.backend != "cpu" && a.backend != "cuda")
    throw lfc::Error("bench strategies: --backend must be cpu or cuda, got '" + a.backend + "'");
  if (a.backend == "cuda" && model)
    throw lfc::Error(
        "bench strategies: --backend cuda needs the product's page testing, not the "
        "closed-form model");
  if (a.backend == "cuda" && a.upload_cost != "cpu")
    throw lfc::Error(
        "bench strategies: --backend cuda measures its uploads; --upload-cost "
        "models them for the CPU backend");
  int vw = 0, vh = 0;
  if (!a.lf_dir.empty()) parse_viewport(a.viewport, vw, vh);
  lfc::StrategyBenchConfig cfg;
  cfg.budget = lfc::Budget::parse(a.budget);
  cfg.cache_bytes = lfc::parse_byte_size(a.cache_size);
  cfg.frame_rate = a.frame_rate;
  cfg.copy_texels = !a.no_texels;
  cfg.upload_cost = lfc::UploadCostModel::parse(a.upload_cost);
  cfg.plan_ahead = a.plan_ahead == "on"    ? lfc::StrategyBenchConfig::PlanAhead::On
                   : a.plan_ahead == "off" ? lfc::StrategyBenchConfig::PlanAhead::Off
                                           : lfc::StrategyBenchConfig::PlanAhead::Auto;
  for (const std::string& name : a.strategies) {
    (void)lfc::make_strategy(name);  // unknown names fail before any work
    cfg.strategies.push_back(name);
  }
  if (a.future >= 0) {
    cfg.settings.probability.future_frames = a.future;
    cfg.settings.perspective_future_frames = a.future;
  }
  if (a.neighbours >= 0) cfg.settings.probability.neighbour_steps = a.neighbours;
  const lfc::Trace trace = lfc::read_trace(a.trace);
  prepare_out_folder(a.out);

  lfc::StrategyBenchResult r;
  if (!a.lf_dir.empty()) {
#if LFC_HAVE_IO
    // A rendered light field (lfcvr lightfield build): its geometry, page testing, EMPTY
    // marks and texels.
    std::printf("reading light-field store %s...\n", a.lf_dir.c_str());
    const lfc::io::StoredLightField stored = lfc::io::read_light_field_store(a.lf_dir);
    const lfc::LightField& lf = stored.light_field;
    const std::uint32_t unrendered = stored.pages.missing_count();
    std::printf(
        "light field %s: %u cameras, %u pages of %ux%u texels (%u stored, %u EMPTY, %u "
        "not rendered)\n",
        lfc::to_string(lf.parameterization()), lf.camera_count(), lf.layout().page_count(),
        lf.page_size(), lf.page_size(), stored.pages.stored_count(), stored.pages.empty_count(),
        unrendered);
    if (unrendered > 0)
      std::printf("note: %u pages were never rendered; loading one copies zeros\n", unrendered);
    const lfc::LightFieldPageQuery query(lf, vw, vh, std::uint32_t(a.tile), a.page_test_threads);
    const StoreSource source(stored.pages);
    lfc::RayContributionMeter rays(lf, vw, vh);
    std::ostringstream name;
    name << "store " << a.lf_dir << " (" << lfc::to_string(lf.parameterization()) << ", "
         << lf.camera_count() << " cameras, viewport " << vw << "x" << vh << ", tile " << a.tile
         << ", page tests on " << query.threads() << " threads)";
    std::unique_ptr<lfc::ViewPageQuery> holder;
    const lfc::ViewPageQuery& q = backend_query(a, query, cfg, holder);
    r = lfc::run_strategy_bench(q, &source, trace, cfg, a.meter == "rays" ? &rays : nullptr,
                                name.str());
#else
    throw lfc::Error("bench strategies: --lf needs lfcvr built with lfc_io (LFC_WITH_IO)");
#endif
  } else if (model) {
    // Closed-form model (core/cache/synthetic_light_field.h): no ray sampling, page counts only.
    if (a.meter == "rays")  // the default, not asked for (refused above)
      std::printf(
          "note: the closed-form model has no ray sampling; degradation is the "
          "fraction of required pages missing\n");
    const lfc::SyntheticSphereSpec spec = lfc::SyntheticSphereSpec::parse(a.synthetic);
    std::printf("model light field %s: %llu pages\n", spec.to_string().c_str(),
                static_cast<unsigned long long>(spec.page_count()));
    const lfc::SyntheticSphereLightField lf(spec);
    r = lfc::run_strategy_bench(lf, &lf, trace, cfg, nullptr, spec.to_string());
  } else {
    const lfc::BenchLightFieldSpec spec = lfc::BenchLightFieldSpec::parse(a.synthetic);
    const std::unique_ptr<lfc::BenchLightField> lf =
        lfc::make_bench_light_field(spec, a.page_test_threads);
    std::printf("light field %s: %u cameras, %u pages of %ux%u texels\n", spec.to_string().c_str(),
                lf->light_field.camera_count(), lf->light_field.layout().page_count(),
                spec.page_size, spec.page_size);
    lfc::RayContributionMeter rays(lf->light_field, spec.viewport_width, spec.viewport_height);
    std::unique_ptr<lfc::ViewPageQuery> holder;
    const lfc::ViewPageQuery& q = backend_query(a, *lf->query, cfg, holder);
    r = lfc::run_strategy_bench(
        q, lf->source.get(), trace, cfg, a.meter == "rays" ? &rays : nullptr,
        spec.to_string() + " (page tests on " + std::to_string(lf->query->threads()) + " threads)");
  }

  const std::filesystem::path out(a.out);
  const std::string md = lfc::bench_summary_markdown(r);
  lfc::write_text_file((out / "frames.csv").string(), lfc::bench_frames_csv(r));
  lfc::write_text_file((out / "timings.csv").string(), lfc::bench_timings_csv(r));
  lfc::write_text_file((out / "summary.md").string(), md);
  lfc::write_text_file((out / "summary.json").string(), lfc::bench_summary_json(r));
#if LFC_HAVE_IO
  lfc::io::write_chart_svg((out / "degradation.svg").string(), degradation_chart(r));
  const char* chart = ", degradation.svg";
#else
  const char* chart = "";
#endif
  std::printf("%s\nwrote frames.csv, timings.csv, summary.md, summary.json%s to %s\n", md.c_str(),
              chart, a.out.c_str());
}

void add_bench_strategies_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = bench_group(app)->add_subcommand(
      "strategies",
      "Compare caching strategies on one trace at one budget (degradation per frame)");
  cmd->footer("Strategies:\n" + lfc::strategy_help());
  auto* lf =
      cmd->add_option("--lf", args->lf_dir, "Light-field store folder (lfcvr lightfield build)")
          ->check(CLI::ExistingDirectory);
  auto* syn = cmd->add_option(
      "--synthetic", args->synthetic,
      "Light field without pixels: spherical:cameras=N,width=W,page=P[,viewport=WxH][,tile=T] "
      "or two-plane:... (product geometry, page testing, ray sampling), or "
      "model:cameras=N,width=W,page=P (closed-form model, fastest)");
  lf->excludes(syn);
  cmd->add_option("--trace", args->trace, "Navigation trace (JSON, lfcvr trace generate)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--strategies", args->strategies, "Comma-separated subset (default: all)")
      ->delimiter(',')
      ->check(CLI::IsMember(lfc::strategy_names()));
  cmd->add_option("--budget", args->budget,
                  "Per-frame budget: N[pages], N KB/MB (deterministic) or N ms (wall clock)")
      ->capture_default_str();
  cmd->add_option("--cache-size", args->cache_size, "Cache capacity (e.g. 256MB, 2GB)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output folder")->required();
  cmd->add_option("--frame-rate", args->frame_rate, "Constant frame rate (default: the trace's)")
      ->check(CLI::Range(1e-3, 1e4));
  cmd->add_option("--future", args->future, "Dead reckoning: predicted frames n (default 8)")
      ->check(CLI::Range(0, 60));
  cmd->add_option("--neighbours", args->neighbours,
                  "probability: neighbourhood steps m per direction (default 2)")
      ->check(CLI::Range(0, 60));
  cmd->add_option("--viewport", args->viewport,
                  "--lf: viewport WxH of page testing and ray sampling")
      ->capture_default_str();
  cmd->add_option("--tile", args->tile, "--lf: page-testing tile size, pixels")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  cmd->add_option("--page-test-threads", args->page_test_threads,
                  "Threads for a frame's page tests (0: the hardware's, up to 8; 1: none); the "
                  "results do not depend on it")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--meter", args->meter,
                  "Degradation: rays (missing ray contribution, by ray sampling) or pages "
                  "(fraction of required pages missing)")
      ->check(CLI::IsMember({"rays", "pages"}))
      ->capture_default_str();
  cmd->add_flag("--no-texels", args->no_texels,
                "Bookkeeping only: do not copy page texels into a slot pool");
  cmd->add_option("--upload-cost", args->upload_cost,
                  "Upload cost under a time budget: cpu (the measured copy), pcie (measured copy "
                  "+ modelled PCIe: 3 us per batch, 55 GB/s) or pcie:GBPS,LATENCY_US")
      ->capture_default_str();
  cmd->add_option("--backend", args->backend,
                  "cpu (slot pool in host memory) or cuda (GPU page tests and the device page "
                  "cache; needs a CUDA build and device)")
      ->check(CLI::IsMember({"cpu", "cuda"}))
      ->capture_default_str();
  cmd->add_option("--plan-ahead", args->plan_ahead,
                  "probability forecasts the next frame on a worker, frames paced at the frame "
                  "rate: auto (time budgets only), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->callback([args, cmd] {
    Args a = *args;
    a.given_viewport = cmd->count("--viewport") > 0;
    a.given_tile = cmd->count("--tile") > 0;
    a.given_meter = cmd->count("--meter") > 0;
    a.given_threads = cmd->count("--page-test-threads") > 0;
    run(a);
  });
}

}  // namespace

LFCVR_COMMAND(add_bench_strategies_command);

}  // namespace lfcvr
