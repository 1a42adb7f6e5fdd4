#include "bench/cuda/bench_gpu.cuh"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>

#include "cuda/compositor/compositor.cuh"
#include "cuda/device.cuh"
#include "cuda/gpu_memory.cuh"
#include "cuda/cache/page_cache.cuh"
#include "cuda/lightfield/page_testing.cuh"
#include "cuda/lightfield/ray_sampling.cuh"
#include "cuda/metrics/ssim.cuh"
#include "bench/cuda/timing.cuh"
#include "bench/cache/bench_light_field.h"
#include "bench/cache/strategy_bench.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/render_params.h"
#include "vtklfc/core/stats.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc::bench {

using namespace lfc::cuda;

void GpuBenchReport::add(const std::string& group, const std::string& name, double value,
                         const std::string& unit, const std::string& note) {
  rows.push_back({group, name, value, unit, note});
}

void GpuBenchReport::print(std::FILE* out) const {
  std::size_t wg = 5, wn = 4;
  for (const GpuBenchRow& r : rows) {
    wg = std::max(wg, r.group.size());
    wn = std::max(wn, r.name.size());
  }
  std::fprintf(out, "device: %s\n", device.c_str());
  std::fprintf(out, "%-*s  %-*s  %12s  %-6s  %s\n", int(wg), "group", int(wn), "name", "value",
               "unit", "note");
  for (const GpuBenchRow& r : rows)
    std::fprintf(out, "%-*s  %-*s  %12.4g  %-6s  %s\n", int(wg), r.group.c_str(), int(wn),
                 r.name.c_str(), r.value, r.unit.c_str(), r.note.c_str());
}

namespace {
std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    o += c;
  }
  return o;
}
std::string fmt(double v, int prec = 3) {
  std::ostringstream o;
  o.precision(prec);
  o << std::fixed << v;
  return o.str();
}
}  // namespace

std::string GpuBenchReport::to_json() const {
  std::ostringstream o;
  o.precision(9);
  o << "{\n  \"device\": \"" << json_escape(device) << "\",\n  \"d2d_gbps\": " << d2d_gbps
    << ",\n  \"h2d_gbps\": " << h2d_gbps << ",\n  \"host_copy_gbps\": " << host_copy_gbps
    << ",\n  \"rows\": [\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const GpuBenchRow& r = rows[i];
    o << "    {\"group\": \"" << json_escape(r.group) << "\", \"name\": \"" << json_escape(r.name)
      << "\", \"value\": " << r.value << ", \"unit\": \"" << json_escape(r.unit)
      << "\", \"note\": \"" << json_escape(r.note) << "\"}" << (i + 1 < rows.size() ? "," : "")
      << "\n";
  }
  o << "  ]\n}\n";
  return o.str();
}

namespace {

// A plain vectorized copy kernel: the device-memory ceiling as a kernel sees it.
__global__ void copy_kernel(const uint4* __restrict__ src, uint4* __restrict__ dst, std::size_t n) {
  for (std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x; i < n;
       i += std::size_t(gridDim.x) * blockDim.x)
    dst[i] = src[i];
}

int reps(const GpuBenchOptions& o, int full) {
  if (o.repeats > 0) return o.repeats;
  return o.quick ? std::max(3, full / 10) : full;
}

}  // namespace

