// The CUDA backend of the strategy benchmark (lfcvr bench strategies --backend cuda):
// page tests on the GPU (DevicePageQuery, the same page lists as the CPU's), and uploads
// through the device page cache, where every batch the frame driver hands over is
// published and waited for, so a time budget's clock sees the real PCIe transfers (host
// staging, copy, scatter) and not only their enqueueing. Benchmark code: lfc_cuda_bench.
#pragma once

#include <memory>
#include <vector>

#include "cuda/cache/page_cache.cuh"
#include "cuda/lightfield/page_testing.cuh"
#include "bench/cache/strategy_bench.h"
#include "vtklfc/core/lightfield/light_field_page_query.h"

namespace lfc::cuda {

/// Page tests on the device; the ray-weight estimate that orders lru's loads stays the
/// CPU's (LightFieldPageQuery::page_ray_weights: ray sampling of a few hundred pixels).
class BenchDeviceQuery : public ViewPageQuery {
 public:
  BenchDeviceQuery(const LightFieldPageQuery& cpu)
      : cpu_(cpu), gpu_(cpu.light_field(), cpu.width(), cpu.height(), cpu.tile_size()) {}
  const PageLayout& layout() const override { return cpu_.layout(); }
  void pages_for_view(const ViewParams& v, std::vector<PageIndex>& out) const override {
    gpu_.pages_for_view(v, out);
  }
  void pages_for_views(const ViewParams* v, std::size_t n,
                       std::vector<PageIndex>* outs) const override {
    gpu_.pages_for_views(v, n, outs);
  }
  void page_ray_weights(const ViewParams& v, const std::vector<PageIndex>& pages,
                        std::vector<float>& w) const override {
    cpu_.page_ray_weights(v, pages, w);
  }

 private:
  const LightFieldPageQuery& cpu_;
  DevicePageQuery gpu_;
};

/// StrategyBenchConfig::make_uploader for the device page cache (one per strategy run,
/// sized to the host cache).
StrategyBenchConfig::UploaderFactory device_uploader_factory();

}  // namespace lfc::cuda
