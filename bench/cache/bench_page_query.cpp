// Per-call cost and tightness of page testing (LightFieldPageQuery::pages_for_view) along a
// navigation trace, on the strategy benchmark's light fields (bench_light_field.h):
//   lfc_bench_page_query TRACE.json [SPEC] [EVERY=1] [TIGHTNESS=0]
// SPEC as `lfcvr bench strategies --synthetic` (default the strategy study's
// spherical:cameras=1000,width=640,page=64). Every EVERY-th frame is tested once; with
// TIGHTNESS=1 the pages ray sampling reads (T = 16 lists, every pixel) are compared with
// the tested ones (a lost page fails the run) and PageTester's work counters are printed.
// Prints thread CPU milliseconds per call: median, 90th percentile, max, mean; pages per
// call; tested/read. (valgrind --tool=callgrind counts instructions deterministically.)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "bench/cache/bench_light_field.h"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/trace/trace_json.h"

using namespace lfc;

namespace {
double thread_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::size_t(q * double(v.size() - 1) + 0.5)];
}
}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::fprintf(stderr, "usage: lfc_bench_page_query TRACE.json [SPEC] [EVERY] [TIGHTNESS]\n");
      return 2;
    }
    const Trace trace = read_trace(argv[1]);
    const std::string spec_text = argc > 2 ? argv[2] : "spherical:cameras=1000,width=640,page=64";
    const int every = argc > 3 ? std::max(1, std::atoi(argv[3])) : 1;
    const bool tight = argc > 4 && std::atoi(argv[4]) != 0;
    const auto bench = make_bench_light_field(BenchLightFieldSpec::parse(spec_text));
    const LightField& lf = bench->light_field;
    const LightFieldPageQuery& q = *bench->query;
    std::printf("%s: %zu frames, light field %s, %u pages\n", trace.name.c_str(),
                trace.frames.size(), bench->spec.to_string().c_str(), lf.layout().page_count());
    std::vector<double> ms;
    std::vector<PageIndex> tested, read;
    double pages = 0.0, t_sum = 0.0, r_sum = 0.0, ratio_max = 0.0;
    int worst = -1;
    PageTester tester;
    double rects = 0.0, footprints = 0.0, covered = 0.0, pixel_fp = 0.0;
    for (std::size_t f = 0; f < trace.frames.size(); f += std::size_t(every)) {
      const ViewParams& v = trace.frames[f].view;
      const double t0 = thread_ms();
      q.pages_for_view(v, tested);
      ms.push_back(thread_ms() - t0);
      if (worst < 0 || ms.back() > ms[std::size_t(worst)]) worst = int(ms.size() - 1);
      pages += double(tested.size());
      if (tight) {
        const RenderParams p = make_render_params(v, lf, q.width(), q.height());
        std::vector<PageIndex> again;
        tester.run(lf, p, q.tile_size(), again);
        LFC_CHECK_MSG(again == tested, "frame " << f << ": PageTester differs from the query");
        const PageTester::Stats& st = tester.stats();
        rects += double(st.rects);
        footprints += double(st.footprints);
        covered += double(st.covered);
        pixel_fp += double(st.pixel_footprints);

        TileCandidates tc;
        build_tile_candidates(lf, p, 16, tc);
        pages_read_exact(lf, p, tc, read);
        LFC_CHECK_MSG(std::includes(tested.begin(), tested.end(), read.begin(), read.end()),
                      "frame " << f << ": a page read is not tested");
        t_sum += double(tested.size());
        r_sum += double(read.size());
        if (!read.empty()) ratio_max = std::max(ratio_max, double(tested.size()) / read.size());
      }
    }
    double mean = 0.0;
    for (const double m : ms) mean += m;
    mean /= double(ms.size());
    std::printf(
        "pages_for_view: %zu calls, CPU ms per call median %.3f, p90 %.3f, max %.3f (call %d), "
        "mean %.3f; %.0f pages per call\n",
        ms.size(), quantile(ms, 0.5), quantile(ms, 0.9), ms[std::size_t(worst)], worst * every,
        mean, pages / double(ms.size()));
    if (tight)
      std::printf(
          "work per call: %.0f rectangles, %.0f footprints (%.0f covered already), %.0f "
          "pixel footprints\n",
          rects / double(ms.size()), footprints / double(ms.size()), covered / double(ms.size()),
          pixel_fp / double(ms.size()));
    if (tight)
      std::printf("tightness: tested/read pooled %.3f, max %.2f (read %.0f pages per call)\n",
                  t_sum / r_sum, ratio_max, r_sum / double(ms.size()));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfc_bench_page_query: error: %s\n", e.what());
    return 1;
  }
}
