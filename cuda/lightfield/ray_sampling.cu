#include "cuda/lightfield/ray_sampling.cuh"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "cuda/lightfield/ray_sampling_kernels.cuh"
#include "cuda/lightfield/tile_candidates.cuh"

namespace lfc::cuda {

namespace {

constexpr int kBlockX = detail::kRenderBlockX, kBlockY = detail::kRenderBlockY;
constexpr int kThreads = detail::kRenderThreads;

// Fixed-order sum of the block sums (one block): the frame sums do not depend on scheduling.
__global__ void __launch_bounds__(256)
    frame_sums_kernel(const double* block_sums, int n, double* sums) {
  __shared__ double pa[256], pb[256];
  double a = 0.0, b = 0.0;
  for (int i = threadIdx.x; i < n; i += 256) {
    a += block_sums[2 * i];
    b += block_sums[2 * i + 1];
  }
  pa[threadIdx.x] = a;
  pb[threadIdx.x] = b;
  __syncthreads();
  for (int stride = 128; stride > 0; stride >>= 1) {
    if (int(threadIdx.x) < stride) {
      pa[threadIdx.x] += pa[threadIdx.x + stride];
      pb[threadIdx.x] += pb[threadIdx.x + stride];
    }
    __syncthreads();
  }
  if (threadIdx.x == 0) {
    sums[0] = pa[0];
    sums[1] = pb[0];
  }
}

__global__ void __launch_bounds__(kThreads)
    pages_read_kernel(const __grid_constant__ RaySamplingInputs in, std::uint8_t* pages_read) {
  const int x = blockIdx.x * kBlockX + threadIdx.x, y = blockIdx.y * kBlockY + threadIdx.y;
  if (x >= in.params.camera.width || y >= in.params.camera.height) return;
  // Every thread that marks a page writes the same value: the races are benign.
  const PageReadRecorder rec{&in, pages_read};
  sample_pixel_with(in, x, y, rec);
}

// Marks the texels the bilinear taps of each sample read: full resolution where the four
// taps' pages are available (as TexelReader decides), else the fallback's four taps.
struct TexelTouchRecorder {
  const RaySamplingInputs* in;
  const std::uint64_t* camera_texel_offset;  // first full-resolution texel id of camera k
  unsigned int* full_bits;
  unsigned int* fallback_bits;

