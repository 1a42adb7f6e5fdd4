#include "cuda/engine/lf_backend.cuh"

#include <algorithm>

#include "cuda/compositor/compositor.cuh"
#include "cuda/device.cuh"
#include "cuda/gpu_memory.cuh"
#include "cuda/cache/page_cache.cuh"
#include "cuda/lightfield/page_testing.cuh"
#include "cuda/lightfield/ray_sampling.cuh"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfc::cuda {

namespace {

class CudaBackend final : public engine::LightFieldBackend {
 public:
  CudaBackend(const LightField& lf, const FallbackLightField& fallback)
      : lf_(lf), fallback_(fallback), dlf_(lf, &fallback) {}

  std::string name() const override { return "cuda"; }
  std::string description() const override {
    std::string s = "CUDA (" + device_summary() + "): device page cache";
    if (cache_) s += " " + cache_->message();
    return s + "; page testing, ray sampling and compositor on the GPU";
  }
  std::uint64_t cache_capacity(std::uint64_t requested_bytes) override {
    // Sized now, after the volume renderer has made its textures (the engine is created
    // once the stack is loaded): a request the card cannot hold shrinks (message()).
    DeviceCacheSettings s;
    s.request_bytes = requested_bytes;
    cache_ = std::make_unique<DevicePageCache>(lf_.layout().page_count(), lf_.page_size(), s);
    return cache_->capacity_bytes();
  }
  void attach(PageCache& cache, const PageSource& source) override { cache_->attach(cache, source); }
  SlotUploader& uploader() override { return *cache_; }
  void cache_step_done() override { cache_->publish(); }
  void page_marked_empty(PageIndex page) override { cache_->mark_empty(&page, 1); }
  void fallback_image_updated(const FallbackLightField& fallback, std::uint32_t camera) override {
    if (dlf_.has_fallback()) dlf_.update_fallback_image(fallback, camera, stream_.get());
    dlf_.update_depth_image(fallback.depth(), camera, stream_.get());
  }
  std::unique_ptr<ViewPageQuery> make_page_query(int width, int height, std::uint32_t tile_size,
                                                 int) override {
    return std::make_unique<DevicePageQuery>(lf_, width, height, tile_size);
  }
  engine::LightFieldSummary render(const ViewParams& view, int width, int height,
                                   const std::vector<PageIndex>& view_pages) override {
    if (!renderer_ || width_ != width || height_ != height) {
      renderer_ = std::make_unique<LightFieldRenderer>(dlf_, width, height);
      width_ = width;
      height_ = height;
    }
    const RenderParams params = make_render_params(view, lf_, width, height);
    cache_->wait_ready(stream_.get());
    renderer_->render(params, cache_->view(), stream_.get());
    cache_->reader_enqueued(stream_.get(), view_pages);
    engine::LightFieldSummary s;
    renderer_->frame_sums(s.weight_required, s.weight_missing, s.uncertain_pixels);
    have_colour_ = false;
    return s;
  }
  void compose(const ImageRGBA8* full_volume, bool full_volume_valid, const ImageRGBA8* preview,
               const SourceLods& lods, const SpreadBlend& blend,
               engine::ComposedFrame& out) override {
    const ImageRGBA8* any = full_volume ? full_volume : preview;
    const int w = any ? any->width : width_, h = any ? any->height : height_;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    CompositorView v;
    v.width = w;
    v.height = h;
    v.lods = lods;
    v.blend = blend;
    const cudaStream_t s = stream_.get();
    auto to_device = [&](const ImageRGBA8* im, DeviceBuffer<std::uint8_t>& d) -> const std::uint8_t* {
      if (!im) return nullptr;
      if (im->width != w || im->height != h) throw Error("cuda compositor: image sizes differ");
      if (d.size() != 4 * n) d.resize(4 * n, "compositor input");
      d.upload(im->pixels.data(), 4 * n, s);
      return d.data();
    };
    v.full_volume = to_device(full_volume, d_full_);
    v.full_volume_valid = full_volume_valid;
    v.preview = to_device(preview, d_preview_);
    if (!full_volume_valid && renderer_ && width_ == w && height_ == h) {
      v.light_field = renderer_->frame().colour.data();
      v.light_field_lod = renderer_->frame().lod.data();
      v.light_field_spread = renderer_->frame().spread.data();
    }
    if (d_colour_.size() != 4 * n) {
      d_colour_.resize(4 * n, "composed frame");
      d_sources_.resize(n, "source map");
      h_colour_ = PinnedBuffer<std::uint8_t>(4 * n, "composed frame (host)");
      h_sources_ = PinnedBuffer<std::uint8_t>(n, "source map (host)");
    }
    if (d_counts_.empty()) {
      d_counts_.resize(kCompositorSourceCount, "source counts");
      h_counts_ = PinnedBuffer<unsigned long long>(kCompositorSourceCount, "source counts (host)");
    }
    composite(v, d_colour_.data(), d_sources_.data(), nullptr, d_counts_.data(), s);
    d_colour_.download(h_colour_.data(), 4 * n, s);
    d_sources_.download(h_sources_.data(), n, s);
    d_counts_.download(h_counts_.data(), kCompositorSourceCount, s);
    stream_.synchronize();
    out.colour = ImageRGBA8(w, h);
    out.sources = ImageGray8(w, h);
    std::copy(h_colour_.data(), h_colour_.data() + 4 * n, out.colour.pixels.begin());
    std::copy(h_sources_.data(), h_sources_.data() + n, out.sources.pixels.begin());
    for (int i = 0; i < kCompositorSourceCount; ++i) out.counts.pixels[i] = h_counts_.data()[i];
  }
  const ImageRGBA8& light_field_colour() override {
    if (!have_colour_ && renderer_) {
      LightFieldFrame f;
      renderer_->download(f, stream_.get());
      colour_ = std::move(f.colour);
      have_colour_ = true;
    }
    return colour_;
  }

 private:
  const LightField& lf_;
  const FallbackLightField& fallback_;
  Stream stream_;
  DeviceLightField dlf_;
  std::unique_ptr<DevicePageCache> cache_;
  std::unique_ptr<LightFieldRenderer> renderer_;
  int width_ = 0, height_ = 0;
  DeviceBuffer<std::uint8_t> d_full_, d_preview_, d_colour_, d_sources_;
  DeviceBuffer<unsigned long long> d_counts_;
  PinnedBuffer<std::uint8_t> h_colour_, h_sources_;
  PinnedBuffer<unsigned long long> h_counts_;
  ImageRGBA8 colour_;
  bool have_colour_ = false;
};

}  // namespace

std::unique_ptr<engine::LightFieldBackend> make_engine_backend(const LightField& lf,
                                                               const FallbackLightField& fallback,
                                                               std::uint32_t, std::string& why_not) {
  if (device_count() == 0) {
    why_not = "no usable CUDA device";
    return nullptr;
  }
  return std::make_unique<CudaBackend>(lf, fallback);
}

}  // namespace lfc::cuda
