// The device page cache (mirrors core/cache/cpu_slot_pool.h, the CPU backend of
// core/cache/page_cache.h): one pool of page slots in GPU memory, sized at start-up as a
// fraction of the free device memory, the index table on the device, and a pinned staging
// ring through which page texels travel on their own stream. The host PageCache stays the
// one bookkeeper (CacheFrameDriver drives it exactly as for the CPU backend); this class
// mirrors its explicit transfer list on the device. Ordering rules (README.md in this
// folder): per flush, one cudaMemcpyAsync per contiguous run of staged pages, then an
// eviction kernel clears evicted entries and a scatter kernel copies each page into its
// slot and only then writes its index entry; a render waits for the published frame with
// an event (wait_ready), and a publish that changes an entry a render in flight may read
// waits for that render with an event (reader_enqueued). No device-wide synchronisation.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "cuda/gpu_memory.cuh"
#include "vtklfc/core/cache/cpu_slot_pool.h"
#include "vtklfc/core/cache/page_cache.h"
#include "vtklfc/core/cache/page_source.h"
#include "vtklfc/core/lightfield/page_table.h"
#include "vtklfc/core/worker_pool.h"

namespace lfc::cuda {

struct DeviceCacheSettings {
  /// Fraction of the device memory free at start-up that the slot pool takes.
  double free_memory_fraction = 0.5;
  /// Exact slot-pool request in bytes instead of the fraction (0: use the fraction).
  std::uint64_t request_bytes = 0;
  /// Upper limit of the slot pool in bytes (0: none).
  std::uint64_t max_bytes = 0;
  /// Pinned staging ring for page texels (and its device twin), bytes.
  std::uint64_t staging_bytes = 64ull << 20;
  /// A staged run is flushed once it holds this many bytes, so that its copy overlaps
  /// the staging of the next pages (0: flush only when the ring is full and at publish).
  std::uint64_t flush_bytes = 8ull << 20;
  /// Threads that read pages from the PageSource into the ring (1: the calling thread
  /// only). More than 1 needs a source whose read_page may be called concurrently (page
  /// stores and the synthetic sources may; a renderer that makes pages on demand may not).
  int staging_threads = 1;
};

/// Counters since construction.
struct DeviceCacheStats {
  std::uint64_t pages_uploaded = 0;
  std::uint64_t bytes_uploaded = 0;
  std::uint64_t evictions = 0;
  std::uint64_t copies = 0;         ///< host-to-device cudaMemcpyAsync calls for texels
  std::uint64_t flushes = 0;        ///< copy + eviction + scatter rounds
  std::uint64_t reader_waits = 0;   ///< flushes that waited for a render in flight
  std::uint64_t staging_waits = 0;  ///< times the host waited for the ring to drain
};

/// A staging ring: pinned host memory and a device twin of the same size. Ranges are
/// reserved in order (wrapping at the end); before a range is reused the host waits for
/// the event of the earlier flush that read it, so the ring applies back-pressure only
/// when the copy engine falls behind.
class StagingRing {
 public:
  StagingRing() = default;
  /// Tries `bytes`, halving on refusal down to `min_bytes` (then throws DeviceOutOfMemory).
  StagingRing(std::uint64_t bytes, std::uint64_t min_bytes, const char* what);

  std::uint64_t capacity() const { return h_.size(); }
  std::uint8_t* host(std::uint64_t offset) { return h_.data() + offset; }
  std::uint8_t* device(std::uint64_t offset) { return d_.data() + offset; }

  /// Offset of `bytes` (<= capacity) contiguous bytes, aligned to `align`; may wrap to 0.
  /// Waits (host) for earlier flushes that still read the range. `waited` counts waits.
  std::uint64_t reserve(std::uint64_t bytes, std::uint64_t align, std::uint64_t& waited);
  /// True when the next reserve(bytes, align) would wrap to offset 0.
  bool would_wrap(std::uint64_t bytes, std::uint64_t align) const;
  /// The range [begin, end) is read by device work enqueued up to now on `stream`.
  void retire(std::uint64_t begin, std::uint64_t end, cudaStream_t stream);

 private:
  struct Segment {
    std::uint64_t begin, end;
    Event done;
  };
  PinnedBuffer<std::uint8_t> h_;
  DeviceBuffer<std::uint8_t> d_;
  std::uint64_t head_ = 0;
  std::deque<Segment> in_flight_;
  std::vector<Event> spare_events_;
};

class DevicePageCache : public SlotUploader {
 public:
  /// Allocates the device index table (page_count entries), the staging ring and the slot
  /// pool for pages of page_size^2 RGBA8 texels: the settings' request, never more than
  /// one slot per page. When the GPU refuses it, the request shrinks (to half the memory
  /// then free, then halving) until it fits; message() says what was asked and what was
  /// got. Throws lfc::Error only when not even one slot fits.
  DevicePageCache(PageIndex page_count, std::uint32_t page_size,
                  const DeviceCacheSettings& settings = {});
  ~DevicePageCache() override;
  DevicePageCache(const DevicePageCache&) = delete;
  DevicePageCache& operator=(const DevicePageCache&) = delete;

  /// Bytes of the slot pool: construct the PageCache with this capacity.
  std::uint64_t capacity_bytes() const { return std::uint64_t(slots_) * page_bytes_; }
  std::int32_t slot_count() const { return slots_; }
  std::uint64_t page_bytes() const { return page_bytes_; }
  std::uint64_t staging_bytes() const { return ring_.capacity(); }
  /// What the start-up asked for and got, e.g. for the log.
  const std::string& message() const { return message_; }
  /// True when the GPU refused the request and the pool is smaller than asked.
  bool reduced() const { return reduced_; }