void bench_copy_ceilings(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  const std::size_t d2d_bytes = options.quick ? (64u << 20) : (std::size_t(1) << 30);
  DeviceBuffer<std::uint8_t> a(d2d_bytes, "bandwidth source"), b(d2d_bytes, "bandwidth target");
  a.fill_bytes(0x5a, stream);
  const double ms_memcpy = time_median_ms(stream, 2, reps(options, 20), [&] {
    LFC_CUDA_CHECK(
        cudaMemcpyAsync(b.data(), a.data(), d2d_bytes, cudaMemcpyDeviceToDevice, stream));
  });
  int sms = 0;
  LFC_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, 0));
  const std::size_t n16 = d2d_bytes / 16;
  const double ms_kernel = time_median_ms(stream, 2, reps(options, 20), [&] {
    copy_kernel<<<sms * 8, 512, 0, stream>>>(reinterpret_cast<const uint4*>(a.data()),
                                             reinterpret_cast<uint4*>(b.data()), n16);
    LFC_CUDA_CHECK_LAUNCH();
  });
  const double gb_memcpy = 2.0 * double(d2d_bytes) / (ms_memcpy * 1e6);
  const double gb_kernel = 2.0 * double(d2d_bytes) / (ms_kernel * 1e6);
  report.d2d_gbps = std::max(gb_memcpy, gb_kernel);
  report.add("copy", "d2d cudaMemcpy", gb_memcpy, "GB/s",
             "read+write of " + std::to_string(d2d_bytes >> 20) + " MiB");
  report.add("copy", "d2d copy kernel", gb_kernel, "GB/s", "uint4 grid-stride, read+write");

  const std::size_t h2d_bytes = options.quick ? (32u << 20) : (256u << 20);
  PinnedBuffer<std::uint8_t> h(h2d_bytes, "bandwidth pinned source");
  std::memset(h.data(), 0x3c, h2d_bytes);
  const double ms_h2d = time_median_ms(stream, 2, reps(options, 10), [&] {
    LFC_CUDA_CHECK(cudaMemcpyAsync(a.data(), h.data(), h2d_bytes, cudaMemcpyHostToDevice, stream));
  });
  report.h2d_gbps = double(h2d_bytes) / (ms_h2d * 1e6);
  report.add("copy", "h2d pinned, one copy", report.h2d_gbps, "GB/s",
             std::to_string(h2d_bytes >> 20) + " MiB: the upload ceiling");

  // The host side of staging: memcpy from ordinary memory into pinned memory, 1 and 8
  // threads (each thread its own slice), best of a few rounds.
  std::vector<std::uint8_t> src(h2d_bytes, 0x21);
  for (int threads : {1, 8}) {
    double best = 1e30;
    for (int round = 0; round < 3; ++round) {
      const double t0 = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now().time_since_epoch())
                            .count();
      std::vector<std::thread> pool;
      const std::size_t slice = h2d_bytes / std::size_t(threads);
      for (int t = 0; t < threads; ++t)
        pool.emplace_back(
            [&, t] { std::memcpy(h.data() + t * slice, src.data() + t * slice, slice); });
      for (std::thread& t : pool) t.join();
      const double t1 = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now().time_since_epoch())
                            .count();
      best = std::min(best, t1 - t0);
    }
    const double gb = double(h2d_bytes) / (best * 1e6);
    if (threads == 8) report.host_copy_gbps = gb;
    report.add(
        "copy",
        "host memcpy to pinned, " + std::to_string(threads) + " thread" + (threads > 1 ? "s" : ""),
        gb, "GB/s", "pageable -> pinned: the host side of staging");
  }
}

namespace {

// Pages in ordinary (pageable) host memory, as a page store holds them: a few hundred MB of
// distinct pages, page p reads slot p % stored.
class HostPageSource : public PageSource {
 public:
  HostPageSource(std::uint32_t page_side, std::uint32_t tiles, std::size_t stored_bytes)
      : layout_({tiles * page_side}, {tiles * page_side}, page_side),
        page_bytes_(std::size_t(page_side) * page_side * 4) {
    stored_ = std::max<std::size_t>(
        1, std::min<std::size_t>(layout_.page_count(), stored_bytes / page_bytes_));
    data_.resize(stored_ * page_bytes_);
    for (std::size_t i = 0; i < data_.size(); ++i) data_[i] = std::uint8_t((i * 2654435761u) >> 24);
  }
  const PageLayout& layout() const override { return layout_; }
  bool page_is_empty(PageIndex) const override { return false; }
  void read_page(PageIndex page, std::uint8_t* dst) const override {
    std::memcpy(dst, data_.data() + (page % stored_) * page_bytes_, page_bytes_);
  }

