// CUDA launcher of light-field ray sampling (mirrors core/lightfield/ray_sampling_cpu.h):
// one thread per pixel runs lfc::PixelRays, the same LFC_HOST_DEVICE body as the CPU
// reference, reading the index table and slot pool of the device page cache (or any
// device PageTableView) and the always-resident fallback light field. It writes the
// premultiplied RGBA8 colour, the per-pixel missing contribution and level of detail, and
// the frame's required / missing weight sums (per-block partial sums added in a fixed
// order, so the sums do not depend on scheduling). The kernel is compiled without FMA
// contraction, so it computes the same floats as the host reference: identical page
// sets and colours. Per frame the device computes the SampleCamera records and, unless
// host-built lists are given, the tile candidate lists themselves (the same arithmetic
// as build_tile_candidates, so the same lists).
#pragma once

#include <cstdint>
#include <vector>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/lightfield/light_field.h"
#include "vtklfc/core/lightfield/page_store.h"
#include "vtklfc/core/lightfield/ray_sampling.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/core/lightfield/tile_candidates.h"

namespace lfc::cuda {

/// The parts of a light field that stay on the device: cameras, page grid and the complete
/// fallback light field. Built once per light field.
class DeviceLightField {
 public:
  /// `fallback` may be null: ray sampling then has no fallback (missing samples are
  /// transparent, LOD none). Synchronous (start-up).
  DeviceLightField(const LightField& lf, const FallbackLightField* fallback);

  const LightField& light_field() const { return *lf_; }
  /// RaySamplingInputs with device pointers for everything but the table and tiles.
  RaySamplingInputs inputs(const RenderParams& params, const PageTableView& d_table,
                           const TileCandidatesView& d_tiles) const;
  std::uint64_t fallback_bytes() const { return d_fallback_texels_.bytes(); }
  /// Copies camera k's image of `fallback` (the light field's, as given at construction) to
  /// the device, on `stream`: the engine renders the fallback progressively.
  void update_fallback_image(const FallbackLightField& fallback, std::uint32_t k,
                             cudaStream_t stream);
  /// Copies camera k's depth layer of `depth` (the fallback's, as given at construction)
  /// and its record to the device, on `stream`; nothing when there are no depth layers.
  void update_depth_image(const DepthField& depth, std::uint32_t k, cudaStream_t stream);
  bool has_fallback() const { return !d_fallback_texels_.empty(); }
  /// The fallback's depth layers are on the device (uploaded whole at construction).
  bool has_depth() const { return !d_depth_images_.empty(); }
  std::uint64_t depth_bytes() const { return d_depth_texels_.bytes() + d_depth_images_.bytes(); }
  const LFCamera* cameras() const { return d_cameras_.data(); }
  const CameraPages* pages() const { return d_pages_.data(); }
  /// Camera centres in double, as the host's CameraIndex holds them.
  const glm::dvec3* points() const { return d_points_.data(); }

 private:
  const LightField* lf_;
  DeviceBuffer<LFCamera> d_cameras_;
  DeviceBuffer<CameraPages> d_pages_;
  DeviceBuffer<glm::dvec3> d_points_;
  DeviceBuffer<std::uint8_t> d_fallback_texels_;
  DeviceBuffer<FallbackImageInfo> d_fallback_images_;
  std::uint32_t fallback_factor_ = 1;
  DeviceBuffer<std::uint16_t> d_depth_texels_;  // the depth layers, when the fallback has them
  DeviceBuffer<DepthImageInfo> d_depth_images_;
  std::uint32_t depth_factor_ = 1;
  std::uint32_t depth_planes_ = 1;
};

/// Device outputs of one frame, width x height.
struct DeviceFrame {
  int width = 0, height = 0;
  DeviceBuffer<std::uint8_t> colour;  ///< RGBA8 premultiplied
  DeviceBuffer<float> missing;        ///< missing weight / required weight per pixel
  DeviceBuffer<std::uint8_t> lod;     ///< PixelLod per pixel
  DeviceBuffer<std::uint8_t> spread;  ///< spread_code(PixelSample::spread) per pixel
};

/// Renders frames of one light field for one viewport size; holds the per-frame device
/// buffers (candidate lists, outputs, block sums) so frames allocate nothing once warm.
class LightFieldRenderer {
 public:
  LightFieldRenderer(const DeviceLightField& dlf, int width, int height);

