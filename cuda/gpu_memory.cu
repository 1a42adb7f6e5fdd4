#include "cuda/gpu_memory.cuh"

#include <sstream>

namespace lfc::cuda {

namespace detail {

namespace {
std::string mib(std::size_t bytes) {
  std::ostringstream out;
  out.precision(1);
  out << std::fixed << double(bytes) / (1024.0 * 1024.0) << " MiB";
  return out.str();
}
}  // namespace

void* device_allocate(std::size_t bytes, const char* what) {
  void* ptr = nullptr;
  const cudaError_t err = cudaMalloc(&ptr, bytes);
  if (err == cudaErrorMemoryAllocation) {
    cudaGetLastError();  // not sticky: clear it so later calls do not report it again
    throw DeviceOutOfMemory(std::string("GPU out of memory allocating ") + mib(bytes) + " for " +
                            what);
  }
  if (err != cudaSuccess) {
    std::ostringstream expr;
    expr << "cudaMalloc(" << bytes << " bytes for " << what << ")";
    throw_cuda_error(err, expr.str().c_str(), __FILE__, __LINE__);
  }
  return ptr;
}

void device_free(void* ptr) noexcept {
  if (ptr) cudaFree(ptr);  // errors here are reported by the next checked call
}

void* pinned_allocate(std::size_t bytes, const char* what) {
  void* ptr = nullptr;
  const cudaError_t err = cudaMallocHost(&ptr, bytes);
  if (err == cudaErrorMemoryAllocation) {
    cudaGetLastError();
    throw DeviceOutOfMemory(std::string("cannot pin ") + mib(bytes) + " of host memory for " +
                            what);
  }
  if (err != cudaSuccess) {
    std::ostringstream expr;
    expr << "cudaMallocHost(" << bytes << " bytes for " << what << ")";
    throw_cuda_error(err, expr.str().c_str(), __FILE__, __LINE__);
  }
  return ptr;
}

void pinned_free(void* ptr) noexcept {
  if (ptr) cudaFreeHost(ptr);
}

}  // namespace detail

Stream::Stream() {
  LFC_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking));
}
Stream::~Stream() {
  if (stream_) cudaStreamDestroy(stream_);
}
Stream& Stream::operator=(Stream&& o) noexcept {
  if (this != &o) {
    if (stream_) cudaStreamDestroy(stream_);
    stream_ = std::exchange(o.stream_, nullptr);
  }
  return *this;
}
void Stream::synchronize() const {
  LFC_CUDA_CHECK(cudaStreamSynchronize(stream_));
}

Event::Event(bool timing) {
  LFC_CUDA_CHECK(
      cudaEventCreateWithFlags(&event_, timing ? cudaEventDefault : cudaEventDisableTiming));
}
Event::~Event() {
  if (event_) cudaEventDestroy(event_);
}
Event& Event::operator=(Event&& o) noexcept {
  if (this != &o) {
    if (event_) cudaEventDestroy(event_);
    event_ = std::exchange(o.event_, nullptr);
  }
  return *this;
}
void Event::record(cudaStream_t stream) {
  LFC_CUDA_CHECK(cudaEventRecord(event_, stream));
}
void Event::wait_on(cudaStream_t stream) const {
  LFC_CUDA_CHECK(cudaStreamWaitEvent(stream, event_, 0));
}
void Event::synchronize() const {
  LFC_CUDA_CHECK(cudaEventSynchronize(event_));
}
bool Event::done() const {
  const cudaError_t err = cudaEventQuery(event_);
  if (err == cudaErrorNotReady) return false;
  LFC_CUDA_CHECK(err);
  return true;
}
float Event::elapsed_ms_since(const Event& start) const {
  float ms = 0.f;
  LFC_CUDA_CHECK(cudaEventElapsedTime(&ms, start.event_, event_));
  return ms;
}

void device_memory_info(std::size_t& free_bytes, std::size_t& total_bytes) {
  LFC_CUDA_CHECK(cudaMemGetInfo(&free_bytes, &total_bytes));
}

}  // namespace lfc::cuda
