// Internal to lfc_cuda (included by ray_sampling.cu only): the per-pixel render kernel and
// its launcher. The per-pixel body is lfc::PixelRays (core/lightfield/ray_sampling.h): one
// block is one 16 x 16 tile, which shares one candidate list, so the block copies its
// candidates' SampleCamera records into shared memory (64 at a time) and every thread
// steps through them there; the arithmetic is the host's (ray_sampling.cu is compiled
// without FMA contraction, with IEEE division and square root).
#pragma once

#include <cstdint>

#include "cuda/device.cuh"
#include "vtklfc/core/lightfield/ray_sampling.h"

namespace lfc::cuda::detail {

constexpr int kRenderBlockX = 16, kRenderBlockY = 16;  // one 16 x 16 tile per block
constexpr int kRenderThreads = kRenderBlockX * kRenderBlockY;
constexpr int kRenderChunk = 64;  // candidate records staged in shared memory at a time

namespace {
constexpr int kBlockX = kRenderBlockX, kBlockY = kRenderBlockY, kThreads = kRenderThreads;
constexpr int kChunk = kRenderChunk;
// Resident blocks per SM render_tile_kernel is compiled for (docs/benchmarks.md, "Render
// kernel notes": 4 keeps its registers without spills).
constexpr int kMinBlocks = 4;
constexpr int kRecordWords = int(sizeof(SampleCamera) / 16);  // uint4 per record

__device__ inline std::uint8_t to_u8(float v) {
  const float c = v < 0.f ? 0.f : (v > 1.f ? 1.f : v);
  return std::uint8_t(lroundf(c * 255.f));  // as std::lround on the host
}

__device__ inline void block_sum2(double& a, double& b, double* scratch) {
  for (int o = 16; o > 0; o >>= 1) {
    a += __shfl_down_sync(0xffffffffu, a, o);
    b += __shfl_down_sync(0xffffffffu, b, o);
  }
  const int tid = threadIdx.y * blockDim.x + threadIdx.x;
  const int lane = tid & 31, warp = tid >> 5;
  if (lane == 0) {
    scratch[2 * warp] = a;
    scratch[2 * warp + 1] = b;
  }
  __syncthreads();
  if (warp == 0) {
    a = lane < kThreads / 32 ? scratch[2 * lane] : 0.0;
    b = lane < kThreads / 32 ? scratch[2 * lane + 1] : 0.0;
    for (int o = 16; o > 0; o >>= 1) {
      a += __shfl_down_sync(0xffffffffu, a, o);
      b += __shfl_down_sync(0xffffffffu, b, o);
    }
  }
}

// Writes one pixel's outputs and the block's two sums, and counts the uncertain pixels
// (one atomic per warp). Every thread of the block calls it.
__device__ inline void write_pixel(const PixelSample& s, bool active, int x, int y, int w,
                                   std::uint8_t* colour, float* missing, std::uint8_t* lod,
                                   std::uint8_t* spread, unsigned long long* uncertain,
                                   double* block_sums, double* scratch) {
  double req = 0.0, miss = 0.0;
  const unsigned ballot = __ballot_sync(0xffffffffu, active && s.spread >= kUncertainSpread);
  if ((((threadIdx.y * blockDim.x) + threadIdx.x) & 31u) == 0u && ballot != 0u)
    atomicAdd(uncertain, (unsigned long long)__popc(ballot));
  if (active) {
    const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
    reinterpret_cast<uchar4*>(colour)[i] =
        make_uchar4(to_u8(s.rgba[0]), to_u8(s.rgba[1]), to_u8(s.rgba[2]), to_u8(s.rgba[3]));
    missing[i] = s.required > 0.f ? s.missing / s.required : 0.f;
    lod[i] = s.lod;
    spread[i] = spread_code(s.spread);
    req = s.required;
    miss = s.missing;
  }
  block_sum2(req, miss, scratch);
  if (threadIdx.x == 0 && threadIdx.y == 0) {
    const std::size_t b = std::size_t(blockIdx.y) * gridDim.x + blockIdx.x;
    block_sums[2 * b] = req;
    block_sums[2 * b + 1] = miss;
  }
}

// The input struct is a __grid_constant__ parameter: the readers hold a pointer to it
// without the kernel copying it to local memory. Block (bx, by) is tile (bx, by): the
// launcher checks tile_size == 16, and in.tiles.sample_cameras holds the frame's records.
__global__ void __launch_bounds__(kThreads, kMinBlocks)
    render_tile_kernel(const __grid_constant__ RaySamplingInputs in, std::uint8_t* colour,
                       float* missing, std::uint8_t* lod, std::uint8_t* spread,
                       unsigned long long* uncertain, double* block_sums) {
  __shared__ double scratch[2 * kThreads / 32];
  __shared__ uint4 s_records[kChunk * kRecordWords];
  __shared__ std::uint32_t s_index[kChunk];
  const SampleCamera* records = reinterpret_cast<const SampleCamera*>(s_records);
  const int x = blockIdx.x * kBlockX + threadIdx.x, y = blockIdx.y * kBlockY + threadIdx.y;
  const int w = in.params.camera.width, h = in.params.camera.height;
  const int tid = threadIdx.y * kBlockX + threadIdx.x;
  const bool active = x < w && y < h;
  const TexelReader reader(in);
  PixelRays rays;
  const bool has_rays = active && rays.begin(in, x, y);
  const std::uint32_t* cand;
  std::uint32_t n;
  in.tiles.list(blockIdx.y * in.tiles.tiles_x + blockIdx.x, cand, n);
  const uint4* global_records = reinterpret_cast<const uint4*>(in.tiles.sample_cameras);
  for (std::uint32_t base = 0; base < n; base += kChunk) {
    const int m = int(n - base < std::uint32_t(kChunk) ? n - base : std::uint32_t(kChunk));
    for (int j = tid; j < m * kRecordWords; j += kThreads) {
      const int r = j / kRecordWords, q = j - r * kRecordWords;
      const std::uint32_t k = cand[base + r];
      s_records[j] = global_records[std::size_t(k) * kRecordWords + q];
      if (q == 0) s_index[r] = k;
    }
    __syncthreads();
    if (has_rays) {
      const SampleCamera* rec = records;
      const std::uint32_t* idx = s_index;
      for (int left = m; left > 0; --left, ++rec, ++idx) rays.step(*rec, *idx, reader);
    }
    __syncthreads();
  }
  const SampleCamera* all_records = in.tiles.sample_cameras;
  const PixelSample s =
      has_rays ? rays.finish(in, reader, [&](std::uint32_t k) { return all_records[k]; })
               : PixelSample{};
  write_pixel(s, active, x, y, w, colour, missing, lod, spread, uncertain, block_sums, scratch);
}

// Any tile size: every thread reads its tile's list and records from global memory.
__global__ void __launch_bounds__(kThreads)
    render_any_tiles_kernel(const __grid_constant__ RaySamplingInputs in, std::uint8_t* colour,
                            float* missing, std::uint8_t* lod, std::uint8_t* spread,
                            unsigned long long* uncertain, double* block_sums) {
  __shared__ double scratch[2 * kThreads / 32];
  const int x = blockIdx.x * kBlockX + threadIdx.x, y = blockIdx.y * kBlockY + threadIdx.y;
  const int w = in.params.camera.width, h = in.params.camera.height;
  const bool active = x < w && y < h;
  const PixelSample s = active ? sample_pixel(in, x, y) : PixelSample{};
  write_pixel(s, active, x, y, w, colour, missing, lod, spread, uncertain, block_sums, scratch);
}

}  // namespace

/// Enqueues the render kernel: colour, missing, LOD and spread per pixel, two sums per
/// block, and the count of uncertain pixels added to *uncertain.
inline void launch_render(const RaySamplingInputs& in, std::uint8_t* colour, float* missing,
                          std::uint8_t* lod, std::uint8_t* spread, unsigned long long* uncertain,
                          double* block_sums, cudaStream_t stream) {
  const dim3 grid((in.params.camera.width + kBlockX - 1) / kBlockX,
                  (in.params.camera.height + kBlockY - 1) / kBlockY);
  if (in.tiles.tile_size == std::uint32_t(kBlockX) && in.tiles.tiles_x == grid.x &&
      in.tiles.sample_cameras != nullptr)
    render_tile_kernel<<<grid, dim3(kBlockX, kBlockY), 0, stream>>>(
        in, colour, missing, lod, spread, uncertain, block_sums);
  else
    render_any_tiles_kernel<<<grid, dim3(kBlockX, kBlockY), 0, stream>>>(
        in, colour, missing, lod, spread, uncertain, block_sums);
  LFC_CUDA_CHECK_LAUNCH();
}

}  // namespace lfc::cuda::detail
