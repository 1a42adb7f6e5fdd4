// The CPU light-field backend: slots in host memory (CpuSlotPool), ray sampling by
// render_view_cpu over the committed cache table and the fallback light field, frames
// composed by composite_cpu. The reference the CUDA backend is tested against.
#include <thread>

#include "vtklfc/core/lightfield/light_field_page_query.h"
#include "vtklfc/core/lightfield/ray_sampling_cpu.h"
#include "vtklfc/engine/lf_backend.h"

namespace lfc::engine {

namespace {

class CpuBackend final : public LightFieldBackend {
 public:
  CpuBackend(const LightField& lf, const FallbackLightField& fallback, int threads,
             std::uint32_t tile_size)
      : lf_(lf), fallback_(fallback), tile_size_(tile_size) {
    options_.threads = threads;
  }
  std::string name() const override { return "cpu"; }
  std::string description() const override {
    const unsigned t =
        options_.threads > 0 ? unsigned(options_.threads) : std::thread::hardware_concurrency();
    return "CPU: slots in host memory, ray sampling and compositor on " + std::to_string(t) +
           " threads";
  }
  std::uint64_t cache_capacity(std::uint64_t requested_bytes) override { return requested_bytes; }
  void attach(PageCache& cache, const PageSource& source) override {
    pool_ = std::make_unique<CpuSlotPool>(cache, source);
  }
  SlotUploader& uploader() override { return *pool_; }
  std::unique_ptr<ViewPageQuery> make_page_query(int width, int height, std::uint32_t tile_size,
                                                 int threads) override {
    return std::make_unique<LightFieldPageQuery>(lf_, width, height, tile_size, threads);
  }
  LightFieldSummary render(const ViewParams& view, int width, int height,
                           const std::vector<PageIndex>&) override {
    render_view_cpu(lf_, view, width, height, pool_->view(), fallback_.view(), frame_, tile_size_,
                    options_);
    LightFieldSummary s;
    s.weight_required = frame_.weight_required;
    s.weight_missing = frame_.weight_missing;
    s.uncertain_pixels = frame_.uncertain_pixels;
    return s;
  }
  void compose(const ImageRGBA8* full_volume, bool full_volume_valid, const ImageRGBA8* preview,
               const SourceLods& lods, const SpreadBlend& blend, ComposedFrame& out) override {
    CompositorFrame f;
    f.full_volume = full_volume;
    f.full_volume_valid = full_volume_valid;
    // The resting frame covers every pixel: the last light-field frame is of another view.
    const bool lf = !full_volume_valid && !frame_.colour.pixels.empty();
    f.light_field = lf ? &frame_.colour : nullptr;
    f.light_field_lod = lf ? &frame_.lod : nullptr;
    f.light_field_spread = lf ? &frame_.spread : nullptr;
    f.preview = preview;
    f.lods = lods;
    f.blend = blend;
    int w = 0, h = 0;
    for (const ImageRGBA8* im : {full_volume, f.light_field, preview})
      if (im) w = im->width, h = im->height;
    check_compositor_frame(f, w, h);
    out.counts = composite_cpu(f, w, h, out.colour, out.sources);
  }
  const ImageRGBA8& light_field_colour() override { return frame_.colour; }

 private:
  const LightField& lf_;
  const FallbackLightField& fallback_;
  std::uint32_t tile_size_;
  CpuRenderOptions options_;
  std::unique_ptr<CpuSlotPool> pool_;
  LightFieldFrame frame_;
};

}  // namespace

std::unique_ptr<LightFieldBackend> make_cpu_backend(const LightField& lf,
                                                    const FallbackLightField& fallback,
                                                    int threads, std::uint32_t tile_size) {
  return std::make_unique<CpuBackend>(lf, fallback, threads, tile_size);
}

}  // namespace lfc::engine
