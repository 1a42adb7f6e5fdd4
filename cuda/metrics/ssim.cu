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

struct LumaSource {
  const float* p;
  __device__ float operator()(std::size_t i) const { return p[i]; }
};

struct Rgba8Source {
  const std::uint8_t* p;
  float br, bg, bb;  // background in 0..255
  __device__ float operator()(std::size_t i) const {
    // One 4-byte load instead of four byte loads.
    const uchar4 v = reinterpret_cast<const uchar4*>(p)[i];
    const std::uint8_t rgba[4] = {v.x, v.y, v.z, v.w};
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

// One 32 x 32 output tile per block; see the file comment of ssim.cuh.
template <class Src>
__global__ void __launch_bounds__(kThreads)
    ssim_tiles(Src a, Src b, int w, int h, Taps taps, float c1, float c2, float* map,
               double* block_sums) {
  __shared__ float sa[kIn][kIn];
  __shared__ float sb[kIn][kIn];
  __shared__ float mom[5][kIn][kTile];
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
    const float va = a(gi), vb = b(gi);
    sa[r][c] = va;
    sb[r][c] = vb;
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
  }
  __syncthreads();

  // 3. Vertical Gaussian, SSIM, map and interior sum.
  double acc = 0.0;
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
    if (map) map[std::size_t(gy) * std::size_t(w) + std::size_t(gx)] = s;
    if (gx >= kHalo && gx < w - kHalo && gy >= kHalo && gy < h - kHalo) acc += double(s);
  }
  const double sum = block_sum(acc, scratch);
  if (tid == 0) block_sums[blockIdx.y * gridDim.x + blockIdx.x] = sum;
}

// Fixed-order sum of the block sums (one block): deterministic whatever the scheduling.
__global__ void __launch_bounds__(256)
    ssim_mean(const double* sums, int n, double inv_count, double* mean) {
  __shared__ double part[256];
  double s = 0.0;
  for (int i = threadIdx.x; i < n; i += 256) s += sums[i];
  part[threadIdx.x] = s;
  __syncthreads();
  for (int stride = 128; stride > 0; stride >>= 1) {
    if (int(threadIdx.x) < stride) part[threadIdx.x] += part[threadIdx.x + stride];
    __syncthreads();
  }
  if (threadIdx.x == 0) *mean = part[0] * inv_count;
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
  if (d_block_sums_.size() < std::size_t(blocks_)) d_block_sums_.resize(blocks_, "SSIM block sums");
  if (d_mean_.empty()) d_mean_.resize(1, "SSIM mean");
  if (h_mean_.size() == 0) h_mean_ = PinnedBuffer<double>(1, "SSIM result");
}

void SsimKernel::run_luma(const float* d_a, const float* d_b, int w, int h,
                          const SsimOptions& options, cudaStream_t stream, float* d_map) {
  prepare(w, h, options);
  const SsimConstants c = ssim_constants(options.data_range, options.k1, options.k2);
  const dim3 grid((w + kTile - 1) / kTile, (h + kTile - 1) / kTile), block(kTile, kRows);
  ssim_tiles<<<grid, block, 0, stream>>>(LumaSource{d_a}, LumaSource{d_b}, w, h, make_taps(),
                                         float(c.c1), float(c.c2), d_map, d_block_sums_.data());
  LFC_CUDA_CHECK_LAUNCH();
  const double inv = 1.0 / (double(w - 2 * kSsimRadius) * double(h - 2 * kSsimRadius));
  ssim_mean<<<1, 256, 0, stream>>>(d_block_sums_.data(), blocks_, inv, d_mean_.data());
  LFC_CUDA_CHECK_LAUNCH();
  d_mean_.download(h_mean_.data(), 1, stream);
  done_.record(stream);
  pending_ = true;
}

void SsimKernel::run_rgba8(const std::uint8_t* d_a, const std::uint8_t* d_b, int w, int h,
                           const glm::vec3& background, const SsimOptions& options,
                           cudaStream_t stream, float* d_map) {
  prepare(w, h, options);
  const SsimConstants c = ssim_constants(options.data_range, options.k1, options.k2);
  const float br = background.r * 255.f, bg = background.g * 255.f, bb = background.b * 255.f;
  const dim3 grid((w + kTile - 1) / kTile, (h + kTile - 1) / kTile), block(kTile, kRows);
  ssim_tiles<<<grid, block, 0, stream>>>(Rgba8Source{d_a, br, bg, bb}, Rgba8Source{d_b, br, bg, bb},
                                         w, h, make_taps(), float(c.c1), float(c.c2), d_map,
                                         d_block_sums_.data());
  LFC_CUDA_CHECK_LAUNCH();
  const double inv = 1.0 / (double(w - 2 * kSsimRadius) * double(h - 2 * kSsimRadius));
  ssim_mean<<<1, 256, 0, stream>>>(d_block_sums_.data(), blocks_, inv, d_mean_.data());
  LFC_CUDA_CHECK_LAUNCH();
  d_mean_.download(h_mean_.data(), 1, stream);
  done_.record(stream);
  pending_ = true;
}

double SsimKernel::result() {
  LFC_CHECK_MSG(pending_, "SsimKernel::result() before any run");
  done_.synchronize();
  const double m = h_mean_[0];
  if (!std::isfinite(m))
    throw Error(
        "SSIM (CUDA) is not finite (pixel values non-finite or too large for the data range?)");
  return m;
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
  r.mean = k.result();
  stream.synchronize();
  return r;
}

SsimResult ssim(const ImageF& a, const ImageF& b, const SsimOptions& options) {
  check_ssim_inputs("SSIM (CUDA)", a.width, a.height, b.width, b.height, options);
  Stream stream;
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
             options.full_map ? d_map.data() : nullptr);
  if (options.full_map) d_map.download(r.map.pixels.data(), r.map.pixels.size(), stream);
  r.mean = k.result();
  stream.synchronize();
  return r;
}

}  // namespace lfc::cuda