 private:
  PageLayout layout_;
  std::size_t page_bytes_, stored_;
  std::vector<std::uint8_t> data_;
};

double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void bench_page_uploads(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  const std::size_t total = options.quick ? (16u << 20) : (128u << 20);
  for (std::uint32_t side : options.page_sides) {
    const std::size_t page_bytes = std::size_t(side) * side * 4;
    const std::size_t n = std::max<std::size_t>(1, total / page_bytes);
    const std::string kb = std::to_string(page_bytes >> 10) + "K";
    PinnedBuffer<std::uint8_t> h(n * page_bytes, "upload benchmark pages");
    for (std::size_t i = 0; i < h.size(); ++i) h[i] = std::uint8_t(i * 2654435761u >> 24);
    DeviceBuffer<std::uint8_t> slots(2 * n * page_bytes, "upload benchmark slots");
    std::vector<std::size_t> slot(2 * n);
    std::iota(slot.begin(), slot.end(), std::size_t(0));
    std::shuffle(slot.begin(), slot.end(), std::mt19937(side));
    // Plain: one cudaMemcpyAsync per page (pinned) into its (random) slot.
    const double ms_plain = time_median_ms(stream, 1, reps(options, 10), [&] {
      for (std::size_t i = 0; i < n; ++i)
        LFC_CUDA_CHECK(cudaMemcpyAsync(slots.data() + slot[i] * page_bytes,
                                       h.data() + i * page_bytes, page_bytes,
                                       cudaMemcpyHostToDevice, stream));
    });
    // The same bytes as one copy: the link at its best for this batch.
    const double ms_one = time_median_ms(stream, 1, reps(options, 10), [&] {
      LFC_CUDA_CHECK(
          cudaMemcpyAsync(slots.data(), h.data(), n * page_bytes, cudaMemcpyHostToDevice, stream));
    });
    const double bytes = double(n * page_bytes);
    const double gb_plain = bytes / (ms_plain * 1e6), gb_one = bytes / (ms_one * 1e6);
    const std::string batch = std::to_string(n) + " pages of " + kb;
    report.add("upload", "plain memcpy per page " + kb, gb_plain, "GB/s",
               batch + ", pinned; " + fmt(100.0 * gb_plain / report.h2d_gbps, 1) + "% of h2d");
    report.add("upload", "same bytes, one memcpy " + kb, gb_one, "GB/s",
               fmt(100.0 * gb_one / report.h2d_gbps, 1) + "% of h2d");
    slots = DeviceBuffer<std::uint8_t>();
    h = PinnedBuffer<std::uint8_t>();

    // The device page cache: pages from pageable host memory (a page store) through the
    // staging ring, batched copies, scatter kernel and index entries. Two settings:
    //  staged   - the whole batch staged first, one flush at publish: device time only;
    //  streamed - 8 MB flushes overlapping the host's staging: end-to-end wall time.
    const std::uint32_t tiles = std::uint32_t(std::ceil(std::sqrt(double(4 * n))));
    const HostPageSource src(side, tiles, std::min<std::size_t>(256u << 20, 2 * n * page_bytes));
    const PageIndex pages = src.layout().page_count();
    const int threads_of_mode[] = {1, 1, 4, 8, 16};
    for (int mode = 0; mode < 5; ++mode) {
      DeviceCacheSettings ds;
      ds.staging_threads = threads_of_mode[mode];
      ds.request_bytes = std::uint64_t(n) * page_bytes;
      ds.staging_bytes = mode == 0 ? std::uint64_t(n) * page_bytes : (64ull << 20);
      ds.flush_bytes = mode == 0 ? 0 : (8ull << 20);
      DevicePageCache dev(pages, side, ds);
      PageCache cache(pages, side, dev.capacity_bytes());
      dev.attach(cache, src);
      std::vector<SlotAssignment> batch;
      std::vector<double> dev_ms, host_ms, wall_ms;
      Event start(true), stop(true);
      const int rounds = reps(options, 8) + 1;
      for (int r = 0; r < rounds; ++r) {
        cache.begin_frame(std::uint64_t(r + 1));
        cache.evict_all();
        batch.clear();
        const PageIndex first = PageIndex((r % 2) * n);  // alternate two page sets
        for (std::size_t i = 0; i < n; ++i) {
          const PageIndex p = first + PageIndex(i);
          const std::int32_t s = cache.start_load(p);
          batch.push_back({p, s});
        }
        if (mode != 0) start.record(dev.upload_stream());
        const double t0 = now_ms();
        dev.upload(batch.data(), batch.size());
        const double t1 = now_ms();
        for (const SlotAssignment& a : batch) cache.commit_load(a.page);
        if (mode == 0) start.record(dev.upload_stream());
        dev.publish();
        stop.record(dev.upload_stream());
        stop.synchronize();
        const double t2 = now_ms();
        if (r == 0) continue;  // warm-up
        dev_ms.push_back(stop.elapsed_ms_since(start));
        host_ms.push_back(t1 - t0);
        wall_ms.push_back(t2 - t0);
      }
      if (mode == 0) {
        const double gb = bytes / (median(dev_ms) * 1e6);
        report.add("upload", "device cache, device part " + kb, gb, "GB/s",
                   fmt(100.0 * gb / report.h2d_gbps, 1) +
                       "% of h2d (target >= 80%); copy + scatter + entries of " +
                       std::to_string(batch.size()) + " staged pages, " +
                       std::to_string(dev.stats().copies / std::uint64_t(rounds)) +
                       " copy per frame");
        const double gh = bytes / (median(host_ms) * 1e6);
        report.add("upload", "host staging memcpy " + kb, gh, "GB/s",
                   "PageSource::read_page into the pinned ring, one thread");
      } else {
        const double gb = bytes / (median(wall_ms) * 1e6);
        report.add("upload",
                   "device cache, end to end, " + std::to_string(ds.staging_threads) +
                       (ds.staging_threads > 1 ? " threads " : " thread ") + kb,
                   gb, "GB/s",
                   fmt(100.0 * gb / report.h2d_gbps, 1) + "% of h2d, " +
                       fmt(100.0 * gb / std::min(report.h2d_gbps, report.host_copy_gbps), 1) +
                       "% of min(h2d, 8-thread host memcpy); staging overlapped with 8 MB copies, "
                       "wall clock");
      }
    }
  }
}

namespace {

struct PageInfo {
  std::uint32_t camera, tx, ty, width, height;
};

// Procedural premultiplied texels of page blockIdx.x (one block row of texels per
// blockIdx.y step): a pattern that varies per camera and texel, zero outside the image.
__global__ void fill_pages(const PageInfo* info, std::uint32_t P, std::uint8_t* slots,
                           const std::int32_t* table) {
  const std::uint32_t page = blockIdx.x;
  const std::int32_t slot = table[page];
  if (slot < 0) return;
  const PageInfo pi = info[page];
  uchar4* dst = reinterpret_cast<uchar4*>(slots) + std::uint64_t(slot) * P * P;
  for (std::uint32_t i = threadIdx.x; i < P * P; i += blockDim.x) {
    const std::uint32_t x = pi.tx * P + i % P, y = pi.ty * P + i / P;
    uchar4 t = make_uchar4(0, 0, 0, 0);
    if (x < pi.width && y < pi.height) {
      const std::uint32_t a = 96u + ((x / 7u + y / 5u + pi.camera * 13u) % 160u);
      t = make_uchar4(std::uint8_t(a * ((x + pi.camera) & 255u) / 255u),
                      std::uint8_t(a * ((y * 3u) & 255u) / 255u),
                      std::uint8_t(a * ((x ^ y) & 255u) / 255u), std::uint8_t(a));
    }
    dst[i] = t;
  }
}

}  // namespace

void bench_lf_render(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  VolumeGrid grid;
  grid.nx = grid.ny = 512;
  grid.nz = 256;
  LightFieldSpec spec;
  spec.camera_count = options.quick ? 256 : options.cameras;
  spec.viewport_width = options.width;
  spec.viewport_height = options.height;
  const LightField lf = build_light_field(grid, spec);
  const PageIndex pages = lf.layout().page_count();
  const std::uint32_t P = lf.page_size();
  const std::uint64_t page_bytes = std::uint64_t(P) * P * 4;

  // Page table: pages whose centre lies outside the ellipse inscribed in the camera image
  // are EMPTY (the corners around a volume's silhouette); every other page has slot p.
  std::vector<PageInfo> info(pages);
  std::vector<std::int32_t> all(pages);
  std::uint64_t nonempty = 0;
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    const CameraPages& cp = lf.layout().camera(k);
    for (std::uint32_t ty = 0; ty < cp.tiles_y; ++ty)
      for (std::uint32_t tx = 0; tx < cp.tiles_x; ++tx) {
        const PageIndex p = cp.first_page + ty * cp.tiles_x + tx;
        info[p] = {k, tx, ty, cp.width, cp.height};
        const double u = (tx + 0.5) * P / cp.width - 0.5, v = (ty + 0.5) * P / cp.height - 0.5;
        const bool empty = u * u + v * v > 0.25 * 1.1;
        all[p] = empty ? kEmptyPage : std::int32_t(p);
        nonempty += !empty;
      }
  }
  std::vector<std::int32_t> partial = all;
  std::mt19937 rng(5);
  for (std::int32_t& e : partial)
    if (e >= 0 && (rng() & 1u)) e = kNotResident;
  DeviceBuffer<PageInfo> d_info(pages, "page info");
  d_info.upload(info.data(), pages, stream);
  DeviceBuffer<std::int32_t> d_all(pages, "table: all resident"), d_partial(pages, "table: half");
  d_all.upload(all.data(), pages, stream);
  d_partial.upload(partial.data(), pages, stream);
  DeviceBuffer<std::uint8_t> d_slots(std::uint64_t(pages) * page_bytes, "light-field slots");
  fill_pages<<<pages, 256, 0, stream>>>(d_info.data(), P, d_slots.data(), d_all.data());
  LFC_CUDA_CHECK_LAUNCH();

