#include "cuda/metrics/ssim.cuh"

#include <cmath>
#include <string>

#include "vtklfc/core/metrics/ssim_math.h"

namespace lfc::cuda {

namespace {

constexpr int kTile = 32;  // output tile side (pixels)
constexpr int kRows = 8;   // thread rows: 32 x 8 = 256 threads
constexpr int kThreads = kTile * kRows;
constexpr int kHalo = kSsimRadius;            // 5
constexpr int kIn = kTile + 2 * kHalo;        // 42: input tile side with halo
constexpr int kOutPerThread = kTile / kRows;  // 4 output rows per thread

struct Taps {
  float t[kSsimWindow];
};

// A source gives each pixel's luminance and whether it is object (alpha > 0). Luminance
// has no alpha: its object footprint, if any, comes already dilated (kDilate false).
struct LumaSource {
  static constexpr bool kDilate = false;
  const float* p;
  __device__ float luma(std::size_t i, bool& object) const {
    object = true;
    return p[i];
  }
};

struct Rgba8Source {
  static constexpr bool kDilate = true;
  const std::uint8_t* p;
  float br, bg, bb;  // background in 0..255
  __device__ float luma(std::size_t i, bool& object) const {
    // One 4-byte load instead of four byte loads.
    const uchar4 v = reinterpret_cast<const uchar4*>(p)[i];
    const std::uint8_t rgba[4] = {v.x, v.y, v.z, v.w};
    object = v.w != 0;
    return composite_luma(rgba, br, bg, bb);
  }
};

__device__ inline double block_sum(double v, double* scratch) {
  for (int o = 16; o > 0; o >>= 1) v += __shfl_down_sync(0xffffffffu, v, o);
  const int lane = (threadIdx.y * blockDim.x + threadIdx.x) & 31;
  const int warp = (threadIdx.y * blockDim.x + threadIdx.x) >> 5;
  if (lane == 0) scratch[warp] = v;
  __syncthreads();
  double s = 0.0;
  if (warp == 0) {
    s = lane < kThreads / 32 ? scratch[lane] : 0.0;
    for (int o = 16; o > 0; o >>= 1) s += __shfl_down_sync(0xffffffffu, s, o);
  }
  __syncthreads();
  return s;  // valid in thread 0
}

// One 32 x 32 output tile per block; see the file comment of ssim.cuh. Block b writes its
// interior sum to block_sums[b], its object sum to block_sums[n + b] and its object pixel
// count to block_sums[2 n + b] (n blocks). The object footprint: for an RGBA source the
// object (alpha > 0 in either image) dilated over the 11 x 11 window in shared memory,
// for luminance d_footprint (already dilated; null: every pixel).
template <class Src>
__global__ void __launch_bounds__(kThreads)
    ssim_tiles(Src a, Src b, int w, int h, Taps taps, float c1, float c2,
               const std::uint8_t* d_footprint, float* map, double* block_sums) {
  __shared__ float sa[kIn][kIn];
  __shared__ float sb[kIn][kIn];
  __shared__ float mom[5][kIn][kTile];
  // Object marks of the tile with its halo, then dilated along rows (RGBA sources only).
  __shared__ std::uint8_t sobj[Src::kDilate ? kIn : 1][Src::kDilate ? kIn : 1];
  __shared__ std::uint8_t hobj[Src::kDilate ? kIn : 1][Src::kDilate ? kTile : 1];
  __shared__ double scratch[kThreads / 32];
  __shared__ float s_shift;
  const int tx = threadIdx.x, ty = threadIdx.y;
  const int tid = ty * kTile + tx;
  const int x0 = blockIdx.x * kTile, y0 = blockIdx.y * kTile;

  // 1. Luminance of both tiles with their halo, reflected at the image edges.
  double local = 0.0;
  for (int i = tid; i < kIn * kIn; i += kThreads) {
    const int r = i / kIn, c = i - r * kIn;
    const int gy = ssim_reflect(y0 - kHalo + r, h);
    const int gx = ssim_reflect(x0 - kHalo + c, w);
    const std::size_t gi = std::size_t(gy) * std::size_t(w) + std::size_t(gx);
    bool oa, ob;
    const float va = a.luma(gi, oa), vb = b.luma(gi, ob);
    sa[r][c] = va;
    sb[r][c] = vb;
    if constexpr (Src::kDilate) sobj[r][c] = oa || ob;
    local += double(va) + double(vb);
  }
  const double total = block_sum(local, scratch);
  if (tid == 0) s_shift = float(total / double(2 * kIn * kIn));
  __syncthreads();
  const float shift = s_shift;

  // 2. Horizontal Gaussian of the five moments of the shifted values, rows of the halo too.
  for (int r = ty; r < kIn; r += kRows) {
    float mx = 0.f, my = 0.f, mxx = 0.f, myy = 0.f, mxy = 0.f;
#pragma unroll
    for (int j = 0; j < kSsimWindow; ++j) {
      const float t = taps.t[j];
      const float x = sa[r][tx + j] - shift;
      const float v = sb[r][tx + j] - shift;
      mx += t * x;
      my += t * v;
      mxx += t * (x * x);
      myy += t * (v * v);
      mxy += t * (x * v);  // x * v, not (t * x) * v: ssim(a, b) == ssim(b, a)
    }
    mom[0][r][tx] = mx;
    mom[1][r][tx] = my;
    mom[2][r][tx] = mxx;
    mom[3][r][tx] = myy;
    mom[4][r][tx] = mxy;
    if constexpr (Src::kDilate) {
      std::uint8_t o = 0;
#pragma unroll
      for (int j = 0; j < kSsimWindow; ++j) o |= sobj[r][tx + j];
      hobj[r][tx] = o;
    }
  }
  __syncthreads();

  // 3. Vertical Gaussian, SSIM, map, interior and object sums. The object sum adds the same
  // values in the same order with the pixels outside as exact zeros, so a full footprint
  // gives the interior sum bit for bit.
  double acc = 0.0, obj_acc = 0.0, obj_count = 0.0;
  const int gx = x0 + tx;
#pragma unroll
  for (int k = 0; k < kOutPerThread; ++k) {
    const int oy = ty + kRows * k;
    const int gy = y0 + oy;
    if (gx >= w || gy >= h) continue;
    float m[5] = {0.f, 0.f, 0.f, 0.f, 0.f};
#pragma unroll
    for (int j = 0; j < kSsimWindow; ++j) {
      const float t = taps.t[j];
#pragma unroll
      for (int c = 0; c < 5; ++c) m[c] += t * mom[c][oy + j][tx];
    }
    const float s = ssim_from_moments(m[0], m[1], m[2], m[3], m[4], c1, c2, shift);
    const std::size_t gi = std::size_t(gy) * std::size_t(w) + std::size_t(gx);
    if (map) map[gi] = s;
    if (gx >= kHalo && gx < w - kHalo && gy >= kHalo && gy < h - kHalo) {
      bool object = true;
      if constexpr (Src::kDilate) {
        std::uint8_t o = 0;
#pragma unroll
        for (int j = 0; j < kSsimWindow; ++j) o |= hobj[oy + j][tx];
        object = o != 0;
      } else {
        if (d_footprint) object = d_footprint[gi] != 0;
      }
      acc += double(s);
      obj_acc += object ? double(s) : 0.0;
      obj_count += object ? 1.0 : 0.0;
    }
  }
  const int n = gridDim.x * gridDim.y, block = blockIdx.y * gridDim.x + blockIdx.x;
  const double sum = block_sum(acc, scratch);
  if (tid == 0) block_sums[block] = sum;
  const double obj_sum = block_sum(obj_acc, scratch);
  if (tid == 0) block_sums[n + block] = obj_sum;
  const double count = block_sum(obj_count, scratch);
  if (tid == 0) block_sums[2 * n + block] = count;
}

// Fixed-order sums of the block sums, block k adding row k (interior sum, object sum,
// object count): deterministic whatever the scheduling.
__global__ void __launch_bounds__(256)
    ssim_totals(const double* block_sums, int n, double* totals) {
  __shared__ double part[256];
  const double* sums = block_sums + std::size_t(blockIdx.x) * std::size_t(n);
  double s = 0.0;
  for (int i = threadIdx.x; i < n; i += 256) s += sums[i];
  part[threadIdx.x] = s;
  __syncthreads();
  for (int stride = 128; stride > 0; stride >>= 1) {
    if (int(threadIdx.x) < stride) part[threadIdx.x] += part[threadIdx.x + stride];
    __syncthreads();
  }
  if (threadIdx.x == 0) totals[blockIdx.x] = part[0];
}

Taps make_taps() {
  Taps t;
  ssim_gaussian_taps(kSsimSigma, kSsimRadius, t.t);
  return t;
}

}  // namespace

void SsimKernel::prepare(int w, int h, const SsimOptions& options) {
  check_ssim_inputs("SSIM (CUDA)", w, h, w, h, options);
  const int bx = (w + kTile - 1) / kTile, by = (h + kTile - 1) / kTile;
  blocks_ = bx * by;
  width_ = w;
  height_ = h;
  if (d_block_sums_.size() < std::size_t(kTotals) * std::size_t(blocks_))
    d_block_sums_.resize(std::size_t(kTotals) * std::size_t(blocks_), "SSIM block sums");
  if (d_totals_.empty()) d_totals_.resize(kTotals, "SSIM totals");
  if (h_totals_.size() == 0) h_totals_ = PinnedBuffer<double>(kTotals, "SSIM result");
}

void SsimKernel::finish(cudaStream_t stream) {
  LFC_CUDA_CHECK_LAUNCH();
  ssim_totals<<<kTotals, 256, 0, stream>>>(d_block_sums_.data(), blocks_, d_totals_.data());
  LFC_CUDA_CHECK_LAUNCH();
  d_totals_.download(h_totals_.data(), kTotals, stream);
  done_.record(stream);
  pending_ = true;
}

void SsimKernel::run_luma(const float* d_a, const float* d_b, int w, int h,
                          const SsimOptions& options, cudaStream_t stream, float* d_map,
                          const std::uint8_t* d_footprint) {
  prepare(w, h, options);
  const SsimConstants c = ssim_constants(options.data_range, options.k1, options.k2);
  const dim3 grid((w + kTile - 1) / kTile, (h + kTile - 1) / kTile), block(kTile, kRows);
  ssim_tiles<<<grid, block, 0, stream>>>(LumaSource{d_a}, LumaSource{d_b}, w, h, make_taps(),
                                         float(c.c1), float(c.c2), d_footprint, d_map,
                                         d_block_sums_.data());
  finish(stream);
}

void SsimKernel::run_rgba8(const std::uint8_t* d_a, const std::uint8_t* d_b, int w, int h,
                           const glm::vec3& background, const SsimOptions& options,
                           cudaStream_t stream, float* d_map) {
  prepare(w, h, options);
  const SsimConstants c = ssim_constants(options.data_range, options.k1, options.k2);
  const float br = background.r * 255.f, bg = background.g * 255.f, bb = background.b * 255.f;
  const dim3 grid((w + kTile - 1) / kTile, (h + kTile - 1) / kTile), block(kTile, kRows);
  ssim_tiles<<<grid, block, 0, stream>>>(Rgba8Source{d_a, br, bg, bb}, Rgba8Source{d_b, br, bg, bb},
                                         w, h, make_taps(), float(c.c1), float(c.c2), nullptr,
                                         d_map, d_block_sums_.data());
  finish(stream);
}

SsimResult SsimKernel::scores() {
  LFC_CHECK_MSG(pending_, "SsimKernel::scores() before any run");
  done_.synchronize();
  // Means divided on the host exactly as the CPU reference divides its sums.
  SsimResult r;
  r.interior_pixels =
      std::int64_t(width_ - 2 * kSsimRadius) * std::int64_t(height_ - 2 * kSsimRadius);
  r.mean = h_totals_[0] / double(r.interior_pixels);
  r.object_pixels = std::int64_t(h_totals_[2]);
  r.object_mean = r.object_pixels > 0 ? h_totals_[1] / double(r.object_pixels) : r.mean;
  if (!std::isfinite(r.mean) || !std::isfinite(r.object_mean))
    throw Error(
        "SSIM (CUDA) is not finite (pixel values non-finite or too large for the data range?)");
  return r;
}

double SsimKernel::result() {
  return scores().mean;
}

SsimResult ssim(const ImageRGBA8& a, const ImageRGBA8& b, const glm::vec3& background,
                const SsimOptions& options) {
  check_ssim_inputs("SSIM (CUDA)", a.width, a.height, b.width, b.height, options);
  Stream stream;
  DeviceBuffer<std::uint8_t> d_a(a.pixels.size(), "SSIM image a"),
      d_b(b.pixels.size(), "SSIM image b");
  d_a.upload(a.pixels.data(), a.pixels.size(), stream);
  d_b.upload(b.pixels.data(), b.pixels.size(), stream);
  DeviceBuffer<float> d_map;
  SsimResult r;
  if (options.full_map) {
    d_map.resize(std::size_t(a.width) * a.height, "SSIM map");
    r.map = ImageF(a.width, a.height);
  }
  SsimKernel k;
  k.run_rgba8(d_a.data(), d_b.data(), a.width, a.height, background, options, stream,
              options.full_map ? d_map.data() : nullptr);
  if (options.full_map) d_map.download(r.map.pixels.data(), r.map.pixels.size(), stream);
  stream.synchronize();
  SsimResult scores = k.scores();
  scores.map = std::move(r.map);
  return scores;
}

namespace {
SsimResult ssim_luma(const ImageF& a, const ImageF& b, const ImageGray8* footprint,
                     const SsimOptions& options) {
  check_ssim_inputs("SSIM (CUDA)", a.width, a.height, b.width, b.height, options);
  Stream stream;
  DeviceBuffer<std::uint8_t> d_footprint;
  if (footprint) {
    if (footprint->width != a.width || footprint->height != a.height)
      throw Error("SSIM footprint is " + std::to_string(footprint->width) + "x" +
                  std::to_string(footprint->height) + ", the images " + std::to_string(a.width) +
                  "x" + std::to_string(a.height));
    d_footprint.resize(footprint->pixels.size(), "SSIM footprint");
    d_footprint.upload(footprint->pixels.data(), footprint->pixels.size(), stream);
  }
  DeviceBuffer<float> d_a(a.pixels.size(), "SSIM image a"), d_b(b.pixels.size(), "SSIM image b");
  d_a.upload(a.pixels.data(), a.pixels.size(), stream);
  d_b.upload(b.pixels.data(), b.pixels.size(), stream);
  DeviceBuffer<float> d_map;
  SsimResult r;
  if (options.full_map) {
    d_map.resize(std::size_t(a.width) * a.height, "SSIM map");
    r.map = ImageF(a.width, a.height);
  }
  SsimKernel k;
  k.run_luma(d_a.data(), d_b.data(), a.width, a.height, options, stream,
             options.full_map ? d_map.data() : nullptr, footprint ? d_footprint.data() : nullptr);
  if (options.full_map) d_map.download(r.map.pixels.data(), r.map.pixels.size(), stream);
  stream.synchronize();
  SsimResult scores = k.scores();
  scores.map = std::move(r.map);
  return scores;
}

}  // namespace

SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options) {
  return ssim_luma(a, b, nullptr, options);
}

SsimResult ssim(const ImageF& a, const ImageF& b, const ImageGray8& footprint,
                const SsimOptions& options) {
  return ssim_luma(a, b, &footprint, options);
}

}  // namespace lfc::cuda
