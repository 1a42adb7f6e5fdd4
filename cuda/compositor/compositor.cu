#include "cuda/compositor/compositor.cuh"

namespace lfc::cuda {

namespace {

constexpr int kThreads = 256;

__global__ void __launch_bounds__(kThreads)
    composite_kernel(CompositorView in, std::uint8_t* colour, std::uint8_t* sources,
                     std::uint8_t* source_view, unsigned long long* counts) {
  __shared__ unsigned int s_counts[kCompositorSourceCount];
  if (threadIdx.x < kCompositorSourceCount) s_counts[threadIdx.x] = 0u;
  __syncthreads();
  const std::size_t n = std::size_t(in.width) * std::size_t(in.height);
  const std::size_t i = std::size_t(blockIdx.x) * kThreads + threadIdx.x;
  if (i < n) {
    alignas(4) std::uint8_t rgba[4];
    const CompositorSource s = composite_pixel(in, i, rgba);
    reinterpret_cast<uchar4*>(colour)[i] = *reinterpret_cast<const uchar4*>(rgba);
    sources[i] = std::uint8_t(s);
    if (source_view) {
      alignas(4) std::uint8_t sc[4];
      source_colour(s, sc);
      reinterpret_cast<uchar4*>(source_view)[i] = *reinterpret_cast<const uchar4*>(sc);
    }
    if (counts) atomicAdd(&s_counts[int(s)], 1u);
  }
  __syncthreads();
  if (counts && threadIdx.x < kCompositorSourceCount && s_counts[threadIdx.x])
    atomicAdd(&counts[threadIdx.x], (unsigned long long)s_counts[threadIdx.x]);
}

}  // namespace

void composite(const CompositorView& d_view, std::uint8_t* d_colour, std::uint8_t* d_sources,
               std::uint8_t* d_source_view, unsigned long long* d_counts, cudaStream_t stream) {
  LFC_CHECK_MSG(d_view.width > 0 && d_view.height > 0,
                "compositor frame size " << d_view.width << "x" << d_view.height);
  LFC_CHECK(d_colour && d_sources);
  if (d_counts)
    LFC_CUDA_CHECK(
        cudaMemsetAsync(d_counts, 0, sizeof(unsigned long long) * kCompositorSourceCount, stream));
  const std::size_t n = std::size_t(d_view.width) * std::size_t(d_view.height);
  const unsigned blocks = unsigned((n + kThreads - 1) / kThreads);
  composite_kernel<<<blocks, kThreads, 0, stream>>>(d_view, d_colour, d_sources, d_source_view,
                                                    d_counts);
  LFC_CUDA_CHECK_LAUNCH();
}

namespace {
template <typename Img>
const std::uint8_t* upload_or_null(const Img* img, DeviceBuffer<std::uint8_t>& d, cudaStream_t s) {
  if (!img || img->empty()) return nullptr;
  d.resize(img->pixels.size(), "compositor source");
  d.upload(img->pixels.data(), img->pixels.size(), s);
  return d.data();
}
}  // namespace

CompositorCounts composite(const CompositorFrame& frame, int width, int height, ImageRGBA8& colour,
                           ImageGray8& sources, ImageRGBA8* source_view) {
  check_compositor_frame(frame, width, height);
  Stream stream;
  DeviceBuffer<std::uint8_t> d_full, d_lf, d_lod, d_spread, d_prev;
  CompositorView v = make_compositor_view(frame, width, height);
  v.full_volume = upload_or_null(frame.full_volume, d_full, stream);
  v.light_field = upload_or_null(frame.light_field, d_lf, stream);
  v.light_field_lod = upload_or_null(frame.light_field_lod, d_lod, stream);
  v.light_field_spread = upload_or_null(frame.light_field_spread, d_spread, stream);
  v.preview = upload_or_null(frame.preview, d_prev, stream);
  const std::size_t n = std::size_t(width) * std::size_t(height);
  DeviceBuffer<std::uint8_t> d_colour(4 * n, "composed colour"), d_sources(n, "source map");
  DeviceBuffer<std::uint8_t> d_view;
  if (source_view) d_view.resize(4 * n, "source-colour view");
  DeviceBuffer<unsigned long long> d_counts(kCompositorSourceCount, "source counts");
  // Poison: a pixel the kernel does not write shows up in the comparison with the CPU.
  d_colour.fill_bytes(0xcd, stream);
  d_sources.fill_bytes(0xcd, stream);
  if (source_view) d_view.fill_bytes(0xcd, stream);
  composite(v, d_colour.data(), d_sources.data(), source_view ? d_view.data() : nullptr,
            d_counts.data(), stream);
  colour = ImageRGBA8(width, height);
  sources = ImageGray8(width, height);
  d_colour.download(colour.pixels.data(), colour.pixels.size(), stream);
  d_sources.download(sources.pixels.data(), sources.pixels.size(), stream);
  if (source_view) {
    *source_view = ImageRGBA8(width, height);
    d_view.download(source_view->pixels.data(), source_view->pixels.size(), stream);
  }
  unsigned long long counts[kCompositorSourceCount];
  d_counts.download(counts, kCompositorSourceCount, stream);
  stream.synchronize();
  CompositorCounts out;
  for (int s = 0; s < kCompositorSourceCount; ++s) out.pixels[s] = counts[s];
  return out;
}

}  // namespace lfc::cuda