  __device__ static void mark(unsigned int* bits, std::uint64_t id) {
    atomicOr(bits + (id >> 5), 1u << (id & 31u));
  }
  __device__ bool read(std::uint32_t k, const SampleCamera& cam, float ix, float iy,
                       glm::vec4& colour) const {
    colour = glm::vec4(0.f);
    const PageTaps pt = page_taps(cam, ix, iy, PageDivider(in->grid.page_size));
    const PageTableView& tab = in->table;
    const bool missing =
        tab.entry(pt.page[0]) == kNotResident || tab.entry(pt.page[1]) == kNotResident ||
        tab.entry(pt.page[2]) == kNotResident || tab.entry(pt.page[3]) == kNotResident;
    if (!missing) {
      const BilinearTaps t = bilinear_taps(ix, iy, cam.width, cam.height);
      const std::uint64_t base = camera_texel_offset[k];
      mark(full_bits, base + std::uint64_t(t.y0) * cam.width + t.x0);
      mark(full_bits, base + std::uint64_t(t.y0) * cam.width + t.x1);
      mark(full_bits, base + std::uint64_t(t.y1) * cam.width + t.x0);
      mark(full_bits, base + std::uint64_t(t.y1) * cam.width + t.x1);
      return false;
    }
    const FallbackView& fb = in->fallback;
    if (!fb.available()) return true;
    const FallbackImageInfo& im = fb.images[k];
    const float s = 1.f / float(fb.factor);
    const BilinearTaps f = bilinear_taps(ix * s, iy * s, im.width, im.height);
    const std::uint64_t base = im.offset / 4u;
    mark(fallback_bits, base + std::uint64_t(f.y0) * im.width + f.x0);
    mark(fallback_bits, base + std::uint64_t(f.y0) * im.width + f.x1);
    mark(fallback_bits, base + std::uint64_t(f.y1) * im.width + f.x0);
    mark(fallback_bits, base + std::uint64_t(f.y1) * im.width + f.x1);
    return true;
  }
};

__global__ void __launch_bounds__(kThreads)
    texels_touched_kernel(const __grid_constant__ RaySamplingInputs in,
                          const std::uint64_t* camera_texel_offset, unsigned int* full_bits,
                          unsigned int* fallback_bits) {
  const int x = blockIdx.x * kBlockX + threadIdx.x, y = blockIdx.y * kBlockY + threadIdx.y;
  if (x >= in.params.camera.width || y >= in.params.camera.height) return;
  const TexelTouchRecorder rec{&in, camera_texel_offset, full_bits, fallback_bits};
  sample_pixel_with(in, x, y, rec);
}

__global__ void popcount_kernel(const unsigned int* bits, std::size_t n, unsigned long long* out) {
  unsigned long long c = 0;
  for (std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x; i < n;
       i += std::size_t(gridDim.x) * blockDim.x)
    c += __popc(bits[i]);
  for (int o = 16; o > 0; o >>= 1) c += __shfl_down_sync(0xffffffffu, c, o);
  if ((threadIdx.x & 31) == 0 && c) atomicAdd(out, c);
}

// ---------------------------------------------------------------------------------------
// Per-frame preparation on the device: the SampleCamera records of every camera and,
// optionally, the tile candidate lists of build_tile_candidates (T = 16: blocks of 4 x 4
// tiles), computed with the same LFC_HOST_DEVICE double arithmetic (this file is compiled
// without FMA contraction, so every region, distance and reach is the host's). The k-d
// tree's queries become brute force with its predicates (cuda/lightfield/tile_candidates.cuh, shared
// with the page tester): one thread block per block of tiles queries the block's list
// with all its warps, then one warp per tile filters it (detail::warp_filter).

constexpr std::uint32_t kListTileSize = 16;
constexpr std::uint32_t kGroup = 4;  // tile_group_size(16)
static_assert(kGroup * kListTileSize == 64, "blocks of 64 x 64 pixels");

struct FramePrep {
  PinholeCamera cam;
  SurfaceU surface;
  float focal_depth;
  double r;  // aperture radius, as build_tile_candidates reads it
  std::uint32_t cameras;  // candidates (the tile lists' stride)
  std::uint32_t images;   // records: cameras x depth slabs
  std::uint32_t tiles_x, tiles_y, groups_x;
};

using detail::lanes_below;
using detail::warp_min;
using page_tree::distance2;

__global__ void __launch_bounds__(256)
    frame_prep_kernel(const __grid_constant__ FramePrep fp, const LFCamera* cams,
                      const CameraPages* pages, const glm::dvec3* points, SampleCamera* records,
                      std::uint32_t* lists, std::uint32_t* counts, std::uint32_t* block_lists,
                      int build_lists) {
  const int tid = threadIdx.x, lane = tid & 31, warp = tid >> 5;
  const std::uint32_t N = fp.cameras;
  for (std::uint32_t k = blockIdx.x * 256u + tid; k < fp.images; k += gridDim.x * 256u)
    records[k] = make_sample_camera(cams[k], pages[k], fp.cam, fp.focal_depth);
  if (!build_lists) return;

  __shared__ double s_regions_raw[(kGroup * kGroup + 1) * (sizeof(TileRegion) / 8 + 1)];
  __shared__ double s_min[8];
  __shared__ std::uint32_t s_warp_count[8];
  __shared__ std::uint32_t s_count;
  TileRegion* regions = reinterpret_cast<TileRegion*>(s_regions_raw);
  const std::uint32_t T = kListTileSize;
  const std::uint32_t gx = blockIdx.x % fp.groups_x, gy = blockIdx.x / fp.groups_x;
  const std::uint32_t bx = gx * kGroup, by = gy * kGroup;
  const std::uint32_t ex = min(fp.tiles_x, bx + kGroup), ey = min(fp.tiles_y, by + kGroup);
  const std::uint32_t ntx = ex - bx, nt = ntx * (ey - by);
  const int W = fp.cam.width, H = fp.cam.height;
  if (std::uint32_t(tid) < nt) {
    const int x0 = int((bx + tid % ntx) * T), y0 = int((by + tid / ntx) * T);
    regions[tid] = tile_region(fp.surface,
                               tile_rays(fp.cam, x0, y0, min(W, x0 + int(T)), min(H, y0 + int(T))));
  }
  if (tid == 32)
    regions[kGroup * kGroup] = tile_region(
        fp.surface,
        tile_rays(fp.cam, int(bx * T), int(by * T), min(W, int(ex * T)), min(H, int(ey * T))));
  __syncthreads();
  const TileRegion breg = regions[kGroup * kGroup];
  auto tile_index = [&](std::uint32_t j) { return (by + j / ntx) * fp.tiles_x + bx + j % ntx; };
  if (!breg.rays) {
    if (std::uint32_t(tid) < nt) counts[tile_index(tid)] = 0;
    return;
  }
  // The block's list (query(): all cameras when unbounded, else nearest + within).
  std::uint32_t* blist = block_lists + std::size_t(blockIdx.x) * N;
  const bool all = !breg.bounded;
  std::uint32_t bn = N;
  if (!all) {
    double m2 = 1.0 / 0.0;
    for (std::uint32_t k = tid; k < N; k += 256u) m2 = fmin(m2, distance2(points[k], breg.q));
    m2 = warp_min(m2);
    if (lane == 0) s_min[warp] = m2;
    if (tid == 0) s_count = 0;
    __syncthreads();
    m2 = s_min[0];
    for (int i = 1; i < 8; ++i) m2 = fmin(m2, s_min[i]);
    const double r2 = detail::query_reach2(fp.r, breg, m2);
    for (std::uint32_t base = 0; base < N; base += 256u) {
      const std::uint32_t k = base + tid;
      const bool in = r2 > 0.0 && k < N && distance2(points[k], breg.q) < r2;
      const unsigned ballot = __ballot_sync(0xffffffffu, in);
      if (lane == 0) s_warp_count[warp] = __popc(ballot);
      __syncthreads();
      std::uint32_t before = s_count;
      for (int i = 0; i < warp; ++i) before += s_warp_count[i];
      if (in) blist[before + __popc(ballot & lanes_below(lane))] = k;
      __syncthreads();
      if (tid == 0)
        for (int i = 0; i < 8; ++i) s_count += s_warp_count[i];
      __syncthreads();
    }
    bn = s_count;
  }
  // Each tile: a warp filters the block's list.
  for (std::uint32_t j = warp; j < nt; j += 8) {
    const TileRegion reg = regions[j];
    const std::uint32_t t = tile_index(j);
    std::uint32_t* out = lists + std::size_t(t) * N;
    const std::uint32_t cnt =
        reg.rays ? detail::warp_filter(points, all ? nullptr : blist, bn, fp.r, reg, out, lane) : 0u;
    if (lane == 0) counts[t] = cnt;
  }
}

dim3 grid_for(int w, int h) {
  return dim3((w + kBlockX - 1) / kBlockX, (h + kBlockY - 1) / kBlockY);
}

}  // namespace

// ---------------------------------------------------------------------------------------

DeviceLightField::DeviceLightField(const LightField& lf, const FallbackLightField* fallback)
    : lf_(&lf) {
  // With depth slabs the records are per image (camera_count() x slabs); the candidates,
  // and so the camera centres, are per camera.
  Stream s;
  d_cameras_.resize(lf.image_count(), "light-field cameras");
  d_cameras_.upload(lf.cameras().data(), lf.image_count(), s);
  d_pages_.resize(lf.layout().camera_count(), "light-field page grid");
  d_pages_.upload(lf.layout().cameras().data(), lf.layout().camera_count(), s);
  std::vector<glm::dvec3> points(lf.camera_count());
  for (std::uint32_t k = 0; k < lf.camera_count(); ++k) points[k] = lf.index().point(k);
  d_points_.resize(points.size(), "camera centres (double)");
  d_points_.upload(points.data(), points.size(), s);
  if (fallback && fallback->bytes() > 0) {
    if (fallback->camera_count() != lf.image_count() || fallback->factor() != lf.fallback_factor())
      throw Error("device light field: the fallback light field has " +
                  std::to_string(fallback->camera_count()) + " images at factor " +
                  std::to_string(fallback->factor()) + ", the light field " +
                  std::to_string(lf.image_count()) + " at " +
                  std::to_string(lf.fallback_factor()));
    d_fallback_texels_.resize(fallback->bytes(), "fallback light field");
    d_fallback_texels_.upload(fallback->data().data(), fallback->bytes(), s);
    std::vector<FallbackImageInfo> info(fallback->camera_count());
    for (std::uint32_t k = 0; k < fallback->camera_count(); ++k) info[k] = fallback->info(k);
    d_fallback_images_.resize(info.size(), "fallback image table");
    d_fallback_images_.upload(info.data(), info.size(), s);
    fallback_factor_ = fallback->factor();
  }
  if (fallback && !fallback->depth().empty()) {
    const DepthField& depth = fallback->depth();
    if (depth.camera_count() != lf.image_count())
      throw Error("device light field: the depth layers have " +
                  std::to_string(depth.camera_count()) + " images, the light field " +
                  std::to_string(lf.image_count()));
    d_depth_texels_.resize(std::max<std::size_t>(1, depth.texels().size()), "depth layers");
    d_depth_texels_.upload(depth.texels().data(), depth.texels().size(), s);
    std::vector<DepthImageInfo> info(depth.camera_count());
    for (std::uint32_t k = 0; k < depth.camera_count(); ++k) info[k] = depth.image(k);
    d_depth_images_.resize(info.size(), "depth layer table");
    d_depth_images_.upload(info.data(), info.size(), s);
    depth_factor_ = depth.factor();
    depth_planes_ = depth.planes();
  }
  s.synchronize();
}

void DeviceLightField::update_fallback_image(const FallbackLightField& fallback, std::uint32_t k,
                                             cudaStream_t stream) {
  if (!has_fallback() || fallback.bytes() != d_fallback_texels_.bytes() ||
      k >= fallback.camera_count())
    throw Error("device light field: fallback image " + std::to_string(k) +
                " does not belong to this light field's fallback");
  const FallbackImageInfo& im = fallback.info(k);
  d_fallback_texels_.upload(fallback.image(k), std::size_t(im.width) * im.height * 4u, stream,
                            im.offset);
}

void DeviceLightField::update_depth_image(const DepthField& depth, std::uint32_t k,
                                          cudaStream_t stream) {
  if (!has_depth()) return;
  if (depth.camera_count() != lf_->image_count() || depth.factor() != depth_factor_ ||
      depth.planes() != depth_planes_ ||
      depth.texels().size() > d_depth_texels_.size())
    throw Error("device light field: depth layer " + std::to_string(k) +
                " does not belong to this light field's depth layers");
  const DepthImageInfo& im = depth.image(k);
  if (im.width != 0u)
    d_depth_texels_.upload(depth.texels().data() + im.offset,
                           depth.image_codes(k), stream, im.offset);
  d_depth_images_.upload(&depth.image(k), 1, stream, k);
}

RaySamplingInputs DeviceLightField::inputs(const RenderParams& params, const PageTableView& d_table,
                                           const TileCandidatesView& d_tiles) const {
  RaySamplingInputs in;
  in.surface = lf_->surface();
  in.cameras = {d_cameras_.data(), lf_->image_count()};
  in.grid = {d_pages_.data(), lf_->layout().camera_count(), lf_->layout().page_size(),
             lf_->layout().page_count()};
  in.table = d_table;
  if (has_fallback()) {
    in.fallback.texels = d_fallback_texels_.data();
    in.fallback.images = d_fallback_images_.data();
    in.fallback.factor = fallback_factor_;
  }
  if (has_depth()) {
    in.fallback.depth.texels = d_depth_texels_.data();
    in.fallback.depth.images = d_depth_images_.data();
    in.fallback.depth.factor = depth_factor_;
    in.fallback.depth.inv_factor = 1.f / float(depth_factor_);
    in.fallback.depth.planes = depth_planes_;
  }
  in.tiles = d_tiles;
  in.params = params;
  in.slabs = lf_->slab_count();
  return in;
}

// ---------------------------------------------------------------------------------------

LightFieldRenderer::LightFieldRenderer(const DeviceLightField& dlf, int width, int height)
    : dlf_(dlf) {
  if (width <= 0 || height <= 0)
    throw Error("light-field renderer: viewport " + std::to_string(width) + "x" +
                std::to_string(height));
  const std::size_t n = std::size_t(width) * std::size_t(height);
  frame_.width = width;
  frame_.height = height;
  frame_.colour.resize(4 * n, "light-field colour");
  frame_.missing.resize(n, "light-field missing contribution");
  frame_.lod.resize(n, "light-field LOD");
  frame_.spread.resize(n, "light-field sample spread");
  const dim3 g = grid_for(width, height);
  d_block_sums_.resize(2 * std::size_t(g.x) * g.y, "light-field block sums");
  const std::size_t N = dlf.light_field().camera_count();
  d_records_.resize(dlf.light_field().image_count(), "per-frame camera records");
  const std::uint32_t tx = (std::uint32_t(width) + kListTileSize - 1) / kListTileSize;
  const std::uint32_t ty = (std::uint32_t(height) + kListTileSize - 1) / kListTileSize;
  const std::uint32_t groups = ((tx + kGroup - 1) / kGroup) * ((ty + kGroup - 1) / kGroup);
  d_lists_.resize(std::size_t(tx) * ty * N, "device tile candidate lists");
  d_counts_.resize(std::size_t(tx) * ty, "device tile candidate counts");
  d_block_lists_.resize(std::size_t(groups) * N, "device block candidate lists");
  d_sums_.resize(2, "light-field frame sums");
  h_sums_ = PinnedBuffer<double>(2, "light-field frame sums");
  d_uncertain_.resize(1, "light-field uncertain pixels");
  h_uncertain_ = PinnedBuffer<unsigned long long>(1, "light-field uncertain pixels");
}

void LightFieldRenderer::upload_tiles(const TileCandidates& tiles, cudaStream_t stream) {
  const int w = frame_.width, h = frame_.height;
  LFC_CHECK_MSG(tiles.tile_size >= 1 &&
                    tiles.tiles_x == (std::uint32_t(w) + tiles.tile_size - 1) / tiles.tile_size &&
                    tiles.tiles_y == (std::uint32_t(h) + tiles.tile_size - 1) / tiles.tile_size &&
                    tiles.offsets.size() == std::size_t(tiles.tiles_x) * tiles.tiles_y + 1 &&
                    tiles.offsets.back() == tiles.cameras.size(),
                "tile candidate lists do not match the " << w << " x " << h << " viewport");
  const std::size_t n_off = tiles.offsets.size(), n_cam = tiles.cameras.size();
  const std::size_t total = n_off + n_cam;
  // The pinned buffer may still be read by the previous frame's copy.
  if (tiles_in_flight_) tiles_copied_.synchronize();
  if (h_tiles_.size() < total)
    h_tiles_ = PinnedBuffer<std::uint32_t>(total + total / 2, "tile lists");
  std::memcpy(h_tiles_.data(), tiles.offsets.data(), n_off * 4);
  std::memcpy(h_tiles_.data() + n_off, tiles.cameras.data(), n_cam * 4);
  if (d_offsets_.size() < n_off) d_offsets_.resize(n_off, "tile offsets");
  if (d_cameras_.size() < std::max<std::size_t>(1, n_cam))
    d_cameras_.resize(std::max<std::size_t>(1, n_cam + n_cam / 2), "tile candidates");
  d_offsets_.upload(h_tiles_.data(), n_off, stream);
  d_cameras_.upload(h_tiles_.data() + n_off, n_cam, stream);
  tiles_copied_.record(stream);
  tiles_in_flight_ = true;
  d_tiles_ = {d_offsets_.data(), d_cameras_.data(), tiles.tiles_x, tiles.tiles_y, tiles.tile_size};
  tile_bytes_ = total * 4;
}

RaySamplingInputs LightFieldRenderer::last_inputs(const RenderParams& params,
                                                  const PageTableView& d_table) const {
  LFC_CHECK_MSG(params.camera.width == frame_.width && params.camera.height == frame_.height,
                "render parameters for " << params.camera.width << "x" << params.camera.height
                                         << ", renderer for " << frame_.width << "x"
                                         << frame_.height);
  LFC_CHECK_MSG(d_table.slot_of_page != nullptr, "no page table");
  LFC_CHECK_MSG(d_table.page_size == dlf_.light_field().page_size(),
                "page table has page size " << d_table.page_size << ", light field "
                                            << dlf_.light_field().page_size());
  return dlf_.inputs(params, d_table, d_tiles_);
}

void LightFieldRenderer::prepare(const RenderParams& params, bool build_lists,
                                 cudaStream_t stream) {
  LFC_CHECK_MSG(params.camera.width == frame_.width && params.camera.height == frame_.height,
                "render parameters for " << params.camera.width << "x" << params.camera.height
                                         << ", renderer for " << frame_.width << "x"
                                         << frame_.height);
  const LightField& lf = dlf_.light_field();
  FramePrep fp;
  fp.cam = params.camera;
  fp.surface = lf.surface();
  fp.focal_depth = params.focal_depth;
  fp.r = double(params.aperture_radius);
  fp.cameras = lf.camera_count();
  fp.images = lf.image_count();
  fp.tiles_x = (std::uint32_t(frame_.width) + kListTileSize - 1) / kListTileSize;
  fp.tiles_y = (std::uint32_t(frame_.height) + kListTileSize - 1) / kListTileSize;
  fp.groups_x = (fp.tiles_x + kGroup - 1) / kGroup;
  const std::uint32_t groups = fp.groups_x * ((fp.tiles_y + kGroup - 1) / kGroup);
  const std::uint32_t blocks = build_lists ? groups : (fp.images + 255) / 256;
  frame_prep_kernel<<<blocks, 256, 0, stream>>>(
      fp, dlf_.cameras(), dlf_.pages(), dlf_.points(), d_records_.data(), d_lists_.data(),
      d_counts_.data(), d_block_lists_.data(), build_lists ? 1 : 0);
  LFC_CUDA_CHECK_LAUNCH();
  if (build_lists) {
    d_tiles_ = TileCandidatesView{};
    d_tiles_.cameras = d_lists_.data();
    d_tiles_.counts = d_counts_.data();
    d_tiles_.stride = fp.cameras;
    d_tiles_.tiles_x = fp.tiles_x;
    d_tiles_.tiles_y = fp.tiles_y;
    d_tiles_.tile_size = kListTileSize;
    tile_bytes_ = 0;  // nothing crosses the bus
  }
  d_tiles_.sample_cameras = d_records_.data();
}

void LightFieldRenderer::launch(const RenderParams& params, const PageTableView& d_table,
                                cudaStream_t stream) {
  const RaySamplingInputs in = last_inputs(params, d_table);
  const dim3 g = grid_for(frame_.width, frame_.height);
  LFC_CUDA_CHECK(cudaMemsetAsync(d_uncertain_.data(), 0, sizeof(unsigned long long), stream));
  detail::launch_render(in, frame_.colour.data(), frame_.missing.data(), frame_.lod.data(),
                        frame_.spread.data(), d_uncertain_.data(), d_block_sums_.data(), stream);
  frame_sums_kernel<<<1, 256, 0, stream>>>(d_block_sums_.data(), int(g.x * g.y), d_sums_.data());
  LFC_CUDA_CHECK_LAUNCH();
  d_sums_.download(h_sums_.data(), 2, stream);
  d_uncertain_.download(h_uncertain_.data(), 1, stream);
  done_.record(stream);
  rendered_ = true;
}

void LightFieldRenderer::render(const RenderParams& params, const TileCandidates& tiles,
                                const PageTableView& d_table, cudaStream_t stream) {
  upload_tiles(tiles, stream);
  prepare(params, false, stream);
  launch(params, d_table, stream);
}

void LightFieldRenderer::render(const RenderParams& params, const PageTableView& d_table,
                                cudaStream_t stream) {
  prepare(params, true, stream);
  launch(params, d_table, stream);
}

void LightFieldRenderer::device_tile_lists(const RenderParams& params, TileCandidates& out,
                                           cudaStream_t stream) {
  LFC_CHECK_MSG(params.camera.width == frame_.width && params.camera.height == frame_.height,
                "render parameters for " << params.camera.width << "x" << params.camera.height
                                         << ", renderer for " << frame_.width << "x"
                                         << frame_.height);
  prepare(params, true, stream);
  const std::size_t tiles = std::size_t(d_tiles_.tiles_x) * d_tiles_.tiles_y;
  const std::size_t N = d_tiles_.stride;
  std::vector<std::uint32_t> counts(tiles), lists(tiles * N);
  d_counts_.download(counts.data(), tiles, stream);
  d_lists_.download(lists.data(), tiles * N, stream);
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream));
  out = TileCandidates{};
  out.tile_size = d_tiles_.tile_size;
  out.tiles_x = d_tiles_.tiles_x;
  out.tiles_y = d_tiles_.tiles_y;
  out.offsets.assign(tiles + 1, 0);
  for (std::size_t t = 0; t < tiles; ++t) {
    LFC_CHECK_MSG(counts[t] <= N, "device tile list " << t << " has " << counts[t] << " entries");
    out.cameras.insert(out.cameras.end(), lists.begin() + std::ptrdiff_t(t * N),
                       lists.begin() + std::ptrdiff_t(t * N + counts[t]));
    out.offsets[t + 1] = std::uint32_t(out.cameras.size());
  }
}

