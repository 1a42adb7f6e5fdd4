#include "cuda/lightfield/page_testing.cuh"

#include <algorithm>
#include <cmath>
#include <string>

#include "cuda/lightfield/tile_candidates.cuh"

// Compiled like ray_sampling.cu (CMakeLists.txt): no FMA contraction, IEEE division and
// square root, so the regions, distances, reaches and footprints are the host's doubles.
// The launchers of core's bodies: the footprints (rect_footprint, point_footprint), the
// rectangle tree's rules (lfc::page_tree, page_testing.h) and the candidate-list steps
// (tile_candidates.cuh, shared with the renderer's device lists).

namespace lfc::cuda {

namespace {

using detail::lanes_below;
using detail::PtNode;
using detail::warp_min;
using page_tree::distance2;
using page_tree::kSettled;

// Footprints of at most this many pages are marked by one lane (level_kernel).
constexpr std::uint64_t kLanePages = 16;

// Batch size and memory the constructor sizes the buffers for.
constexpr std::size_t kPresizedViews = 64;
constexpr std::size_t kPresizedBytes = std::size_t(64) << 20;

constexpr int kWarpsPerBlock = 4;
// Resident blocks per SM level_kernel is compiled for: 3 leaves it its ~150 registers
// without spills (4 would spill). On an H200 (docs/benchmarks.md) spilling cost more than
// occupancy gained: 6 blocks (80 registers) and 8 (64) ran the zoom-in 15-40% slower.
constexpr int kLevelBlocks = 3;
constexpr int kThreads = 32 * kWarpsPerBlock;
constexpr int kCompactWords = 256;  // bitset words per compaction block

// Counters (unsigned long long): node count of level d at [d], then these.
constexpr int kMaxLevels = 24;
constexpr int kPoolUsed = kMaxLevels, kRects = kMaxLevels + 1, kOverflow = kMaxLevels + 2;
constexpr int kCounters = kMaxLevels + 3;

struct Args {
  const LFCamera* cams;
  const CameraPages* pages;
  const glm::dvec3* points;
  const RenderParams* params;
  FootprintCamera* fcams;  // views x N
  std::uint32_t* lists;    // views x tiles x N
  std::uint32_t* counts;   // views x tiles
  std::uint32_t* scratch;  // block lists, per warp
  std::uint32_t* pool;
  unsigned long long pool_capacity;
  unsigned long long* counters;
  unsigned long long* bits;  // views x words
  SurfaceU surface;
  std::uint32_t N, views, tile_size, group, tiles_x, tiles_y, tiles, words, page_size;
  int width, height;
};

__global__ void __launch_bounds__(256) footprint_kernel(const Args a) {
  const std::uint64_t total = std::uint64_t(a.views) * a.N;
  for (std::uint64_t i = std::uint64_t(blockIdx.x) * blockDim.x + threadIdx.x; i < total;
       i += std::uint64_t(gridDim.x) * blockDim.x) {
    const std::uint32_t v = std::uint32_t(i / a.N), k = std::uint32_t(i % a.N);
    const RenderParams p = a.params[v];
    a.fcams[i] = footprint_camera(a.cams[k], p.camera, double(p.focal_depth));
  }
}

// build_tile_candidates for every (view, tile): one warp each.
__global__ void __launch_bounds__(kThreads) lists_kernel(const Args a) {
  const int lane = threadIdx.x & 31;
  const std::uint32_t gw = (blockIdx.x * blockDim.x + threadIdx.x) >> 5;
  const std::uint32_t nw = (gridDim.x * blockDim.x) >> 5;
  const std::uint32_t items = a.views * a.tiles;
  const int T = int(a.tile_size), W = a.width, H = a.height;
  for (std::uint32_t item = gw; item < items; item += nw) {
    const std::uint32_t v = item / a.tiles, t = item % a.tiles;
    const std::uint32_t tx = t % a.tiles_x, ty = t / a.tiles_x;
    const RenderParams p = a.params[v];
    const double r = double(p.aperture_radius);
    std::uint32_t* out = a.lists + std::size_t(item) * a.N;
    const int x0 = int(tx) * T, y0 = int(ty) * T;
    const int x1 = min(W, x0 + T), y1 = min(H, y0 + T);
    std::uint32_t cnt = 0;
    if (a.group > 1) {
      const std::uint32_t g = a.group, bx = tx / g * g, by = ty / g * g;
      const std::uint32_t ex = min(a.tiles_x, bx + g), ey = min(a.tiles_y, by + g);
      const TileRegion breg = tile_region(
          a.surface,
          tile_rays(p.camera, int(bx) * T, int(by) * T, min(W, int(ex) * T), min(H, int(ey) * T)));
      if (breg.rays) {
        std::uint32_t* blist = a.scratch + std::size_t(gw) * a.N;
        const std::uint32_t bn = detail::warp_query(a.points, a.N, r, breg, blist, lane);
        __syncwarp();
        const TileRegion reg = tile_region(a.surface, tile_rays(p.camera, x0, y0, x1, y1));
        if (reg.rays) cnt = detail::warp_filter(a.points, blist, bn, r, reg, out, lane);
        __syncwarp();
      }
    } else {
      const TileRegion reg = tile_region(a.surface, tile_rays(p.camera, x0, y0, x1, y1));
      if (reg.rays) cnt = detail::warp_query(a.points, a.N, r, reg, out, lane);
    }
    if (lane == 0) a.counts[item] = cnt;
  }
}

__device__ inline void set_page(unsigned long long* bits, PageIndex page) {
  unsigned long long* word = bits + (page >> 6);
  const unsigned long long m = 1ull << (page & 63u);
  if (!(__ldcg(word) & m)) atomicOr(word, m);  // L2 read: skips most repeated atomics
}

__device__ inline void mark_rect_serial(unsigned long long* bits, const CameraPages& c,
                                        const TexelRect& rect, std::uint32_t P) {
  for (std::uint32_t py = rect.y0 / P; py <= rect.y1 / P; ++py)
    for (std::uint32_t px = rect.x0 / P; px <= rect.x1 / P; ++px)
      set_page(bits, c.first_page + py * c.tiles_x + px);
}

// PageTester's mark(): the footprint's pages, or per pixel where one pixel step may jump
// pages. Warp-wide (every lane calls it with the same arguments).
__device__ void warp_mark(const Args& a, unsigned long long* bits, std::uint32_t k,
                          const FootprintCamera& fc, const TexelRect& rect, double error, int x0,
                          int y0, int x1, int y1, int lane) {
  const std::uint32_t P = a.page_size;
  const CameraPages c = a.pages[k];
  const std::uint32_t px0 = rect.x0 / P, px1 = rect.x1 / P, py0 = rect.y0 / P, py1 = rect.y1 / P;
  const std::uint32_t nx = px1 - px0 + 1;
  const std::uint64_t pages = std::uint64_t(nx) * (py1 - py0 + 1);
  const std::uint64_t pixels = std::uint64_t(x1 - x0) * std::uint64_t(y1 - y0);
  if (page_tree::marks_whole_footprint(pages, pixels)) {
    for (std::uint32_t i = lane; i < pages; i += 32)
      set_page(bits, c.first_page + (py0 + i / nx) * c.tiles_x + px0 + i % nx);
    return;
  }
  const int w = x1 - x0;
  for (std::uint32_t i = lane; i < pixels; i += 32) {
    const int x = x0 + int(i % std::uint32_t(w)), y = y0 + int(i / std::uint32_t(w));
    TexelRect pr;
    if (point_footprint(fc, x + 0.5, y + 0.5, error, pr)) mark_rect_serial(bits, c, pr, P);
  }
}

// One level of the rectangle tree: one warp per rectangle, PageTester's decisions.
__global__ void __launch_bounds__(kThreads, kLevelBlocks)
    level_kernel(const Args a, int level, int last_level, const PtNode* nodes_in, PtNode* nodes_out,
                 unsigned long long node_capacity) {
  const int lane = threadIdx.x & 31;
  const std::uint32_t gw = (blockIdx.x * blockDim.x + threadIdx.x) >> 5;
  const std::uint32_t nw = (gridDim.x * blockDim.x) >> 5;
  const unsigned long long items =
      level == 0 ? (unsigned long long)(a.views) * a.tiles : a.counters[level];
  unsigned long long rects = 0;  // this warp's, added once (not an atomic per rectangle)
  for (unsigned long long item = gw; item < items; item += nw) {
    std::uint32_t v, cnt_in;
    int x0, y0, x1, y1;
    const std::uint32_t* in;
    if (level == 0) {
      v = std::uint32_t(item / a.tiles);
      const std::uint32_t t = std::uint32_t(item % a.tiles);
      cnt_in = a.counts[item];
      in = a.lists + std::size_t(item) * a.N;
      const page_tree::PixelRect px =
          page_tree::tile_pixels(t, a.tiles_x, a.tile_size, a.width, a.height);
      x0 = px.x0, y0 = px.y0, x1 = px.x1, y1 = px.y1;
    } else {
      const PtNode nd = nodes_in[item];
      v = nd.view;
      cnt_in = nd.count;
      in = a.pool + nd.first;
      x0 = nd.x0, y0 = nd.y0, x1 = nd.x1, y1 = nd.y1;
    }
    if (cnt_in == 0) continue;
    ++rects;
    const RenderParams p = a.params[v];
    const double r = double(p.aperture_radius), tf = double(p.focal_depth);
    const TileRays rays = tile_rays(p.camera, x0, y0, x1, y1);
    const TileRegion reg = tile_region(a.surface, rays);
    if (!reg.rays) continue;
    const bool filter = reg.bounded && cnt_in > 1;
    const int w = x1 - x0, h = y1 - y0;
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
    double limit2 = 0.0;
    std::uint32_t count = cnt_in;
    bool split = false;
    if (filter) {
      double dub2 = 1e300;
      for (std::uint32_t i = lane; i < cnt_in; i += 32)
        dub2 = fmin(dub2, distance2(a.points[in[i] & ~kSettled], reg.q));
      const page_tree::ListFilter f = page_tree::list_filter(r, reg, warp_min(dub2));
      limit2 = f.limit2;
      count = 0;
      for (std::uint32_t i0 = 0; i0 < cnt_in; i0 += 32) {
        const std::uint32_t i = i0 + lane;
        const bool keep = i < cnt_in && distance2(a.points[in[i] & ~kSettled], reg.q) < limit2;
        count += __popc(__ballot_sync(0xffffffffu, keep));
      }
      split = page_tree::wants_split(count, reg, f.reach, w, h) && level < last_level;
    }
    // A split rectangle's list (with its settled marks) goes to the pool for its quadrants.
    unsigned long long first = 0;
    if (split) {
      if (lane == 0) {
        first = atomicAdd(a.counters + kPoolUsed, (unsigned long long)count);
        if (first + count > a.pool_capacity) atomicExch(a.counters + kOverflow, 1ull);
      }
      first = __shfl_sync(0xffffffffu, first, 0);
      if (first + count > a.pool_capacity) split = false;  // the batch is rerun
    }
    const FocalRect fr = focal_rect(x0, y0, x1, y1, tile_focal_quad(rays, tf));
    const FootprintCamera* fcams = a.fcams + std::size_t(v) * a.N;
    unsigned long long* bits = a.bits + std::size_t(v) * a.words;
    const std::uint32_t P = a.page_size;
    std::uint32_t pos = 0, open = 0;
    for (std::uint32_t i0 = 0; i0 < cnt_in; i0 += 32) {
      const std::uint32_t i = i0 + lane;
      std::uint32_t e = i < cnt_in ? in[i] : 0u;
      const bool keep =
          i < cnt_in && (!filter || distance2(a.points[e & ~kSettled], reg.q) < limit2);
      const unsigned kept = __ballot_sync(0xffffffffu, keep);
      const std::uint32_t at = pos + __popc(kept & lanes_below(lane));
      pos += __popc(kept);
      int act = 0;  // 1: open (goes down), 2: mark
      TexelRect rect;
      std::uint64_t pages = 0;
      if (keep && !(e & kSettled)) {
        const std::uint32_t k = e;
        const FootprintCamera& fc = fcams[k];
        if (rect_footprint(fc, fr, rect)) {
          pages = page_tree::footprint_pages(rect, P);
          act = page_tree::stays_open(split, rect, P, pixels, a.points[k], reg, r) ? 1 : 2;
        }
        if (act != 1) e |= kSettled;
      }
      if (keep && split) a.pool[first + at] = e;
      open += __popc(__ballot_sync(0xffffffffu, act == 1));
      // A footprint of a few pages is marked by its own lane (the lanes' L2 reads in flight
      // together); larger ones, and those marked per pixel, by the whole warp, one at a time.
      // The same pages either way (warp_mark's rectangle case).
      const bool own =
          act == 2 && pages <= kLanePages && page_tree::marks_whole_footprint(pages, pixels);
      if (own) mark_rect_serial(bits, a.pages[e & ~kSettled], rect, P);
      unsigned marks = __ballot_sync(0xffffffffu, act == 2 && !own);
      while (marks) {
        const int src = __ffs(marks) - 1;
        marks &= marks - 1;
        const std::uint32_t k = __shfl_sync(0xffffffffu, e & ~kSettled, src);
        TexelRect rc;
        rc.x0 = __shfl_sync(0xffffffffu, rect.x0, src);
        rc.y0 = __shfl_sync(0xffffffffu, rect.y0, src);
        rc.x1 = __shfl_sync(0xffffffffu, rect.x1, src);
        rc.y1 = __shfl_sync(0xffffffffu, rect.y1, src);
        warp_mark(a, bits, k, fcams[k], rc, fr.error, x0, y0, x1, y1, lane);
      }
    }
    if (!split || open == 0) continue;
    page_tree::PixelRect quads[4];
    const int nc = page_tree::quadrants({x0, y0, x1, y1}, quads);
    if (lane < nc) {
      unsigned long long base = 0;
      if (lane == 0) base = atomicAdd(a.counters + level + 1, (unsigned long long)nc);
      base = __shfl_sync((1u << nc) - 1u, base, 0);
      if (base + nc > node_capacity) {
        if (lane == 0) atomicExch(a.counters + kOverflow, 1ull);
      } else {
        const page_tree::PixelRect& q = quads[lane];
        nodes_out[base + lane] = PtNode{v, q.x0, q.y0, q.x1, q.y1, count, first};
      }
    }
  }
  if (lane == 0 && rects) atomicAdd(a.counters + kRects, rects);
}

// Compaction 1: set bits per block of kCompactWords words.
__global__ void __launch_bounds__(kCompactWords)
    count_kernel(const unsigned long long* bits, std::uint32_t* block_sums) {
  __shared__ std::uint32_t s[kCompactWords / 32];
  const std::size_t i = std::size_t(blockIdx.x) * kCompactWords + threadIdx.x;
  std::uint32_t c = __popcll(bits[i]);
  for (int o = 16; o > 0; o >>= 1) c += __shfl_xor_sync(0xffffffffu, c, o);
  if ((threadIdx.x & 31) == 0) s[threadIdx.x >> 5] = c;
  __syncthreads();
  if (threadIdx.x == 0) {
    std::uint32_t t = 0;
    for (int j = 0; j < kCompactWords / 32; ++j) t += s[j];
    block_sums[blockIdx.x] = t;
  }
}

// Compaction 2 (one block of 1024): exclusive scan of the block sums in place; the header's
// view offsets (views start at block v * per_view).
__global__ void __launch_bounds__(1024)
    scan_kernel(std::uint32_t* block_sums, std::uint32_t n, std::uint32_t per_view,
                std::uint32_t views, std::uint32_t* offsets) {
  __shared__ std::uint32_t s[1024];
  const std::uint32_t chunk = (n + 1023) / 1024;
  const std::uint32_t b = threadIdx.x * chunk, e = min(n, b + chunk);
  std::uint32_t sum = 0;
  for (std::uint32_t i = b; i < e; ++i) sum += block_sums[i];
  s[threadIdx.x] = sum;
  __syncthreads();
  for (int o = 1; o < 1024; o <<= 1) {
    const std::uint32_t add = threadIdx.x >= std::uint32_t(o) ? s[threadIdx.x - o] : 0u;
    __syncthreads();
    s[threadIdx.x] += add;
    __syncthreads();
  }
  std::uint32_t run = s[threadIdx.x] - sum;  // exclusive
  for (std::uint32_t i = b; i < e; ++i) {
    const std::uint32_t c = block_sums[i];
    block_sums[i] = run;
    run += c;
  }
  __syncthreads();
  for (std::uint32_t v = threadIdx.x; v < views; v += 1024) offsets[v] = block_sums[v * per_view];
  if (threadIdx.x == 0) offsets[views] = s[1023];
}

// Compaction 3: each block writes its words' pages in increasing order and clears them.
__global__ void __launch_bounds__(kCompactWords)
    write_kernel(unsigned long long* bits, const std::uint32_t* block_offsets,
                 std::uint32_t per_view, std::uint32_t* pages, unsigned long long capacity) {
  __shared__ std::uint32_t s[kCompactWords / 32];
  const std::size_t i = std::size_t(blockIdx.x) * kCompactWords + threadIdx.x;
  unsigned long long word = bits[i];
  const std::uint32_t c = __popcll(word);
  const int lane = threadIdx.x & 31, warp = threadIdx.x >> 5;
  std::uint32_t incl = c;
  for (int o = 1; o < 32; o <<= 1) {
    const std::uint32_t y = __shfl_up_sync(0xffffffffu, incl, o);
    if (lane >= o) incl += y;
  }
  if (lane == 31) s[warp] = incl;
  __syncthreads();
  std::uint32_t before = 0;
  for (int j = 0; j < warp; ++j) before += s[j];
  if (!word) return;
  unsigned long long at = (unsigned long long)block_offsets[blockIdx.x] + before + incl - c;
  // Page index within the view: word index within the view times 64.
  const std::uint64_t view_word =
      std::uint64_t(blockIdx.x % per_view) * kCompactWords + threadIdx.x;
  while (word) {
    const int bit = __ffsll((long long)word) - 1;
    word &= word - 1;
    if (at < capacity) pages[at] = std::uint32_t(view_word * 64u + std::uint64_t(bit));
    ++at;
  }
  bits[i] = 0ull;
}

}  // namespace

// ---------------------------------------------------------------------------------------

DevicePageTester::DevicePageTester(const LightField& lf, int width, int height,
                                   std::uint32_t tile_size)
    : lf_(lf), width_(width), height_(height), tile_size_(tile_size) {
  LFC_CHECK_MSG(width > 0 && height > 0,
                "device page tester: viewport " << width << " x " << height);
  LFC_CHECK_MSG(tile_size >= 1, "device page tester: tile size " << tile_size);
  const std::uint32_t N = lf.camera_count();
  LFC_CHECK_MSG(N >= 1 && N < kSettled, "device page tester: " << N << " cameras");
  group_ = tile_group_size(tile_size);
  tiles_x_ = (std::uint32_t(width) + tile_size - 1) / tile_size;
  tiles_y_ = (std::uint32_t(height) + tile_size - 1) / tile_size;
  groups_x_ = (tiles_x_ + group_ - 1) / group_;
  levels_ = page_tree::tree_levels(tile_size);
  LFC_CHECK_MSG(levels_ <= kMaxLevels, "device page tester: tile size " << tile_size);
  int dev = 0;
  LFC_CUDA_CHECK(cudaGetDevice(&dev));
  LFC_CUDA_CHECK(cudaDeviceGetAttribute(&sms_, cudaDevAttrMultiProcessorCount, dev));
  // With depth slabs each camera's footprint covers the depth ranges of all its slab
  // images (as the host tester's), and run() adds the pages of the slabs >= 1.
  std::vector<LFCamera> cams(N);
  for (std::uint32_t k = 0; k < N; ++k) cams[k] = slab_union_camera(lf, k);
  d_cameras_.resize(N, "page testing: cameras");
  d_cameras_.upload(cams.data(), N, stream_);
  d_pages_.resize(N, "page testing: page grid");
  d_pages_.upload(lf.layout().cameras().data(), N, stream_);
  std::vector<glm::dvec3> points(N);
  for (std::uint32_t k = 0; k < N; ++k) points[k] = lf.index().point(k);
  d_points_.resize(N, "page testing: camera centres");
  d_points_.upload(points.data(), N, stream_);
  d_counters_.resize(kCounters, "page testing: counters");
  const std::size_t words = (std::size_t(lf.layout().page_count()) + 63) / 64;
  words_ = std::uint32_t((words + kCompactWords - 1) / kCompactWords * kCompactWords);
  if (words_ == 0) words_ = kCompactWords;
  pool_capacity_ = std::size_t(1) << 22;
  d_pool_.resize(pool_capacity_, "page testing: list pool");
  // Load the kernels now: with lazy module loading the first batch would pay for it.
  cudaFuncAttributes attr;
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, footprint_kernel));
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, lists_kernel));
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, level_kernel));
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, count_kernel));
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, scan_kernel));
  LFC_CUDA_CHECK(cudaFuncGetAttributes(&attr, write_kernel));
  // Buffers for batches of up to kPresizedViews views (a strategy's batch), within
  // kPresizedBytes, so that the first frames allocate nothing.
  const std::size_t tiles = std::size_t(tiles_x_) * tiles_y_;
  std::size_t nodes = tiles;
  for (int l = 1; l < levels_; ++l) nodes *= 4;
  const std::size_t per_view = N * (sizeof(FootprintCamera) + tiles * 4) +
                               (levels_ > 1 ? 2 * nodes * sizeof(PtNode) : 0) + words_ * 8 + 64;
  reserve(std::clamp<std::size_t>(kPresizedBytes / per_view, 1, kPresizedViews));
}

