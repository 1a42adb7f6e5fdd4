// Internal to lfc_cuda: the per-pixel render kernel and its launcher, compiled twice from
// this one source: ray_sampling.cu (LFC_RS_VARIANT exact: no FMA contraction, IEEE division
// and square root, the same floats as the host reference) and ray_sampling_fast.cu
// (LFC_RS_VARIANT fast: FMA contraction, approximate division and square root). The
// per-pixel body is lfc::sample_pixel in both.
#pragma once

#include <cstdint>

#include "cuda/device.cuh"
#include "vtklfc/core/lightfield/ray_sampling.h"

#ifndef LFC_RS_VARIANT
#error "define LFC_RS_VARIANT (exact or fast) before including ray_sampling_kernels.cuh"
#endif

namespace lfc::cuda::detail {

constexpr int kRenderBlockX = 16, kRenderBlockY = 16;  // one 16 x 16 tile per block
constexpr int kRenderThreads = kRenderBlockX * kRenderBlockY;

namespace LFC_RS_VARIANT {

namespace {
constexpr int kBlockX = kRenderBlockX, kBlockY = kRenderBlockY, kThreads = kRenderThreads;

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

// The input struct is a __grid_constant__ parameter: sample_pixel takes its address (its
// readers hold a pointer to it) without the kernel copying it to local memory.
__global__ void __launch_bounds__(kThreads)
    render_kernel(const __grid_constant__ RaySamplingInputs in, std::uint8_t* colour,
                  float* missing, std::uint8_t* lod, double* block_sums) {
  __shared__ double scratch[2 * kThreads / 32];
  const int x = blockIdx.x * kBlockX + threadIdx.x, y = blockIdx.y * kBlockY + threadIdx.y;
  const int w = in.params.camera.width, h = in.params.camera.height;
  double req = 0.0, miss = 0.0;
  if (x < w && y < h) {
    const PixelSample s = sample_pixel(in, x, y);
    const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
    reinterpret_cast<uchar4*>(colour)[i] =
        make_uchar4(to_u8(s.rgba[0]), to_u8(s.rgba[1]), to_u8(s.rgba[2]), to_u8(s.rgba[3]));
    missing[i] = s.required > 0.f ? s.missing / s.required : 0.f;
    lod[i] = s.lod;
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

}  // namespace

/// Enqueues the render kernel: colour, missing, LOD per pixel and two sums per block.
inline void launch_render(const RaySamplingInputs& in, std::uint8_t* colour, float* missing,
                          std::uint8_t* lod, double* block_sums, cudaStream_t stream) {
  const dim3 grid((in.params.camera.width + kBlockX - 1) / kBlockX,
                  (in.params.camera.height + kBlockY - 1) / kBlockY);
  render_kernel<<<grid, dim3(kBlockX, kBlockY), 0, stream>>>(in, colour, missing, lod, block_sums);
  LFC_CUDA_CHECK_LAUNCH();
}

}  // namespace LFC_RS_VARIANT

/// The other variant's launcher (defined in the other translation unit).
void launch_render_fast(const RaySamplingInputs& in, std::uint8_t* colour, float* missing,
                        std::uint8_t* lod, double* block_sums, cudaStream_t stream);

}  // namespace lfc::cuda::detail