  /// Binds the host bookkeeping and the texel source: their layouts must match this
  /// cache, and cache.slot_count() must not exceed slot_count(). Marks the source's EMPTY
  /// pages in `cache` and copies its index table to the device.
  void attach(PageCache& cache, const PageSource& source);

  /// SlotUploader (called by CacheFrameDriver before it commits these loads): reads each
  /// page from the source into the pinned ring and enqueues its copy, the evictions logged
  /// before it and the scatter that commits it on the device, in log order. If it throws
  /// (the source failed), none of this call's pages stays on the device: the caller aborts
  /// these loads (CacheFrameDriver does), and the tables still agree.
  void upload(const SlotAssignment* uploads, std::size_t count) override;

  /// After the frame's cache work: flushes what is still staged and the evictions logged
  /// since the last flush (on-demand's evict_all may have no upload after it), then marks
  /// the frame ready. The device table equals cache.index_table() once ready.
  void publish();
  /// Pages found EMPTY after attach (rendered later): their device entries become
  /// kEmptyPage on the upload stream (the host cache marked them with mark_empty).
  void mark_empty(const PageIndex* pages, std::size_t count);
  /// Makes `stream` wait (on the device) for the last published frame. Every kernel that
  /// reads view() must be enqueued after this.
  void wait_ready(cudaStream_t stream) const;
  /// Work reading `pages` (the view's page test: conservative) was enqueued on `stream`.
  /// A later flush that changes one of their entries or reuses their slots makes the
  /// upload stream wait for it first (cudaStreamWaitEvent: the host never blocks).
  void reader_enqueued(cudaStream_t stream, const std::vector<PageIndex>& pages);

  /// Device index table and slot texels, for kernels.
  PageTableView view() const;
  cudaStream_t upload_stream() const { return stream_.get(); }
  const DeviceCacheStats& stats() const { return stats_; }

  // Test and diagnostics access (synchronous).
  std::vector<std::int32_t> download_table() const;
  void download_slot(std::int32_t slot, std::uint8_t* h_dst) const;

 private:
  struct UploadDesc {  // one staged page, as the scatter kernel reads it
    std::uint32_t page;
    std::int32_t slot;
    std::uint64_t offset;  // of its texels in the device twin of the ring
  };
  void sync_frame();
  void stage(const SlotAssignment* uploads, std::size_t count);
  void read_pending();
  void flush();
  /// Enqueues table[page] = value (kNotResident: evicted) for `pages` (descriptor copy +
  /// kernel).
  void enqueue_clears(const PageIndex* pages, std::size_t count, std::int32_t value = kNotResident);
  /// As enqueue_clears, after waiting for renders in flight that read those pages.
  void clear_entries(const PageIndex* pages, std::size_t count);
  void wait_for_readers_of(PageIndex page);

  PageIndex page_count_ = 0;
  std::uint32_t page_size_ = 0;
  std::uint64_t page_bytes_ = 0;
  std::int32_t slots_ = 0;
  std::string message_;
  bool reduced_ = false;
  std::uint64_t flush_bytes_ = 0;

  Stream stream_;
  DeviceBuffer<std::int32_t> d_table_;
  DeviceBuffer<std::uint8_t> d_slots_;
  StagingRing ring_;   // page texels
  StagingRing descs_;  // eviction lists and upload descriptors

  PageCache* cache_ = nullptr;
  const PageSource* source_ = nullptr;
  std::size_t evictions_applied_ = 0;  // entries of cache.transfers().evictions flushed
  std::size_t evictions_checked_ = 0;  // ... compared with the staged pages
  std::uint64_t frame_seen_ = ~0ull;   // cache.frame() of the current transfer log
  bool dirty_ = false;                 // staged or logged changes not yet published

  // Staged, not yet flushed.
  std::vector<UploadDesc> pending_;
  std::size_t unread_ = 0;  // pending_[unread_..] still to be read
  // The upload() call in progress: where its pages begin in pending_, and those of its
  // pages already flushed (to take back if the call fails).
  bool in_upload_ = false;
  std::size_t call_begin_ = 0;
  std::vector<PageIndex> call_flushed_;
  std::vector<PageIndex> evicted_;             // scratch
  std::unique_ptr<WorkerPool> workers_;        // host side of staging
  std::vector<std::uint8_t> pending_mark_;     // per page: 1 while staged in pending_
  std::uint64_t run_begin_ = 0, run_end_ = 0;  // ring range of pending_'s texels
  bool run_open_ = false;

  // Readers in flight: per page the serial of the last reader that may read it, and a ring
  // of the readers' events.
  static constexpr int kReaderRing = 8;
  std::vector<std::uint32_t> reader_of_page_;
  struct Reader {
    Event done;
    std::uint32_t serial = 0;
    bool waited = true;
  };
  std::vector<Reader> readers_;
  std::uint32_t reader_serial_ = 0;
  bool waited_this_flush_ = false;

  Event ready_;
  DeviceCacheStats stats_;
};

/// Diagnostics (tests, benchmark readers): enqueues on `stream`
///   *d_out += sum over i of (i + 1) * c(d_pages[i]),
/// where c is the sum of the page's slot bytes when its entry in `table` is a slot, 1 for
/// kNotResident and 2 for kEmptyPage, read through the device table like a render would.
/// Integer atomics: the result does not depend on scheduling.
void checksum_pages(const PageTableView& table, std::uint64_t page_bytes,
                    const std::uint32_t* d_pages, std::uint32_t n, unsigned long long* d_out,
                    cudaStream_t stream);
/// The same on the host over a host table and slot texels.
unsigned long long checksum_pages_host(const PageTableView& table, std::uint64_t page_bytes,
                                       const std::uint32_t* pages, std::uint32_t n);

}  // namespace lfc::cuda
