// The render kernel compiled with FMA contraction and approximate division and square root
// (see ray_sampling_kernels.cuh): RenderPrecision::Fast.
#define LFC_RS_VARIANT fast
#include "cuda/ray_sampling_kernels.cuh"

namespace lfc::cuda::detail {

void launch_render_fast(const RaySamplingInputs& in, std::uint8_t* colour, float* missing,
                        std::uint8_t* lod, double* block_sums, cudaStream_t stream) {
  fast::launch_render(in, colour, missing, lod, block_sums, stream);
}

}  // namespace lfc::cuda::detail