  FallbackLightField fb(lf);
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) {
    const FallbackImageInfo& im = fb.info(k);
    std::uint8_t* t = fb.image(k);
    for (std::uint32_t y = 0; y < im.height; ++y)
      for (std::uint32_t x = 0; x < im.width; ++x) {
        std::uint8_t* q = t + 4 * (std::size_t(y) * im.width + x);
        const std::uint32_t a = 96u + ((x + y + k) % 160u);
        q[0] = std::uint8_t(a * (x & 255u) / 255u);
        q[1] = std::uint8_t(a * (y & 255u) / 255u);
        q[2] = std::uint8_t(a / 2);
        q[3] = std::uint8_t(a);
      }
    fb.mark_filled(k);
  }
  const DeviceLightField dlf(lf, &fb);
  stream.synchronize();
  const PageTableView t_all{d_all.data(), d_slots.data(), P},
      t_partial{d_partial.data(), d_slots.data(), P};
  report.add("render", "synthetic light field", double(lf.camera_count()), "cameras",
             std::to_string(pages) + " pages of " + std::to_string(page_bytes >> 10) + " KB (" +
                 std::to_string(nonempty) + " non-empty, " +
                 fmt(double(nonempty * page_bytes) / double(1ull << 30), 2) +
                 " GiB resident), images ~" + std::to_string(lf.camera(0).width) + "x" +
                 std::to_string(lf.camera(0).height) + ", fallback " +
                 fmt(double(dlf.fallback_bytes()) / double(1 << 20), 1) + " MiB");

  LightFieldRenderer r(dlf, options.width, options.height);
  const std::string res = std::to_string(options.width) + "x" + std::to_string(options.height);
  const struct {
    const char* name;
    double aperture;
  } apertures[] = {{"smallest", 0.0}, {"medium", 0.5 * kFullAperture}, {"full", kFullAperture}};
  for (const auto& a : apertures) {
    ViewParams v;
    v.aperture = a.aperture;
    const RenderParams params = make_render_params(v, lf, options.width, options.height);
    TileCandidates tiles;
    std::vector<double> cpu_ms;
    for (int i = 0; i < (options.quick ? 2 : 5); ++i) {
      const double t0 = now_ms();
      build_tile_candidates(lf, params, 16, tiles);
      cpu_ms.push_back(now_ms() - t0);
    }
    const double per_tile = double(tiles.cameras.size()) / double(tiles.offsets.size() - 1);
    report.add("render", std::string("tile candidates (CPU) ") + a.name, median(cpu_ms), "ms",
               "aperture " + fmt(a.aperture, 1) + ": " + fmt(per_tile, 1) +
                   " cameras per 16x16 tile; build_tile_candidates, host, one thread");
    std::vector<PageIndex> read;
    r.pages_read(params, tiles, read, stream);
    // The device-built lists of the same view (T = 16) and their build time alone.
    const double gpu_lists_ms =
        time_median_ms(stream, 3, reps(options, 40), [&] { r.build_device_lists(params, stream); });
    report.add("render", std::string("tile candidates (GPU) ") + a.name, gpu_lists_ms, "ms",
               "records + lists on the device (frame_prep_kernel), " +
                   fmt(median(cpu_ms) / gpu_lists_ms, 0) + "x faster than the host build");
    // Variants, in this order (scripts/gpu/device-run.sh counts launches of
    // render_tile_kernel to profile the full-aperture frames):
    //   0 host lists, all   1 host lists, half   2 device lists, all   3 device lists, half
    // (the first kernel and the Fast build, measured until 1495e42, are in docs/benchmarks.md)
    double floor_all_ms = 0.0, floor_half_ms = 0.0;
    for (int variant = 0; variant < 4; ++variant) {
      const bool half = variant == 1 || variant == 3;
      const bool device_lists = variant >= 2;
      const PageTableView& table = half ? t_partial : t_all;
      const double ms = time_median_ms(stream, 3, reps(options, 40), [&] {
        if (device_lists)
          r.render(params, table, stream);
        else
          r.render(params, tiles, table, stream);
      });
      double req = 0.0, miss = 0.0;
      std::uint64_t uncertain = 0;
      r.frame_sums(req, miss, uncertain);
      const std::string what = std::string("LF ") + a.name + ", exact" +
                               (device_lists ? ", GPU lists, " : ", host lists, ") +
                               (half ? "half " : "all ") + res;
      const double floor_ms = half ? floor_half_ms : floor_all_ms;
      if (!device_lists) {
        std::uint64_t full = 0, fbt = 0;
        r.texels_touched(params, tiles, table, full, fbt, stream);
        const double px = double(options.width) * options.height;
        const double bytes = 4.0 * double(full) + 4.0 * double(fbt) + 9.0 * px +
                             double(r.tile_bytes()) + 4.0 * double(read.size());
        const double f = bytes / (report.d2d_gbps * 1e6);
        (half ? floor_half_ms : floor_all_ms) = f;
        report.add("render", what, ms, "ms",
                   "floor " + fmt(f * 1e3, 1) + " us = " + fmt(bytes / 1e6, 1) + " MB (" +
                       fmt(4.0 * full / 1e6, 1) + " MB full texels, " + fmt(4.0 * fbt / 1e6, 1) +
                       " MB fallback, " + fmt(9.0 * px / 1e6, 1) + " MB out) at the d2d rate; " +
                       fmt(ms / f, 1) + "x floor; missing " +
                       fmt(100.0 * (req > 0 ? miss / req : 0.0), 1) + "%; " +
                       std::to_string(read.size()) + " pages read");
        continue;
      }
      report.add("render", what, ms, "ms",
                 fmt(ms / floor_ms, 1) + "x floor; includes the device list build");
    }
  }
}

