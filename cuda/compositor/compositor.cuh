// CUDA launcher of the per-pixel LOD compositor (mirrors core/compositor/compositor_cpu.h):
// one thread per pixel runs lfc::composite_pixel, the same body as the CPU launcher, and
// writes the composed colour, the source per pixel, optionally the source-colour view and
// per-source pixel counts.
#pragma once

#include <cstdint>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/compositor/compositor_cpu.h"

namespace lfc::cuda {

/// Enqueues the composition of a frame whose images (the pointers of `d_view`) are device
/// memory. d_colour: width * height RGBA8; d_sources: width * height bytes
/// (CompositorSource); d_source_view (RGBA8) and d_counts (kCompositorSourceCount
/// counters, zeroed here) may be null.
void composite(const CompositorView& d_view, std::uint8_t* d_colour, std::uint8_t* d_sources,
               std::uint8_t* d_source_view, unsigned long long* d_counts, cudaStream_t stream);

/// Host convenience with the interface of lfc::composite_cpu: uploads the frame, composes
/// on the device, downloads the outputs. Synchronous; for tests.
CompositorCounts composite(const CompositorFrame& frame, int width, int height, ImageRGBA8& colour,
                           ImageGray8& sources, ImageRGBA8* source_view = nullptr);

}  // namespace lfc::cuda