void LightFieldRenderer::build_device_lists(const RenderParams& params, cudaStream_t stream) {
  prepare(params, true, stream);
}

void LightFieldRenderer::poison(cudaStream_t stream) {
  frame_.colour.fill_bytes(0xcd, stream);
  frame_.missing.fill_bytes(0xff, stream);  // NaN
  frame_.lod.fill_bytes(0xff, stream);
  frame_.spread.fill_bytes(0xff, stream);
}

void LightFieldRenderer::frame_sums(double& weight_required, double& weight_missing,
                                    std::uint64_t& uncertain) {
  LFC_CHECK_MSG(rendered_, "light-field renderer: no frame rendered yet");
  done_.synchronize();
  weight_required = h_sums_[0];
  weight_missing = h_sums_[1];
  uncertain = h_uncertain_[0];
}

void LightFieldRenderer::download(LightFieldFrame& out, cudaStream_t stream) {
  const int w = frame_.width, h = frame_.height;
  out.colour = ImageRGBA8(w, h);
  out.missing = ImageF(w, h);
  out.lod = ImageGray8(w, h);
  out.spread = ImageGray8(w, h);
  out.colour_float = ImageRGBAF();
  frame_.colour.download(out.colour.pixels.data(), out.colour.pixels.size(), stream);
  frame_.missing.download(out.missing.pixels.data(), out.missing.pixels.size(), stream);
  frame_.lod.download(out.lod.pixels.data(), out.lod.pixels.size(), stream);
  frame_.spread.download(out.spread.pixels.data(), out.spread.pixels.size(), stream);
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream));
  frame_sums(out.weight_required, out.weight_missing, out.uncertain_pixels);
}

