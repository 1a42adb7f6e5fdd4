// RAII owners of CUDA resources (after tiny-cuda-nn's gpu_memory.h): device buffers, pinned
// host buffers, streams and events. All are move-only; copying device memory is explicit
// (DeviceBuffer::copy), so a buffer is never duplicated by accident. Every CUDA call is
// checked and failures throw lfc::Error with the call, file, line and CUDA's message;
// allocation failures throw the more specific DeviceOutOfMemory so that callers that can
// live with less memory (the device page cache) can retry smaller.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include <cuda_runtime.h>

#include "cuda/device.cuh"
#include "vtklfc/core/error.h"

namespace lfc::cuda {

/// cudaMalloc / cudaMallocHost refused the request (the error is cleared, the device stays
/// usable).
class DeviceOutOfMemory : public Error {
 public:
  using Error::Error;
};

namespace detail {
/// cudaMalloc that throws DeviceOutOfMemory on cudaErrorMemoryAllocation, Error otherwise.
void* device_allocate(std::size_t bytes, const char* what);
void device_free(void* ptr) noexcept;
/// cudaMallocHost (pinned, portable); throws DeviceOutOfMemory when refused.
void* pinned_allocate(std::size_t bytes, const char* what);
void pinned_free(void* ptr) noexcept;
}  // namespace detail

/// Device memory for `size()` elements of T. Move-only; `copy()` duplicates explicitly.
template <typename T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  /// Allocates count elements (uninitialised). `what` names the buffer in error messages.
  explicit DeviceBuffer(std::size_t count, const char* what = "device buffer") {
    resize(count, what);
  }
  ~DeviceBuffer() { detail::device_free(d_ptr_); }

  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept
      : d_ptr_(std::exchange(o.d_ptr_, nullptr)), size_(std::exchange(o.size_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      detail::device_free(d_ptr_);
      d_ptr_ = std::exchange(o.d_ptr_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }

  /// Frees the old memory and allocates `count` elements (contents undefined). No-op when
  /// the size is unchanged.
  void resize(std::size_t count, const char* what = "device buffer") {
    if (count == size_) return;
    detail::device_free(d_ptr_);
    d_ptr_ = nullptr;
    size_ = 0;
    if (count == 0) return;
    d_ptr_ = static_cast<T*>(detail::device_allocate(count * sizeof(T), what));
    size_ = count;
  }

  T* data() { return d_ptr_; }
  const T* data() const { return d_ptr_; }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return size_ * sizeof(T); }
  bool empty() const { return size_ == 0; }

  /// Host -> device, `count` elements at element `offset`; asynchronous on `stream` (the
  /// host memory must stay valid until the stream reaches the copy; pinned memory makes
  /// it truly asynchronous).
  void upload(const T* h_src, std::size_t count, cudaStream_t stream, std::size_t offset = 0) {
    check_range(offset, count);
    if (count)
      LFC_CUDA_CHECK(cudaMemcpyAsync(d_ptr_ + offset, h_src, count * sizeof(T),
                                     cudaMemcpyHostToDevice, stream));
  }
  /// Device -> host, asynchronous on `stream`.
  void download(T* h_dst, std::size_t count, cudaStream_t stream, std::size_t offset = 0) const {
    check_range(offset, count);
    if (count)
      LFC_CUDA_CHECK(cudaMemcpyAsync(h_dst, d_ptr_ + offset, count * sizeof(T),
                                     cudaMemcpyDeviceToHost, stream));
  }
  /// Sets every byte to `value` on `stream`.
  void fill_bytes(int value, cudaStream_t stream) {
    if (size_) LFC_CUDA_CHECK(cudaMemsetAsync(d_ptr_, value, bytes(), stream));
  }
  /// A new buffer with the same contents (device -> device on `stream`).
  DeviceBuffer copy(cudaStream_t stream) const {
    DeviceBuffer out(size_);
    if (size_)
      LFC_CUDA_CHECK(
          cudaMemcpyAsync(out.d_ptr_, d_ptr_, bytes(), cudaMemcpyDeviceToDevice, stream));
    return out;
  }

 private:
  void check_range(std::size_t offset, std::size_t count) const {
    LFC_CHECK_MSG(offset <= size_ && count <= size_ - offset,
                  "device buffer access [" << offset << ", " << offset + count << ") beyond "
                                           << size_ << " elements");
  }

  T* d_ptr_ = nullptr;
  std::size_t size_ = 0;
};

/// Page-locked host memory (cudaMallocHost) for truly asynchronous copies.
template <typename T>
class PinnedBuffer {
 public:
  PinnedBuffer() = default;
  explicit PinnedBuffer(std::size_t count, const char* what = "pinned buffer") {
    if (count) {
      h_ptr_ = static_cast<T*>(detail::pinned_allocate(count * sizeof(T), what));
      size_ = count;
    }
  }
  ~PinnedBuffer() { detail::pinned_free(h_ptr_); }
  PinnedBuffer(const PinnedBuffer&) = delete;
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  PinnedBuffer(PinnedBuffer&& o) noexcept
      : h_ptr_(std::exchange(o.h_ptr_, nullptr)), size_(std::exchange(o.size_, 0)) {}
  PinnedBuffer& operator=(PinnedBuffer&& o) noexcept {
    if (this != &o) {
      detail::pinned_free(h_ptr_);
      h_ptr_ = std::exchange(o.h_ptr_, nullptr);
      size_ = std::exchange(o.size_, 0);
    }
    return *this;
  }

  T* data() { return h_ptr_; }
  const T* data() const { return h_ptr_; }
  T& operator[](std::size_t i) { return h_ptr_[i]; }
  const T& operator[](std::size_t i) const { return h_ptr_[i]; }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return size_ * sizeof(T); }

 private:
  T* h_ptr_ = nullptr;
  std::size_t size_ = 0;
};

/// A non-blocking stream (does not synchronise with the legacy default stream).
class Stream {
 public:
  Stream();
  ~Stream();
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;
  Stream(Stream&& o) noexcept : stream_(std::exchange(o.stream_, nullptr)) {}
  Stream& operator=(Stream&& o) noexcept;

  cudaStream_t get() const { return stream_; }
  operator cudaStream_t() const { return stream_; }
  /// Blocks the host until the stream's work is done (tests, benchmarks, shutdown only).
  void synchronize() const;

 private:
  cudaStream_t stream_ = nullptr;
};

/// An event; `timing` false makes it a cheap ordering-only event.
class Event {
 public:
  explicit Event(bool timing = false);
  ~Event();
  Event(const Event&) = delete;
  Event& operator=(const Event&) = delete;
  Event(Event&& o) noexcept : event_(std::exchange(o.event_, nullptr)) {}
  Event& operator=(Event&& o) noexcept;

  cudaEvent_t get() const { return event_; }
  void record(cudaStream_t stream);
  /// Makes `stream` wait for the work recorded before this event (no host wait).
  void wait_on(cudaStream_t stream) const;
  void synchronize() const;
  bool done() const;
  /// Milliseconds from `start` to this event (both timing events, both completed).
  float elapsed_ms_since(const Event& start) const;

 private:
  cudaEvent_t event_ = nullptr;
};

/// Free and total device memory (cudaMemGetInfo) in bytes.
void device_memory_info(std::size_t& free_bytes, std::size_t& total_bytes);

}  // namespace lfc::cuda