  /// Enqueues one frame on `stream`: copies the candidate lists through pinned memory
  /// (waiting on the host only if the previous frame's copy has not left it yet), then
  /// ray sampling of every pixel through `d_table` (device memory, e.g.
  /// DevicePageCache::view(); the caller orders `stream` after its uploads).
  void render(const RenderParams& params, const TileCandidates& tiles, const PageTableView& d_table,
              cudaStream_t stream);
  /// The same with the tile candidate lists (T = 16) built on the device: no host work
  /// and no copy per frame. The lists equal build_tile_candidates' (tested).
  void render(const RenderParams& params, const PageTableView& d_table, cudaStream_t stream);
  /// The device-built lists of a view (T = 16), downloaded. Synchronous (for tests).
  void device_tile_lists(const RenderParams& params, TileCandidates& out, cudaStream_t stream);
  /// Enqueues only the per-frame preparation (records and device lists), for benchmarks.
  void build_device_lists(const RenderParams& params, cudaStream_t stream);
  /// Fills the outputs with a poison pattern (colour 0xCD, missing NaN, LOD 255).
  void poison(cudaStream_t stream);

  const DeviceFrame& frame() const { return frame_; }
  /// Waits for the last frame and returns its sums (required, missing weight) and its
  /// uncertain pixels (LightFieldFrame::uncertain_pixels).
  void frame_sums(double& weight_required, double& weight_missing, std::uint64_t& uncertain);
  /// Waits and copies the last frame into `out` (colour, missing, lod, sums).
  void download(LightFieldFrame& out, cudaStream_t stream);

  /// Every page the last render's rays query (ground truth for page testing, as
  /// lfc::pages_read_exact), recorded on the device with the same sampling body.
  /// Synchronous.
  void pages_read(const RenderParams& params, const TileCandidates& tiles,
                  std::vector<PageIndex>& out, cudaStream_t stream);

  /// Distinct full-resolution and fallback texels the frame's bilinear taps touch, for
  /// the memory-traffic floor (each would be read from memory at least once). Synchronous.
  void texels_touched(const RenderParams& params, const TileCandidates& tiles,
                      const PageTableView& d_table, std::uint64_t& full_texels,
                      std::uint64_t& fallback_texels, cudaStream_t stream);

  /// Bytes of candidate lists of the last frame copied host -> device (0 when built on
  /// the device).
  std::uint64_t tile_bytes() const { return tile_bytes_; }

 private:
  void upload_tiles(const TileCandidates& tiles, cudaStream_t stream);
  /// Records of every camera; with build_lists also the device tile lists (then used).
  void prepare(const RenderParams& params, bool build_lists, cudaStream_t stream);
  void launch(const RenderParams& params, const PageTableView& d_table, cudaStream_t stream);
  RaySamplingInputs last_inputs(const RenderParams& params, const PageTableView& d_table) const;

  const DeviceLightField& dlf_;
  DeviceFrame frame_;
  DeviceBuffer<std::uint32_t> d_offsets_, d_cameras_;
  PinnedBuffer<std::uint32_t> h_tiles_;
  Event tiles_copied_;
  bool tiles_in_flight_ = false;
  TileCandidatesView d_tiles_;
  std::uint64_t tile_bytes_ = 0;
  DeviceBuffer<SampleCamera> d_records_;                            // per camera, this frame
  DeviceBuffer<std::uint32_t> d_lists_, d_counts_, d_block_lists_;  // device-built lists
  DeviceBuffer<double> d_block_sums_;                               // 2 per block
  DeviceBuffer<double> d_sums_;                                     // 2
  PinnedBuffer<double> h_sums_;
  DeviceBuffer<unsigned long long> d_uncertain_;  // 1
  PinnedBuffer<unsigned long long> h_uncertain_;
  Event done_;
  bool rendered_ = false;
};

/// Synchronous convenience with the interface of lfc::render_light_field_cpu: uploads the
/// host table and slot texels, renders on the device, downloads into `out`. For tests.
void render_light_field(const DeviceLightField& dlf, const RenderParams& params,
                        const TileCandidates& tiles, const PageTableView& h_table,
                        std::uint64_t slot_count, LightFieldFrame& out);

}  // namespace lfc::cuda
