// Timing of page testing and CPU ray sampling at 1280x720 on production-sized light
// fields (no texels needed: the page table maps every page onto a few shared slots).
//   lfc_bench_lightfield [cameras=1000] [page=0 (auto)] [threads=0] [volume=512]
// Prints per-view milliseconds; compare numbers only within one run (shared machines).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"

using namespace lfc;

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
/// CPU time of the calling thread, ms: robust against other processes on a shared machine.
double thread_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
/// CPU time of the whole process (all threads), ms.
double process_ms() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
}  // namespace

int main(int argc, char** argv) {
  const std::uint32_t cameras = argc > 1 ? std::uint32_t(std::atoi(argv[1])) : 1000;
  const std::uint32_t page = argc > 2 ? std::uint32_t(std::atoi(argv[2])) : 0;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 0;
  const int n = argc > 4 ? std::atoi(argv[4]) : 512;
  VolumeGrid grid;
  grid.nx = grid.ny = grid.nz = n;
  LightFieldSpec spec;
  spec.camera_count = cameras;
  spec.page_size = page;
  const auto t_build = std::chrono::steady_clock::now();
  const LightField lf = build_light_field(grid, spec);
  std::printf(
      "light field: %u cameras, texel %.3f, image %ux%u, page %u, %u pages, mean spacing "
      "%.2f, covering bound %.2f (built in %.0f ms)\n",
      lf.camera_count(), lf.texel_size(), lf.camera(0).width, lf.camera(0).height, lf.page_size(),
      lf.layout().page_count(), lf.mean_spacing(), lf.covering_radius_bound(), ms_since(t_build));
  const int w = 1280, h = 720;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<ViewParams> views;
  for (int i = 0; i < 6; ++i) {
    ViewParams v;
    v.azimuth_deg = 360.0 * uni(rng);
    v.elevation_deg = -60.0 + 120.0 * uni(rng);
    v.distance = i % 3 == 0 ? 3.0 : (i % 3 == 1 ? 2.2 : 4.0);  // on, inside, outside U
    v.focus = 0.3 * (uni(rng) - 0.5);
    views.push_back(v);
  }
  // Page table: every page resident in one of 64 shared slots (timing only).
  std::vector<std::int32_t> slots(lf.layout().page_count());
  for (std::size_t p = 0; p < slots.size(); ++p) slots[p] = std::int32_t(p % 64);
  std::vector<std::uint8_t> texels(std::size_t(64) * lf.page_size() * lf.page_size() * 4, 128);
  const PageTableView table{slots.data(), texels.data(), lf.page_size()};
  PageTester tester;
  std::vector<PageIndex> pages;
  for (const double a : {0.0, 1.5, kFullAperture}) {
    for (const std::uint32_t tile : {16u, 64u}) {
      double total = 0.0, cand_ms = 0.0;
      std::size_t count = 0;
      for (ViewParams v : views) {
        v.aperture = a;
        const RenderParams p = make_render_params(v, lf, w, h);
        const double t0 = thread_ms();
        TileCandidates tc;
        build_tile_candidates(lf, p, tile, tc);
        cand_ms += thread_ms() - t0;
        tester.run(lf, p, tc, pages);
        total += thread_ms() - t0;
        count += pages.size();
      }
      std::printf(
          "page testing   aperture %.1f T=%3u: %7.2f CPU ms per view (candidate lists %.2f), "
          "%zu pages per view\n",
          a, tile, total / views.size(), cand_ms / views.size(), count / views.size());
    }
    double render = 0.0, render_cpu = 0.0, missing = 0.0;
    for (ViewParams v : views) {
      v.aperture = a;
      const RenderParams p = make_render_params(v, lf, w, h);
      TileCandidates tc;
      build_tile_candidates(lf, p, 16, tc);
      LightFieldFrame frame;
      CpuRenderOptions opt;
      opt.threads = threads;
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = process_ms();
      render_light_field_cpu(lf, p, tc, table, FallbackView{}, frame, opt);
      render += ms_since(t0);
      render_cpu += process_ms() - c0;
      missing += frame.missing_fraction();
    }
    std::printf(
        "CPU rendering  aperture %.1f: %7.1f ms wall, %7.1f CPU ms per 1280x720 frame "
        "(%d threads)\n",
        a, render / views.size(), render_cpu / views.size(), threads);
  }
  return 0;
}