void DevicePageTester::reserve(std::size_t views) {
  if (views <= capacity_) return;
  const std::size_t n = std::max(views, capacity_ * 2);
  const std::size_t N = lf_.camera_count(), tiles = std::size_t(tiles_x_) * tiles_y_;
  stream_.synchronize();
  d_params_.resize(n, "page testing: view parameters");
  h_params_ = PinnedBuffer<RenderParams>(n, "page testing: view parameters (pinned)");
  d_fcams_.resize(n * N, "page testing: footprint records");
  d_lists_.resize(n * tiles * N, "page testing: tile candidate lists");
  d_counts_.resize(n * tiles, "page testing: tile list counts");
  if (group_ > 1) {
    scratch_warps_ = std::uint32_t(std::min<std::size_t>(n * tiles, 2048));
    scratch_warps_ = (scratch_warps_ + kWarpsPerBlock - 1) / kWarpsPerBlock * kWarpsPerBlock;
    d_scratch_.resize(std::size_t(scratch_warps_) * N, "page testing: block lists");
  }
  node_capacity_ = n * tiles;
  for (int l = 1; l < levels_; ++l) node_capacity_ *= 4;
  if (levels_ > 1) {
    d_nodes_[0].resize(node_capacity_, "page testing: rectangles");
    d_nodes_[1].resize(node_capacity_, "page testing: rectangles");
  }
  d_bits_.resize(n * words_, "page testing: page bitsets");
  d_bits_.fill_bytes(0, stream_);
  d_block_sums_.resize(n * (words_ / kCompactWords), "page testing: block sums");
  const std::size_t pages = std::max<std::size_t>(
      d_out_.empty() ? 0 : d_out_.size() - 2 - capacity_ - 1, std::size_t(1) << 20);
  d_out_.resize(2 + n + 1 + pages, "page testing: output");
  copy_pages_ = std::max<std::size_t>(copy_pages_, 1u << 16);
  const std::size_t copy = std::min(2 + n + 1 + copy_pages_, d_out_.size());
  if (h_out_.size() < copy) h_out_ = PinnedBuffer<std::uint32_t>(copy, "page testing: output");
  capacity_ = n;
  stream_.synchronize();
}

