#include "bench/cuda/bench_strategies_backend.cuh"

#include "cuda/device.cuh"

namespace lfc::cuda {

namespace {

/// DevicePageCache whose every upload call completes on the device before it returns.
class WaitedDeviceUploads : public SlotUploader {
 public:
  WaitedDeviceUploads(PageCache& cache, const PageSource& source)
      : dev_(cache.page_count(), cache.page_size(), settings(cache)) {
    dev_.attach(cache, source);
  }
  void upload(const SlotAssignment* uploads, std::size_t count) override {
    dev_.upload(uploads, count);
    dev_.publish();
    LFC_CUDA_CHECK(cudaStreamSynchronize(dev_.upload_stream()));
  }

 private:
  static DeviceCacheSettings settings(const PageCache& cache) {
    DeviceCacheSettings s;
    s.request_bytes = std::uint64_t(cache.slot_count()) * cache.page_bytes();
    return s;
  }
  DevicePageCache dev_;
};

}  // namespace

StrategyBenchConfig::UploaderFactory device_uploader_factory() {
  return [](PageCache& cache, const PageSource& source) -> std::unique_ptr<SlotUploader> {
    return std::make_unique<WaitedDeviceUploads>(cache, source);
  };
}

}  // namespace lfc::cuda
