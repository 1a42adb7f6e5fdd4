// The CUDA backend of `lfcvr bench pipeline` (the command itself is
// cmd_vtk_bench_pipeline.cpp): light-field frames by lfc::cuda::LightFieldRenderer with the
// whole light field resident on the device (every stored page in one slot pool under a
// complete index table, the fallback light field beside it, uploaded once before the
// trace), tile candidate lists built on the device, and SSIM by the fused SSIM kernel on
// the device. Built only when both VTK and CUDA are (the vtkcuda area of app/CMakeLists.txt);
// it registers its factory at start-up.
#include <chrono>
#include <cstring>
#include <memory>
#include <string>

#include "app/cli/bench_pipeline.h"
#include "cuda/device.cuh"
#include "cuda/gpu_memory.cuh"
#include "cuda/ray_sampling.cuh"
#include "cuda/ssim.cuh"
#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfcvr::pipeline {

namespace {

using Clock = std::chrono::steady_clock;

class CudaLfBackend final : public LfBackend {
 public:
  explicit CudaLfBackend(const LfInputs& in)
      : in_(in),
        dlf_(*in.lf, in.fallback),
        d_table_(in.pages->slots().size(), "pipeline: page table"),
        d_slots_(in.pages->slot_data().size(), "pipeline: resident pages"),
        renderer_(dlf_, in.width, in.height),
        d_reference_(std::size_t(in.width) * in.height * 4, "pipeline: reference frame"),
        d_image_(std::size_t(in.width) * in.height * 4, "pipeline: compared frame"),
        h_colour_(std::size_t(in.width) * in.height * 4, "pipeline: frame read-back"),
        start_(true),
        stop_(true) {
    // Every stored page resident: the store's own table (slot s at s * page bytes) is
    // already a complete index table over its slot buffer.
    d_table_.upload(in.pages->slots().data(), in.pages->slots().size(), stream_);
    d_slots_.upload(in.pages->slot_data().data(), in.pages->slot_data().size(), stream_);
    stream_.synchronize();
    table_ = lfc::PageTableView{d_table_.data(), d_slots_.data(), in.lf->page_size()};
    description_ = "CUDA LightFieldRenderer (exact precision, device-built tile lists) on " +
                   lfc::cuda::device_summary() + "; all " +
                   std::to_string(in.pages->stored_count()) + " stored pages resident (" +
                   std::to_string(in.pages->slot_data().size() >> 20) + " MiB) + fallback " +
                   std::to_string(dlf_.fallback_bytes() >> 20) +
                   " MiB; SSIM by the fused CUDA kernel";
  }

  std::string name() const override { return "cuda"; }
  std::string description() const override { return description_; }

  LfFrameTimes render(const lfc::ViewParams& view, lfc::LightFieldFrame& out) override {
    const lfc::RenderParams params = lfc::make_render_params(view, *in_.lf, in_.width, in_.height);
    LfFrameTimes t;
    const auto t0 = Clock::now();
    start_.record(stream_);
    renderer_.render(params, table_, stream_);
    stop_.record(stream_);
    renderer_.frame().colour.download(h_colour_.data(), h_colour_.size(), stream_);
    stream_.synchronize();
    t.host_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    t.device_ms = stop_.elapsed_ms_since(start_);
    out.colour = lfc::ImageRGBA8(in_.width, in_.height);
    std::memcpy(out.colour.pixels.data(), h_colour_.data(), h_colour_.size());
    out.missing = lfc::ImageF();
    out.lod = lfc::ImageGray8();
    renderer_.frame_sums(out.weight_required, out.weight_missing);
    return t;
  }

  void set_reference(const lfc::ImageRGBA8& reference) override {
    check_size(reference);
    d_reference_.upload(reference.pixels.data(), reference.pixels.size(), stream_);
    stream_.synchronize();  // the host image may go away
  }

  lfc::SsimResult ssim_vs_reference(const lfc::ImageRGBA8& image) override {
    check_size(image);
    d_image_.upload(image.pixels.data(), image.pixels.size(), stream_);
    ssim_.run_rgba8(d_image_.data(), d_reference_.data(), in_.width, in_.height, in_.background, {},
                    stream_);
    return ssim_.scores();
  }

  lfc::SsimResult ssim_last_frame(const lfc::LightFieldFrame&) override {
    ssim_.run_rgba8(renderer_.frame().colour.data(), d_reference_.data(), in_.width, in_.height,
                    in_.background, {}, stream_);
    return ssim_.scores();
  }

 private:
  void check_size(const lfc::ImageRGBA8& image) const {
    LFC_CHECK_MSG(image.width == in_.width && image.height == in_.height,
                  "pipeline SSIM: image " << image.width << "x" << image.height << ", frames "
                                          << in_.width << "x" << in_.height);
  }

  LfInputs in_;
  lfc::cuda::Stream stream_;
  lfc::cuda::DeviceLightField dlf_;
  lfc::cuda::DeviceBuffer<std::int32_t> d_table_;
  lfc::cuda::DeviceBuffer<std::uint8_t> d_slots_;
  lfc::PageTableView table_;
  lfc::cuda::LightFieldRenderer renderer_;
  lfc::cuda::DeviceBuffer<std::uint8_t> d_reference_, d_image_;
  lfc::cuda::PinnedBuffer<std::uint8_t> h_colour_;
  lfc::cuda::Event start_, stop_;
  lfc::cuda::SsimKernel ssim_;
  std::string description_;
};

std::unique_ptr<LfBackend> make_cuda_backend(const LfInputs& inputs, std::string& why_not) {
  if (lfc::cuda::device_count() == 0) {
    why_not = "no usable CUDA device";
    return nullptr;
  }
  return std::make_unique<CudaLfBackend>(inputs);
}

const bool registered = (cuda_backend_factory() = &make_cuda_backend, true);

}  // namespace

}  // namespace lfcvr::pipeline