void bench_strategy_step(const GpuBenchOptions& options, GpuBenchReport& report) {
  for (std::uint32_t target : options.strategy_pages) {
    SyntheticSphereSpec spec;
    spec.page_size = 64;
    spec.width = target < 50000 ? 256 : (target < 500000 ? 512 : 1024);
    const std::uint32_t per_camera = (spec.width / spec.page_size) * (spec.width / spec.page_size);
    spec.cameras = std::max<std::uint32_t>(20, (target + per_camera - 1) / per_camera);
    const SyntheticSphereLightField lf(spec);
    TraceSpec ts;
    ts.kind = "orbit";
    ts.frames = options.quick ? 12 : 50;
    ts.start.aperture = 1.0;
    const Trace trace = generate_trace(ts);
    StrategyBenchConfig c;
    c.strategies = {"probability", "lru"};
    c.budget = Budget::pages(64);
    const std::uint64_t page_bytes = std::uint64_t(spec.page_size) * spec.page_size * 4;
    c.cache_bytes = std::max<std::uint64_t>(1, lf.layout().page_count() / 4) * page_bytes;
    c.copy_texels = false;
    const StrategyBenchResult res =
        run_strategy_bench(lf, nullptr, trace, c, nullptr, spec.to_string());
    for (const StrategyBenchRun& run : res.runs) {
      const BenchSummary& s = run.summary;
      report.add("strategy",
                 run.strategy + " step, " + std::to_string(lf.layout().page_count()) + " pages",
                 s.mean_strategy_ms, "ms",
                 "max " + fmt(s.max_strategy_ms, 2) + " ms; " + fmt(s.mean_page_tests, 0) +
                     " page tests/frame: test " + fmt(s.mean_page_test_ms, 3) + ", integrate " +
                     fmt(s.mean_integrate_ms, 3) + ", select " + fmt(s.mean_select_ms, 3) +
                     " ms (CPU; synthetic sphere " + std::to_string(spec.cameras) +
                     " cameras, cache 1/4)");
    }
  }
  bench_strategy_gpu_page_test(options, report);
}