void LightFieldRenderer::pages_read(const RenderParams& params, const TileCandidates& tiles,
                                    std::vector<PageIndex>& out, cudaStream_t stream) {
  upload_tiles(tiles, stream);
  prepare(params, false, stream);
  // Residency does not change which pages are queried: any table will do.
  PageTableView none;
  none.slot_of_page = reinterpret_cast<const std::int32_t*>(1);  // never dereferenced
  none.page_size = dlf_.light_field().page_size();
  const RaySamplingInputs in = last_inputs(params, none);
  const PageIndex n = dlf_.light_field().layout().page_count();
  DeviceBuffer<std::uint8_t> d_read(n, "pages read");
  d_read.fill_bytes(0, stream);
  pages_read_kernel<<<grid_for(frame_.width, frame_.height), dim3(kBlockX, kBlockY), 0, stream>>>(
      in, d_read.data());
  LFC_CUDA_CHECK_LAUNCH();
  std::vector<std::uint8_t> read(n);
  d_read.download(read.data(), n, stream);
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream));
  out.clear();
  for (PageIndex p = 0; p < n; ++p)
    if (read[p]) out.push_back(p);
}

void LightFieldRenderer::texels_touched(const RenderParams& params, const TileCandidates& tiles,
                                        const PageTableView& d_table, std::uint64_t& full_texels,
                                        std::uint64_t& fallback_texels, cudaStream_t stream) {
  upload_tiles(tiles, stream);
  prepare(params, false, stream);
  const RaySamplingInputs in = last_inputs(params, d_table);
  const LightField& lf = dlf_.light_field();
  std::vector<std::uint64_t> offsets(lf.image_count());
  std::uint64_t total = 0;
  for (std::uint32_t k = 0; k < lf.image_count(); ++k) {
    offsets[k] = total;
    total += std::uint64_t(lf.camera(k).width) * lf.camera(k).height;
  }
  const std::uint64_t fb_total = std::max<std::uint64_t>(1, dlf_.fallback_bytes() / 4);
  DeviceBuffer<std::uint64_t> d_offsets(offsets.size(), "texel offsets");
  d_offsets.upload(offsets.data(), offsets.size(), stream);
  DeviceBuffer<unsigned int> full_bits((total + 31) / 32, "touched texels");
  DeviceBuffer<unsigned int> fb_bits((fb_total + 31) / 32, "touched fallback texels");
  full_bits.fill_bytes(0, stream);
  fb_bits.fill_bytes(0, stream);
  texels_touched_kernel<<<grid_for(frame_.width, frame_.height), dim3(kBlockX, kBlockY), 0,
                          stream>>>(in, d_offsets.data(), full_bits.data(), fb_bits.data());
  LFC_CUDA_CHECK_LAUNCH();
  DeviceBuffer<unsigned long long> counts(2, "touched counts");
  counts.fill_bytes(0, stream);
  popcount_kernel<<<256, 256, 0, stream>>>(full_bits.data(), full_bits.size(), counts.data());
  LFC_CUDA_CHECK_LAUNCH();
  popcount_kernel<<<256, 256, 0, stream>>>(fb_bits.data(), fb_bits.size(), counts.data() + 1);
  LFC_CUDA_CHECK_LAUNCH();
  unsigned long long h[2];
  counts.download(h, 2, stream);
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream));
  full_texels = h[0];
  fallback_texels = h[1];
}

