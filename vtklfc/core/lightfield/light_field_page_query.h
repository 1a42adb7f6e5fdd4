// ViewPageQuery (core/cache/view_page_query.h) for a light field, viewport and tile size:
// page testing of each asked view. Safe to call from several threads at once (scratch is
// per thread). pages_for_views runs a batch of views on a small pool of worker threads
// (started on first use, one batch at a time; a batch asked for while another runs is
// answered on the calling thread): the answers do not depend on the thread count. The
// light field must outlive the query.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "vtklfc/core/cache/view_page_query.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/worker_pool.h"

namespace lfc {

class LightFieldPageQuery : public ViewPageQuery {
 public:
  /// tile_size: 16 reproduces the renderer's lists; strategies use coarser tiles (64)
  /// for speed, still conservative. threads: for pages_for_views, counting the caller;
  /// 0 = std::thread::hardware_concurrency() up to kMaxAutoThreads; 1 = no pool.
  LightFieldPageQuery(const LightField& lf, int width, int height, std::uint32_t tile_size = 64,
                      int threads = 0);

  const PageLayout& layout() const override { return lf_.layout(); }
  void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const override;
  void pages_for_views(const ViewParams* views, std::size_t n,
                       std::vector<PageIndex>* outs) const override;
  /// page_ray_weights.h: ray sampling of about 768 of the viewport's pixels.
  void page_ray_weights(const ViewParams& view, const std::vector<PageIndex>& pages,
                        std::vector<float>& weights) const override;

  const LightField& light_field() const { return lf_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::uint32_t tile_size() const { return tile_size_; }
  /// Threads pages_for_views uses (the caller included).
  int threads() const { return threads_; }

  /// The automatic thread count stops here: a frame's batch is a few dozen views.
  static constexpr int kMaxAutoThreads = 8;

 private:
  const LightField& lf_;
  int width_, height_;
  std::uint32_t tile_size_;
  int threads_;
  mutable std::mutex pool_mutex_;  // held while a batch uses the pool
  mutable std::unique_ptr<WorkerPool> pool_;
};

}  // namespace lfc