// The probability step on a real light field's geometry at about 10^6 pages with the page
// test on the CPU (LightFieldPageQuery, its worker pool) and on the GPU (DevicePageQuery,
// the same page lists), over an orbit, the session trace (zooms, tilts, jumps) and a
// zoom-in: mean page-test ms and step ms per frame, GPU against CPU in one run.
void bench_strategy_gpu_page_test(const GpuBenchOptions& options, GpuBenchReport& report) {
  BenchLightFieldSpec spec;
  spec.cameras = 2430;  // 412 pages of 32 x 32 per camera at W = 640: ~10^6 pages
  spec.width = 640;
  spec.page_size = 32;
  const std::unique_ptr<BenchLightField> bl = make_bench_light_field(spec);
  const LightField& lf = bl->light_field;
  const DevicePageQuery gpu(lf, spec.viewport_width, spec.viewport_height, spec.tile_size);
  const std::string pages = std::to_string(lf.layout().page_count());
  for (const char* kind : {"orbit", "session", "zoom-in"}) {
    TraceSpec ts;
    ts.kind = kind;
    ts.frames = options.quick ? 25 : (std::string(kind) == "session" ? 250 : 100);
    ts.start.aperture = 1.5;
    if (std::string(kind) == "zoom-in") ts.zoom_factor = 2.5;
    const Trace trace = generate_trace(ts);
    StrategyBenchConfig c;
    c.strategies = {"probability"};
    c.budget = Budget::pages(256);
    c.cache_bytes = 160ull << 20;
    c.copy_texels = false;
    const StrategyBenchResult cpu_res =
        run_strategy_bench(*bl->query, nullptr, trace, c, nullptr, spec.to_string());
    const StrategyBenchResult gpu_res =
        run_strategy_bench(gpu, nullptr, trace, c, nullptr, spec.to_string());
    const BenchSummary& a = cpu_res.runs.at(0).summary;
    const BenchSummary& b = gpu_res.runs.at(0).summary;
    const bool same = bench_frames_csv(cpu_res) == bench_frames_csv(gpu_res);
    const std::string what = std::string(kind) + ", " + pages + " pages";
    report.add("strategy", "probability page test CPU, " + what, a.mean_page_test_ms, "ms",
               "median " + fmt(a.median_page_test_ms, 3) + "; " + fmt(a.mean_page_tests, 0) +
                   " page tests/frame on " + std::to_string(bl->query->threads()) + " threads; " +
                   spec.to_string());
    report.add("strategy", "probability page test GPU, " + what, b.mean_page_test_ms, "ms",
               "median " + fmt(b.median_page_test_ms, 3) + "; CPU / GPU " +
                   fmt(a.mean_page_test_ms / std::max(1e-9, b.mean_page_test_ms), 1) + "x" +
                   (same ? "; frames identical to CPU" : "; FRAMES DIFFER FROM CPU"));
    report.add("strategy", "probability step CPU page test, " + what, a.mean_strategy_ms, "ms",
               "median " + fmt(a.median_strategy_ms, 3) + ", max " + fmt(a.max_strategy_ms, 2));
    report.add("strategy", "probability step GPU page test, " + what, b.mean_strategy_ms, "ms",
               "median " + fmt(b.median_strategy_ms, 3) + ", max " + fmt(b.max_strategy_ms, 2) +
                   "; CPU / GPU " +
                   fmt(a.mean_strategy_ms / std::max(1e-9, b.mean_strategy_ms), 1) + "x");
  }
}