void DevicePageTester::enqueue(std::size_t n) {
  Args a;
  a.cams = d_cameras_.data();
  a.pages = d_pages_.data();
  a.points = d_points_.data();
  a.params = d_params_.data();
  a.fcams = d_fcams_.data();
  a.lists = d_lists_.data();
  a.counts = d_counts_.data();
  a.scratch = d_scratch_.data();
  a.pool = d_pool_.data();
  a.pool_capacity = pool_capacity_;
  a.counters = d_counters_.data();
  a.bits = d_bits_.data();
  a.surface = lf_.surface();
  a.N = lf_.camera_count();
  a.views = std::uint32_t(n);
  a.tile_size = tile_size_;
  a.group = group_;
  a.tiles_x = tiles_x_;
  a.tiles_y = tiles_y_;
  a.tiles = tiles_x_ * tiles_y_;
  a.words = words_;
  a.page_size = lf_.layout().page_size();
  a.width = width_;
  a.height = height_;
  cudaStream_t s = stream_;
  d_counters_.fill_bytes(0, s);
  const std::uint64_t records = std::uint64_t(n) * a.N;
  footprint_kernel<<<unsigned(std::min<std::uint64_t>((records + 255) / 256, 4096)), 256, 0, s>>>(
      a);
  LFC_CUDA_CHECK_LAUNCH();
  const std::uint64_t items = std::uint64_t(n) * a.tiles;
  std::uint64_t list_warps = items;
  if (group_ > 1) list_warps = std::min<std::uint64_t>(list_warps, scratch_warps_);
  lists_kernel<<<unsigned((list_warps + kWarpsPerBlock - 1) / kWarpsPerBlock), kThreads, 0, s>>>(a);
  LFC_CUDA_CHECK_LAUNCH();
  // Enough warps for every level's rectangles (grid-stride beyond that).
  const unsigned level_blocks = unsigned(sms_) * 16;
  for (int level = 0; level < levels_; ++level) {
    const PtNode* in = level == 0 ? nullptr : d_nodes_[(level - 1) & 1].data();
    PtNode* out = level + 1 < levels_ ? d_nodes_[level & 1].data() : nullptr;
    const unsigned blocks = level == 0
                                ? unsigned(std::min<std::uint64_t>(
                                      (items + kWarpsPerBlock - 1) / kWarpsPerBlock, level_blocks))
                                : level_blocks;
    level_kernel<<<blocks, kThreads, 0, s>>>(a, level, levels_ - 1, in, out, node_capacity_);
    LFC_CUDA_CHECK_LAUNCH();
  }
  const std::uint32_t per_view = words_ / kCompactWords;
  const std::uint32_t blocks = per_view * std::uint32_t(n);
  std::uint32_t* header = d_out_.data();
  count_kernel<<<blocks, kCompactWords, 0, s>>>(d_bits_.data(), d_block_sums_.data());
  LFC_CUDA_CHECK_LAUNCH();
  scan_kernel<<<1, 1024, 0, s>>>(d_block_sums_.data(), blocks, per_view, std::uint32_t(n),
                                 header + 2);
  LFC_CUDA_CHECK_LAUNCH();
  const std::size_t head = 2 + n + 1;
  write_kernel<<<blocks, kCompactWords, 0, s>>>(d_bits_.data(), d_block_sums_.data(), per_view,
                                                header + head, d_out_.size() - head);
  LFC_CUDA_CHECK_LAUNCH();
  // Header words 0 and 1: the overflow flag and the rectangle count (low 32 bits).
  LFC_CUDA_CHECK(
      cudaMemcpyAsync(header, d_counters_.data() + kOverflow, 4, cudaMemcpyDeviceToDevice, s));
  LFC_CUDA_CHECK(
      cudaMemcpyAsync(header + 1, d_counters_.data() + kRects, 4, cudaMemcpyDeviceToDevice, s));
}