void render_light_field(const DeviceLightField& dlf, const RenderParams& params,
                        const TileCandidates& tiles, const PageTableView& h_table,
                        std::uint64_t slot_count, LightFieldFrame& out) {
  const LightField& lf = dlf.light_field();
  LFC_CHECK_MSG(h_table.slot_of_page != nullptr, "no page table");
  LFC_CHECK_MSG(h_table.page_size == lf.page_size(), "page table has page size "
                                                         << h_table.page_size << ", light field "
                                                         << lf.page_size());
  Stream s;
  const std::uint64_t page_bytes = std::uint64_t(lf.page_size()) * lf.page_size() * 4;
  DeviceBuffer<std::int32_t> d_table(lf.layout().page_count(), "index table");
  d_table.upload(h_table.slot_of_page, d_table.size(), s);
  DeviceBuffer<std::uint8_t> d_slots(std::max<std::uint64_t>(1, slot_count * page_bytes), "slots");
  if (slot_count) d_slots.upload(h_table.slot_texels, slot_count * page_bytes, s);
  PageTableView dv{d_table.data(), d_slots.data(), lf.page_size()};
  LightFieldRenderer r(dlf, params.camera.width, params.camera.height);
  r.poison(s);
  r.render(params, tiles, dv, s);
  r.download(out, s);
}

}  // namespace lfc::cuda
