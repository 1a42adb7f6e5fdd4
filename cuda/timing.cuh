// Event timing for benchmarks (METHOD.md "Time properly"): warm-up runs, then each
// repetition between two events on the stream, median of the repetitions.
#pragma once

#include <algorithm>
#include <vector>

#include "cuda/gpu_memory.cuh"

namespace lfc::cuda {

/// Median milliseconds of `repeats` runs of body() enqueued on `stream`, after `warmup`
/// untimed runs. body() must only enqueue work on `stream`.
template <class Body>
double time_median_ms(cudaStream_t stream, int warmup, int repeats, Body&& body) {
  for (int i = 0; i < warmup; ++i) body();
  std::vector<Event> starts, stops;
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
  std::nth_element(ms.begin(), ms.begin() + repeats / 2, ms.end());
  return ms[repeats / 2];
}

}  // namespace lfc::cuda
