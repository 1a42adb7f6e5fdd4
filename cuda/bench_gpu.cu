#include "cuda/bench_gpu.cuh"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <sstream>

#include "cuda/compositor.cuh"
#include "cuda/device.cuh"
#include "cuda/gpu_memory.cuh"
#include "cuda/ssim.cuh"
#include "cuda/timing.cuh"

namespace lfc::cuda {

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
    << ",\n  \"h2d_gbps\": " << h2d_gbps << ",\n  \"rows\": [\n";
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
}

void bench_page_uploads(const GpuBenchOptions& options, GpuBenchReport& report) {
  Stream stream;
  const std::size_t total = options.quick ? (16u << 20) : (128u << 20);
  for (std::uint32_t side : options.page_sides) {
    const std::size_t page_bytes = std::size_t(side) * side * 4;
    const std::size_t n = std::max<std::size_t>(1, total / page_bytes);
    PinnedBuffer<std::uint8_t> h(n * page_bytes, "upload benchmark pages");
    for (std::size_t i = 0; i < h.size(); ++i) h[i] = std::uint8_t(i * 2654435761u >> 24);
    DeviceBuffer<std::uint8_t> slots(2 * n * page_bytes, "upload benchmark slots");
    std::vector<std::size_t> slot(2 * n);
    std::iota(slot.begin(), slot.end(), std::size_t(0));
    std::shuffle(slot.begin(), slot.end(), std::mt19937(side));
    // Plain: one cudaMemcpyAsync per page into its (random) slot.
    const double ms_plain = time_median_ms(stream, 1, reps(options, 10), [&] {
      for (std::size_t i = 0; i < n; ++i)
        LFC_CUDA_CHECK(cudaMemcpyAsync(slots.data() + slot[i] * page_bytes,
                                       h.data() + i * page_bytes, page_bytes,
                                       cudaMemcpyHostToDevice, stream));
    });
    // The same bytes as one copy: what the pages would cost at the link's best.
    const double ms_one = time_median_ms(stream, 1, reps(options, 10), [&] {
      LFC_CUDA_CHECK(
          cudaMemcpyAsync(slots.data(), h.data(), n * page_bytes, cudaMemcpyHostToDevice, stream));
    });
    const double gb_plain = double(n * page_bytes) / (ms_plain * 1e6);
    const double gb_one = double(n * page_bytes) / (ms_one * 1e6);
    const std::string size = std::to_string(page_bytes >> 10) + " KB pages x " + std::to_string(n);
    report.add("upload", "plain per-page memcpy " + std::to_string(page_bytes >> 10) + "K",
               gb_plain, "GB/s",
               size + ", " + fmt(100.0 * gb_plain / report.h2d_gbps, 1) + "% of h2d");
    report.add("upload", "same bytes, one memcpy " + std::to_string(page_bytes >> 10) + "K", gb_one,
               "GB/s", fmt(100.0 * gb_one / report.h2d_gbps, 1) + "% of h2d");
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
                 "x floor; includes the block-sum pass and the 8-byte result copy");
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
  if (options.width < 16 || options.height < 16 || options.repeats < 1)
    throw Error("bench gpu: image size must be at least 16x16 and repeats at least 1");
  GpuBenchReport report;
  report.device = device_summary();
  bench_copy_ceilings(options, report);
  bench_page_uploads(options, report);
  bench_ssim(options, report);
  bench_compositor(options, report);
  return report;
}

}  // namespace lfc::cuda
