// Page testing on the device (mirrors core/lightfield/page_testing.h and
// light_field_page_query.h): for a batch of views, the same sorted page lists as
// lfc::PageTester::run at one tile size, from the same LFC_HOST_DEVICE bodies (footprints,
// regions and the rectangle tree's rules, lfc::page_tree in page_testing.h), compiled
// without FMA contraction so every double is the host's. The tile candidate lists are
// built on the device (cuda/lightfield/tile_candidates.cuh, the steps the renderer's device lists
// use too), then the rectangle tree of every tile is walked level by level: one warp per
// rectangle filters its candidates (page_tree::list_filter), projects each open camera's
// footprint and marks pages (atomicOr into a per-view bitset) or hands the camera to the
// rectangle's quadrants. The host's "covered" settle rule only
// saves work (a quadrant's footprint lies inside its rectangle's), so it is left out and
// the page sets are the same. A compaction writes each view's pages in increasing order.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/cache/view_page_query.h"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfc::cuda {

namespace detail {
/// A rectangle of the tree below level 0: pixels [x0, x1) x [y0, y1) of view `view`, and
/// its candidate list (with settled marks) in the list pool.
struct PtNode {
  std::uint32_t view;
  int x0, y0, x1, y1;
  std::uint32_t count;
  unsigned long long first;
};
}  // namespace detail

/// Device page tester of one light field, viewport and tile size. Owns its stream and
/// buffers (sized for 64 views at construction, grown on demand, kept between batches).
/// Not thread-safe: one caller at a time (DevicePageQuery serialises).
class DevicePageTester {
 public:
  DevicePageTester(const LightField& lf, int width, int height, std::uint32_t tile_size);

  /// outs[i] = the sorted pages of PageTester::run(lf, params[i], tile_size) for i < n.
  /// Every params[i].camera must have the tester's viewport. One upload of the batch's
  /// parameters, one launch sequence, one copy back (a second one only when the pages
  /// outgrow what was copied, which also widens the next batches' copy). Synchronous.
  void run(const RenderParams* params, std::size_t n, std::vector<PageIndex>* outs);

  /// Work of the last batch.
  struct Stats {
    std::uint64_t rects = 0;  ///< rectangles visited (tiles and sub-rectangles)
    std::uint64_t pages = 0;  ///< pages returned, over the batch
    int reruns = 0;           ///< batches rerun because the list pool overflowed
  };
  const Stats& stats() const { return stats_; }
  std::uint32_t tile_size() const { return tile_size_; }
  /// Levels of the rectangle tree (tile, quadrants, ... down to 4-pixel sides).
  int levels() const { return levels_; }

 private:
  void reserve(std::size_t views);
  void enqueue(std::size_t n);

  const LightField& lf_;
  int width_, height_;
  std::uint32_t tile_size_, group_, tiles_x_, tiles_y_, groups_x_;
  int levels_ = 1;
  std::size_t capacity_ = 0;  // views the batch buffers hold
  std::uint32_t words_ = 0;   // 64-bit words per view bitset (padded)
  std::size_t node_capacity_ = 0, pool_capacity_ = 0, copy_pages_ = 0;
  Stream stream_;
  DeviceBuffer<LFCamera> d_cameras_;
  DeviceBuffer<CameraPages> d_pages_;
  DeviceBuffer<glm::dvec3> d_points_;
  DeviceBuffer<RenderParams> d_params_;
  DeviceBuffer<FootprintCamera> d_fcams_;        // views x cameras
  DeviceBuffer<std::uint32_t> d_lists_;          // views x tiles x cameras
  DeviceBuffer<std::uint32_t> d_counts_;         // views x tiles
  DeviceBuffer<std::uint32_t> d_scratch_;        // block lists (tiles smaller than 32)
  DeviceBuffer<detail::PtNode> d_nodes_[2];      // rectangle records of two levels
  DeviceBuffer<std::uint32_t> d_pool_;           // candidate lists of split rectangles
  DeviceBuffer<unsigned long long> d_counters_;  // node counts per level, pool use, rects, overflow
  DeviceBuffer<unsigned long long> d_bits_;      // views x words_
  DeviceBuffer<std::uint32_t> d_block_sums_;
  DeviceBuffer<std::uint32_t> d_out_;  // header (overflow, rects, n + 1 offsets), then pages
  PinnedBuffer<RenderParams> h_params_;
  PinnedBuffer<std::uint32_t> h_out_;
  std::uint32_t scratch_warps_ = 0;
  int sms_ = 1;
  Stats stats_;
};

/// ViewPageQuery answered on the GPU (the strategies' page test, as LightFieldPageQuery
/// answers it on the CPU, with identical page lists). Safe to call from several threads:
/// calls are serialised on one device tester (a batch is one launch sequence). The light
/// field must outlive the query; constructing it needs a usable device.
class DevicePageQuery : public ViewPageQuery {
 public:
  DevicePageQuery(const LightField& lf, int width, int height, std::uint32_t tile_size = 64);

  const PageLayout& layout() const override { return lf_.layout(); }
  void pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const override;
  void pages_for_views(const ViewParams* views, std::size_t n,
                       std::vector<PageIndex>* outs) const override;

  const LightField& light_field() const { return lf_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::uint32_t tile_size() const { return tester_.tile_size(); }
  /// The last batch's work (read it from the thread that asked).
  DevicePageTester::Stats last_stats() const;

 private:
  const LightField& lf_;
  int width_, height_;
  mutable std::mutex mutex_;
  mutable DevicePageTester tester_;
  mutable std::vector<RenderParams> params_;
};

}  // namespace lfc::cuda