void DevicePageTester::run(const RenderParams* params, std::size_t n,
                           std::vector<PageIndex>* outs) {
  if (n == 0) return;
  for (std::size_t i = 0; i < n; ++i)
    LFC_CHECK_MSG(params[i].camera.width == width_ && params[i].camera.height == height_,
                  "device page tester: view " << i << " is " << params[i].camera.width << " x "
                                              << params[i].camera.height << ", the tester "
                                              << width_ << " x " << height_);
  LFC_CHECK_MSG(n < (std::size_t(1) << 20), "device page tester: batch of " << n << " views");
  reserve(n);
  stats_ = Stats{};
  std::copy(params, params + n, h_params_.data());
  d_params_.upload(h_params_.data(), n, stream_);
  const std::size_t head = 2 + n + 1;
  for (;;) {
    enqueue(n);
    const std::size_t copy = std::min(head + copy_pages_, d_out_.size());
    if (h_out_.size() < copy) h_out_ = PinnedBuffer<std::uint32_t>(copy, "page testing: output");
    d_out_.download(h_out_.data(), copy, stream_);
    stream_.synchronize();
    const std::uint32_t* h = h_out_.data();
    const std::size_t total = h[2 + n];
    const bool pool_overflow = h[0] != 0;
    const bool out_overflow = head + total > d_out_.size();
    if (pool_overflow || out_overflow) {
      // Rare: a larger pool or output buffer, and the batch again (the bitsets were cleared).
      if (pool_overflow) {
        pool_capacity_ *= 4;
        d_pool_.resize(pool_capacity_, "page testing: list pool");
      }
      if (out_overflow) d_out_.resize(head + total + total / 4, "page testing: output");
      ++stats_.reruns;
      LFC_CHECK_MSG(stats_.reruns < 8, "device page tester: buffers keep overflowing");
      continue;
    }
    stats_.rects = h[1];
    stats_.pages = total;
    if (head + total > copy) {
      // The pages outgrew the copy: fetch the rest, and copy more next time.
      if (h_out_.size() < head + total) {
        PinnedBuffer<std::uint32_t> bigger(head + total + total / 4, "page testing: output");
        std::copy(h_out_.data(), h_out_.data() + copy, bigger.data());
        h_out_ = std::move(bigger);
      }
      d_out_.download(h_out_.data() + copy, head + total - copy, stream_, copy);
      stream_.synchronize();
      copy_pages_ = std::min(d_out_.size() - head, total + total / 4);
    }
    const std::uint32_t* offsets = h_out_.data() + 2;
    const std::uint32_t* pages = h_out_.data() + head;
    for (std::size_t i = 0; i < n; ++i) {
      outs[i].assign(pages + offsets[i], pages + offsets[i + 1]);
      add_slab_pages(lf_, outs[i]);
    }
    return;
  }
}

// ---------------------------------------------------------------------------------------

DevicePageQuery::DevicePageQuery(const LightField& lf, int width, int height,
                                 std::uint32_t tile_size)
    : lf_(lf), width_(width), height_(height), tester_(lf, width, height, tile_size) {}

void DevicePageQuery::pages_for_view(const ViewParams& view, std::vector<PageIndex>& out) const {
  pages_for_views(&view, 1, &out);
}

void DevicePageQuery::pages_for_views(const ViewParams* views, std::size_t n,
                                      std::vector<PageIndex>* outs) const {
  std::lock_guard<std::mutex> lock(mutex_);
  params_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    params_[i] = make_render_params(views[i], lf_, width_, height_);
  tester_.run(params_.data(), n, outs);
}

DevicePageTester::Stats DevicePageQuery::last_stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tester_.stats();
}

}  // namespace lfc::cuda
