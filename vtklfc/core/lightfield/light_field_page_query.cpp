#include "vtklfc/core/lightfield/light_field_page_query.h"

#include <algorithm>
#include <thread>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/page_ray_weights.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfc {

LightFieldPageQuery::LightFieldPageQuery(const LightField& lf, int width, int height,
                                         std::uint32_t tile_size, int threads)
    : lf_(lf), width_(width), height_(height), tile_size_(tile_size) {
  LFC_CHECK_MSG(width > 0 && height > 0, "viewport " << width << " x " << height);
  LFC_CHECK_MSG(tile_size >= 1, "tile size " << tile_size);
  LFC_CHECK_MSG(threads >= 0 && threads <= 1024, "page-testing threads " << threads);
  threads_ = threads > 0 ? threads
                         : std::clamp(int(std::thread::hardware_concurrency()), 1, kMaxAutoThreads);
}

void LightFieldPageQuery::pages_for_view(const ViewParams& view,
                                         std::vector<PageIndex>& out) const {
  thread_local PageTester tester;
  tester.run(lf_, make_render_params(view, lf_, width_, height_), tile_size_, out);
}

void LightFieldPageQuery::page_ray_weights(const ViewParams& view,
                                           const std::vector<PageIndex>& pages,
                                           std::vector<float>& weights) const {
  lfc::page_ray_weights(lf_, view, width_, height_, tile_size_, pages, weights);
}

void LightFieldPageQuery::pages_for_views(const ViewParams* views, std::size_t n,
                                          std::vector<PageIndex>* outs) const {
  std::unique_lock<std::mutex> lock(pool_mutex_, std::defer_lock);
  if (threads_ <= 1 || n <= 1 || !lock.try_lock()) {
    ViewPageQuery::pages_for_views(views, n, outs);
    return;
  }
  if (!pool_) pool_ = std::make_unique<WorkerPool>(threads_);
  pool_->run(n, [&](std::size_t i) { pages_for_view(views[i], outs[i]); });
}

}  // namespace lfc
