#include "bench/cache/strategy_bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/error.h"

namespace lfc {

namespace {

std::string fmt(double v, const char* f = "%.9g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

/// Nearest-rank quantile q of sorted values (0 when empty).
double nearest_rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const std::size_t rank = std::size_t(std::ceil(q * double(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

}  // namespace

BenchSummary summarize(const std::vector<BenchFrame>& frames) {
  BenchSummary s;
  if (frames.empty()) return s;
  std::vector<double> deg;
  deg.reserve(frames.size());
  for (const BenchFrame& f : frames) {
    deg.push_back(f.degradation);
    s.mean_degradation += f.degradation;
    s.worst_degradation = std::max(s.worst_degradation, f.degradation);
    s.mean_hit_rate += f.report.hit_rate();
    s.pages_loaded += f.report.loaded;
    s.mean_strategy_ms += f.report.strategy_ms();
    s.max_strategy_ms = std::max(s.max_strategy_ms, f.report.strategy_ms());
    s.mean_page_test_ms += f.report.page_test_ms;
    s.mean_integrate_ms += f.report.integrate_ms;
    s.mean_select_ms += f.report.select_ms;
    s.mean_upload_ms += f.report.upload_ms;
    s.mean_page_tests += f.report.page_tests;
  }
  const double n = double(frames.size());
  s.mean_degradation /= n;
  s.mean_hit_rate /= n;
  s.mean_strategy_ms /= n;
  s.mean_page_test_ms /= n;
  s.mean_integrate_ms /= n;
  s.mean_select_ms /= n;
  s.mean_upload_ms /= n;
  s.mean_page_tests /= n;
  const auto median = [&](double (*get)(const FrameReport&)) {
    std::vector<double> v;
    v.reserve(frames.size());
    for (const BenchFrame& f : frames) v.push_back(get(f.report));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  s.median_strategy_ms = median([](const FrameReport& r) { return r.strategy_ms(); });
  s.median_page_test_ms = median([](const FrameReport& r) { return r.page_test_ms; });
  s.median_integrate_ms = median([](const FrameReport& r) { return r.integrate_ms; });
  s.median_select_ms = median([](const FrameReport& r) { return r.select_ms; });
  s.median_upload_ms = median([](const FrameReport& r) { return r.upload_ms; });
  std::sort(deg.begin(), deg.end());
  s.p95_degradation = nearest_rank(deg, 0.95);
  std::vector<double> strategy, frame, forecast;
  double forecast_tests = 0.0;
  for (const BenchFrame& f : frames) {
    strategy.push_back(f.report.strategy_ms());
    frame.push_back(f.report.frame_ms());
    if (f.report.forecast_used) {
      ++s.forecast_frames;
      forecast.push_back(f.report.forecast_ms);
      forecast_tests += f.forecast_page_tests;
    }
    if (f.report.forecast_late) ++s.late_frames;
  }
  std::sort(strategy.begin(), strategy.end());
  std::sort(frame.begin(), frame.end());
  std::sort(forecast.begin(), forecast.end());
  s.p99_strategy_ms = nearest_rank(strategy, 0.99);
  s.median_frame_ms = nearest_rank(frame, 0.5);
  s.p99_frame_ms = nearest_rank(frame, 0.99);
  s.max_frame_ms = frame.back();
  if (!forecast.empty()) {
    s.median_forecast_ms = nearest_rank(forecast, 0.5);
    s.p99_forecast_ms = nearest_rank(forecast, 0.99);
    s.max_forecast_ms = forecast.back();
    s.mean_forecast_page_tests = forecast_tests / double(forecast.size());
  }
  return s;
}

StrategyBenchResult run_strategy_bench(const ViewPageQuery& query, const PageSource* source,
                                       const Trace& trace, const StrategyBenchConfig& config,
                                       DegradationMeter* meter,
                                       const std::string& light_field_name) {
  if (trace.frames.empty())
    throw Error("strategy benchmark: trace '" + trace.name + "' has no frames");
  for (std::size_t i = 1; i < trace.frames.size(); ++i)
    if (!(trace.frames[i].time_s > trace.frames[i - 1].time_s))
      throw Error("strategy benchmark: trace '" + trace.name + "' frame " + std::to_string(i) +
                  ": times must increase");
  const double rate = config.frame_rate > 0.0 ? config.frame_rate : trace.frame_rate;
  if (!(rate > 0.0) || !std::isfinite(rate))
    throw Error("strategy benchmark: frame rate must be positive");
  if (source && (source->layout().page_count() != query.layout().page_count() ||
                 source->layout().page_size() != query.layout().page_size()))
    throw Error("strategy benchmark: page source and page query disagree on the layout");

  MissingPageFraction default_meter;
  DegradationMeter& m = meter ? *meter : default_meter;
  const std::vector<std::string> names =
      config.strategies.empty() ? strategy_names() : config.strategies;

  StrategyBenchResult result;
  result.metric = m.metric_name();
  result.trace_name = trace.name;
  result.light_field = light_field_name;
  result.budget = config.budget;
  result.frame_rate = rate;
  result.cache_bytes = config.cache_bytes;
  result.page_count = query.layout().page_count();
  result.upload_cost = config.upload_cost.to_string();
  result.backend = config.backend;
  const bool ahead =
      config.plan_ahead == StrategyBenchConfig::PlanAhead::On ||
      (config.plan_ahead == StrategyBenchConfig::PlanAhead::Auto && !config.budget.deterministic());
  result.plan_ahead = ahead;
  StrategySettings settings = config.settings;
  settings.probability.plan_ahead = ahead;

  for (const std::string& name : names) {
    std::unique_ptr<CacheStrategy> strategy = make_strategy(name, settings);
    PageCache cache(query.layout().page_count(), query.layout().page_size(), config.cache_bytes);
    result.slots = cache.slot_count();
    result.page_bytes = cache.page_bytes();
    std::unique_ptr<SlotUploader> pool;
    if (source) {
      if (config.copy_texels && config.make_uploader) {
        pool = config.make_uploader(cache, *source);  // marks EMPTY pages too
      } else if (config.copy_texels) {
        auto cpu = std::make_unique<CpuSlotPool>(cache, *source);  // also marks EMPTY pages
        // Its memory faulted in before the first frame, as an engine's is while it starts
        // (setup, the same for every strategy; not a frame's upload cost).
        while (!cpu->prefaulted()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        pool = std::move(cpu);
      } else {
        for (PageIndex p = 0; p < cache.page_count(); ++p)
          if (source->page_is_empty(p)) cache.mark_empty(p);
      }
    }
    config.budget.check_fits_a_page(cache.page_bytes());
    CacheFrameDriver driver(cache, query, *strategy, config.budget, rate, pool.get());
    driver.set_upload_cost(config.upload_cost);
    driver.set_frame_pacing(ahead);
    StrategyBenchRun run;
    run.strategy = name;
    run.frames.reserve(trace.frames.size());
    for (std::size_t i = 0; i < trace.frames.size(); ++i) {
      const TraceFrame& tf = trace.frames[i];
      BenchFrame bf;
      bf.index = i;
      bf.time_s = tf.time_s;
      bf.report = driver.step(tf.time_s, tf.view);
      bf.forecast_page_tests = driver.last_plan().forecast_page_tests;
      bf.degradation = m.measure(tf.view, cache, driver);
      run.frames.push_back(bf);
    }
    run.summary = summarize(run.frames);
    result.runs.push_back(std::move(run));
  }
  return result;
}

std::string bench_frames_csv(const StrategyBenchResult& r) {
  std::ostringstream s;
  s << "strategy,frame,time_s," << r.metric
    << ",required,required_empty,hits,hit_rate,missing,loaded,evicted\n";
  for (const StrategyBenchRun& run : r.runs)
    for (const BenchFrame& f : run.frames)
      s << run.strategy << ',' << f.index << ',' << fmt(f.time_s) << ',' << fmt(f.degradation)
        << ',' << f.report.required << ',' << f.report.required_empty << ',' << f.report.hits << ','
        << fmt(f.report.hit_rate()) << ',' << f.report.missing << ',' << f.report.loaded << ','
        << f.report.evicted << '\n';
  return s.str();
}

std::string bench_timings_csv(const StrategyBenchResult& r) {
  std::ostringstream s;
  s << "strategy,frame,page_tests,page_test_ms,integrate_ms,select_ms,strategy_ms,upload_ms,"
       "modelled_upload_ms,frame_ms,forecast_used,forecast_late,forecast_ms,forecast_page_tests,"
       "forecast_wait_ms\n";
  for (const StrategyBenchRun& run : r.runs)
    for (const BenchFrame& f : run.frames)
      s << run.strategy << ',' << f.index << ',' << f.report.page_tests << ','
        << fmt(f.report.page_test_ms, "%.4f") << ',' << fmt(f.report.integrate_ms, "%.4f") << ','
        << fmt(f.report.select_ms, "%.4f") << ',' << fmt(f.report.strategy_ms(), "%.4f") << ','
        << fmt(f.report.upload_ms, "%.4f") << ',' << fmt(f.report.modelled_upload_ms, "%.4f") << ','
        << fmt(f.report.frame_ms(), "%.4f") << ',' << int(f.report.forecast_used) << ','
        << int(f.report.forecast_late) << ',' << fmt(f.report.forecast_ms, "%.4f") << ','
        << f.forecast_page_tests << ',' << fmt(f.report.forecast_wait_ms, "%.4f") << '\n';
  return s.str();
}

std::string bench_summary_markdown(const StrategyBenchResult& r) {
  std::ostringstream s;
  s << "# Strategy benchmark: " << (r.trace_name.empty() ? "trace" : r.trace_name) << "\n\n"
    << "- light field: " << (r.light_field.empty() ? "(unnamed)" : r.light_field) << ", "
    << r.page_count << " pages of " << r.page_bytes << " bytes\n"
    << "- cache: " << r.cache_bytes << " bytes = " << r.slots << " slots\n"
    << "- budget: " << r.budget.to_string() << " per frame ("
    << (r.budget.deterministic() ? "deterministic" : "wall clock") << "), " << fmt(r.frame_rate)
    << " frames/s\n"
    << "- backend: " << r.backend << "\n"
    << "- uploads: " << (r.upload_cost.empty() ? std::string("cpu") : r.upload_cost)
    << (r.upload_cost == "cpu" || r.upload_cost.empty()
            ? " (measured copies)"
            : " (measured host copy + modelled PCIe transfer, GB/s and us per batch)")
    << "\n"
    << "- planning: "
    << (r.plan_ahead ? "probability plans ahead on a worker; frames paced at the frame rate"
                     : "every strategy plans on the frame's critical path")
    << "\n"
    << "- degradation: " << r.metric
    << (r.metric == "missing_page_fraction"
            ? " (fraction of the frame's required non-empty pages not resident; not yet "
              "weighted by ray contributions)"
        : r.metric == "missing_ray_contribution"
            ? " (weights of rays whose full-resolution page is not resident over all "
              "required ray weights, by ray sampling; DESIGN.md section 3)"
            : "")
    << "\n\n"
    << "| strategy | mean degradation | worst | p95 | mean hit rate | pages loaded |\n"
    << "|---|---|---|---|---|---|\n";
  for (const StrategyBenchRun& run : r.runs) {
    const BenchSummary& m = run.summary;
    s << "| " << run.strategy << " | " << fmt(100.0 * m.mean_degradation, "%.2f") << " % | "
      << fmt(100.0 * m.worst_degradation, "%.2f") << " % | "
      << fmt(100.0 * m.p95_degradation, "%.2f") << " % | " << fmt(100.0 * m.mean_hit_rate, "%.1f")
      << " % | " << m.pages_loaded << " |\n";
  }
  s << "\nStrategy time per frame, ms (medians over the frames; max of the total; this "
       "machine, wall clock):\n\n"
    << "| strategy | page tests | page testing | integration | selection | strategy total | "
       "max total | upload |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const StrategyBenchRun& run : r.runs) {
    const BenchSummary& m = run.summary;
    s << "| " << run.strategy << " | " << fmt(m.mean_page_tests, "%.1f") << " | "
      << fmt(m.median_page_test_ms, "%.3f") << " | " << fmt(m.median_integrate_ms, "%.3f") << " | "
      << fmt(m.median_select_ms, "%.3f") << " | " << fmt(m.median_strategy_ms, "%.3f") << " | "
      << fmt(m.max_strategy_ms, "%.3f") << " | " << fmt(m.median_upload_ms, "%.3f") << " |\n";
  }
  s << "\nStep times, ms (median / p99 / max over the frames): the strategy's critical path, the "
       "frame's own time (strategy + uploads: what a time budget charges), and the forecast "
       "made on the worker when planning ahead (off the critical path):\n\n"
    << "| strategy | mean degradation | strategy step | frame | forecast (worker) | forecasts "
       "used / late |\n"
    << "|---|---|---|---|---|---|\n";
  for (const StrategyBenchRun& run : r.runs) {
    const BenchSummary& m = run.summary;
    s << "| " << run.strategy << " | " << fmt(100.0 * m.mean_degradation, "%.2f") << " % | "
      << fmt(m.median_strategy_ms, "%.3f") << " / " << fmt(m.p99_strategy_ms, "%.3f") << " / "
      << fmt(m.max_strategy_ms, "%.3f") << " | " << fmt(m.median_frame_ms, "%.3f") << " / "
      << fmt(m.p99_frame_ms, "%.3f") << " / " << fmt(m.max_frame_ms, "%.3f") << " | ";
    if (m.forecast_frames > 0)
      s << fmt(m.median_forecast_ms, "%.3f") << " / " << fmt(m.p99_forecast_ms, "%.3f") << " / "
        << fmt(m.max_forecast_ms, "%.3f");
    else
      s << "-";
    s << " | " << m.forecast_frames << " / " << m.late_frames << " |\n";
  }
  return s.str();
}

std::string bench_summary_json(const StrategyBenchResult& r) {
  nlohmann::json j;
  j["trace"] = r.trace_name;
  j["light_field"] = r.light_field;
  j["metric"] = r.metric;
  j["budget"] = r.budget.to_string();
  j["deterministic"] = r.budget.deterministic();
  j["frame_rate"] = r.frame_rate;
  j["cache_bytes"] = r.cache_bytes;
  j["slots"] = r.slots;
  j["page_count"] = r.page_count;
  j["page_bytes"] = r.page_bytes;
  j["upload_cost"] = r.upload_cost;
  j["backend"] = r.backend;
  j["plan_ahead"] = r.plan_ahead;
  nlohmann::json runs = nlohmann::json::array();
  for (const StrategyBenchRun& run : r.runs) {
    const BenchSummary& m = run.summary;
    runs.push_back({{"strategy", run.strategy},
                    {"frames", run.frames.size()},
                    {"mean_degradation", m.mean_degradation},
                    {"worst_degradation", m.worst_degradation},
                    {"p95_degradation", m.p95_degradation},
                    {"mean_hit_rate", m.mean_hit_rate},
                    {"pages_loaded", m.pages_loaded},
                    {"mean_strategy_ms", m.mean_strategy_ms},
                    {"max_strategy_ms", m.max_strategy_ms},
                    {"median_strategy_ms", m.median_strategy_ms},
                    {"median_page_test_ms", m.median_page_test_ms},
                    {"median_integrate_ms", m.median_integrate_ms},
                    {"median_select_ms", m.median_select_ms},
                    {"median_upload_ms", m.median_upload_ms},
                    {"mean_page_test_ms", m.mean_page_test_ms},
                    {"mean_integrate_ms", m.mean_integrate_ms},
                    {"mean_select_ms", m.mean_select_ms},
                    {"mean_upload_ms", m.mean_upload_ms},
                    {"mean_page_tests", m.mean_page_tests},
                    {"p99_strategy_ms", m.p99_strategy_ms},
                    {"median_frame_ms", m.median_frame_ms},
                    {"p99_frame_ms", m.p99_frame_ms},
                    {"max_frame_ms", m.max_frame_ms},
                    {"forecast_frames", m.forecast_frames},
                    {"late_frames", m.late_frames},
                    {"median_forecast_ms", m.median_forecast_ms},
                    {"p99_forecast_ms", m.p99_forecast_ms},
                    {"max_forecast_ms", m.max_forecast_ms},
                    {"mean_forecast_page_tests", m.mean_forecast_page_tests}});
  }
  j["strategies"] = runs;
  return j.dump(2) + "\n";
}

}  // namespace lfc