void bench_ssim(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  const int w = options.width, h = options.height;
  const std::size_t n = std::size_t(w) * h;
  std::vector<std::uint8_t> ha(4 * n), hb(4 * n);
  std::mt19937 rng(7);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t a = std::uint8_t(rng());
    for (int c = 0; c < 3; ++c) ha[4 * i + c] = std::uint8_t(rng() % (a + 1u));
    ha[4 * i + 3] = a;
    for (int c = 0; c < 4; ++c)
      hb[4 * i + c] = std::uint8_t(std::min<int>(ha[4 * i + 3], ha[4 * i + c] ^ (rng() & 7)));
    hb[4 * i + 3] = a;
  }
  DeviceBuffer<std::uint8_t> da(4 * n, "SSIM bench a"), db(4 * n, "SSIM bench b");
  da.upload(ha.data(), ha.size(), stream);
  db.upload(hb.data(), hb.size(), stream);
  DeviceBuffer<float> map(n, "SSIM bench map");
  SsimKernel k;
  const SsimOptions opt;
  const glm::vec3 bg(0.f);
  const double ms = time_median_ms(stream, 3, reps(options, 50), [&] {
    k.run_rgba8(da.data(), db.data(), w, h, bg, opt, stream, nullptr);
  });
  k.result();
  const double ms_map = time_median_ms(stream, 3, reps(options, 50), [&] {
    k.run_rgba8(da.data(), db.data(), w, h, bg, opt, stream, map.data());
  });
  k.result();
  const double bytes = 8.0 * double(n);  // two RGBA8 frames read once
  const double floor_ms = bytes / (report.d2d_gbps * 1e6);
  const std::string res = std::to_string(w) + "x" + std::to_string(h);
  report.add("ssim", "fused SSIM " + res, ms, "ms",
             "floor " + fmt(floor_ms * 1e3, 1) + " us (" + fmt(bytes / 1e6, 1) + " MB), " +
                 fmt(ms / floor_ms, 1) +
                 "x floor; includes the block-sum pass (frame, object sum, object count) and the "
                 "24-byte result copy");
  const double floor_map = (bytes + 4.0 * double(n)) / (report.d2d_gbps * 1e6);
  report.add("ssim", "fused SSIM + map " + res, ms_map, "ms",
             "floor " + fmt(floor_map * 1e3, 1) + " us, " + fmt(ms_map / floor_map, 1) + "x floor");
}

