// Event timing for benchmarks : warm-up runs, then each
// repetition between two events on the stream, median of the repetitions.
#pragma once

#include <utility>
#include <vector>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/stats.h"

namespace lfc::bench {

/// Median milliseconds of `repeats` runs of body() enqueued on `stream`, after `warmup`
/// untimed runs. body() must only enqueue work on `stream`.
template <class Body>
double time_median_ms(cudaStream_t stream, int warmup, int repeats, Body&& body) {
  for (int i = 0; i < warmup; ++i) body();
  std::vector<cuda::Event> starts, stops;
  starts.reserve(repeats);
  stops.reserve(repeats);
  for (int i = 0; i < repeats; ++i) {
    starts.emplace_back(true);
    stops.emplace_back(true);
  }
  for (int i = 0; i < repeats; ++i) {
    starts[i].record(stream);
    body();
    stops[i].record(stream);
  }
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream));
  std::vector<double> ms(repeats);
  for (int i = 0; i < repeats; ++i) ms[i] = stops[i].elapsed_ms_since(starts[i]);
  return median(std::move(ms));
}

}  // namespace lfc::bench