void bench_compositor(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  const int w = options.width, h = options.height;
  const std::size_t n = std::size_t(w) * h;
  DeviceBuffer<std::uint8_t> full(4 * n), lf(4 * n), prev(4 * n), lod(n), colour(4 * n), src(n),
      view(4 * n);
  DeviceBuffer<unsigned long long> counts(kCompositorSourceCount);
  std::vector<std::uint8_t> h_lod(n);
  std::mt19937 rng(3);
  for (auto& v : h_lod) v = std::uint8_t(rng() % 3);
  lod.upload(h_lod.data(), n, stream);
  full.fill_bytes(1, stream);
  lf.fill_bytes(2, stream);
  prev.fill_bytes(3, stream);
  CompositorView v;
  v.width = w;
  v.height = h;
  v.full_volume = full.data();
  v.full_volume_valid = false;
  v.light_field = lf.data();
  v.light_field_lod = lod.data();
  v.preview = prev.data();
  const double ms = time_median_ms(stream, 3, reps(options, 50), [&] {
    composite(v, colour.data(), src.data(), view.data(), counts.data(), stream);
  });
  // Reads: LOD map, the chosen source (LF or preview), writes colour, sources, view.
  const double bytes = double(n) * (1 + 4 + 4 + 1 + 4);
  const double floor_ms = bytes / (report.d2d_gbps * 1e6);
  report.add("compositor", "compose + source view " + std::to_string(w) + "x" + std::to_string(h),
             ms, "ms",
             "floor " + fmt(floor_ms * 1e3, 1) + " us (" + fmt(bytes / 1e6, 1) + " MB), " +
                 fmt(ms / floor_ms, 1) + "x floor");
}

GpuBenchReport run_gpu_bench(const GpuBenchOptions& options) {
  if (device_count() == 0) throw Error("bench gpu: no usable CUDA device");
  if (options.width < 16 || options.height < 16 || options.repeats < 0)
    throw Error("bench gpu: image size must be at least 16x16 and repeats not negative");
  const std::vector<std::string> known = {"upload", "render", "strategy", "ssim", "compositor"};
  for (const std::string& g : options.groups)
    if (std::find(known.begin(), known.end(), g) == known.end())
      throw Error("bench gpu: unknown group '" + g +
                  "' (upload, render, strategy, ssim, compositor)");
  GpuBenchReport report;
  report.device = device_summary();
  bench_copy_ceilings(options, report);  // the ceilings every other row is compared with
  // A group that fails reports its error as a row; the others still run.
  const struct {
    const char* name;
    void (*run)(const GpuBenchOptions&, GpuBenchReport&);
  } groups[] = {{"upload", bench_page_uploads},
                {"render", bench_lf_render},
                {"strategy", bench_strategy_step},
                {"ssim", bench_ssim},
                {"compositor", bench_compositor}};
  for (const auto& g : groups) {
    if (!options.groups.empty() &&
        std::find(options.groups.begin(), options.groups.end(), g.name) == options.groups.end())
      continue;
    try {
      g.run(options, report);
    } catch (const std::exception& e) {
      report.add(g.name, "ERROR", 0.0, "", e.what());
      cudaGetLastError();
    }
  }
  return report;
}

}  // namespace lfc::bench
