#include "cuda/cache/page_cache.cuh"

#include <algorithm>
#include <cstring>
#include <limits>
#include <sstream>

namespace lfc::cuda {

namespace {

std::string mib(std::uint64_t bytes) {
  std::ostringstream o;
  o.precision(1);
  o << std::fixed << double(bytes) / (1024.0 * 1024.0) << " MiB";
  return o.str();
}

std::uint64_t align_up(std::uint64_t v, std::uint64_t a) {
  return (v + a - 1) / a * a;
}

constexpr int kScatterThreads = 256;
// Bytes one scatter block copies: 16 B per thread per step, 8 steps. Several blocks per
// page keep all multiprocessors busy even for a handful of large pages.
constexpr std::uint64_t kScatterChunk = std::uint64_t(kScatterThreads) * 16u * 8u;

__global__ void set_entries(std::int32_t* table, const std::uint32_t* pages, std::uint32_t n,
                            std::int32_t value) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) table[pages[i]] = value;
}

struct ScatterDesc {
  std::uint32_t page;
  std::int32_t slot;
  std::uint64_t offset;
};

// Block (x = page of the flush, y = chunk of the page): staging -> slot.
__global__ void __launch_bounds__(kScatterThreads)
    scatter_pages(const ScatterDesc* descs, const std::uint8_t* staging, std::uint8_t* slots,
                  std::uint64_t page_bytes, bool vec16) {
  const ScatterDesc d = descs[blockIdx.x];
  const std::uint64_t begin = std::uint64_t(blockIdx.y) * kScatterChunk;
  const std::uint64_t end = begin + kScatterChunk < page_bytes ? begin + kScatterChunk : page_bytes;
  const std::uint8_t* src = staging + d.offset;
  std::uint8_t* dst = slots + std::uint64_t(d.slot) * page_bytes;
  if (vec16) {
    for (std::uint64_t i = begin + 16u * threadIdx.x; i < end; i += 16u * kScatterThreads)
      *reinterpret_cast<uint4*>(dst + i) = *reinterpret_cast<const uint4*>(src + i);
  } else {  // page bytes are always a multiple of 4 (RGBA8 texels)
    for (std::uint64_t i = begin + 4u * threadIdx.x; i < end; i += 4u * kScatterThreads)
      *reinterpret_cast<std::uint32_t*>(dst + i) = *reinterpret_cast<const std::uint32_t*>(src + i);
  }
}

// After every chunk of the flush is written (stream order): the entries that make the
// slots visible to renders.
__global__ void publish_entries(const ScatterDesc* descs, std::uint32_t n, std::int32_t* table) {
  const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) table[descs[i].page] = descs[i].slot;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// StagingRing

StagingRing::StagingRing(std::uint64_t bytes, std::uint64_t min_bytes, const char* what) {
  bytes = std::max(bytes, min_bytes);
  for (;;) {
    try {
      h_ = PinnedBuffer<std::uint8_t>(bytes, what);
      d_ = DeviceBuffer<std::uint8_t>(bytes, what);
      return;
    } catch (const DeviceOutOfMemory&) {
      h_ = PinnedBuffer<std::uint8_t>();
      if (bytes / 2 < min_bytes) throw;
      bytes /= 2;
    }
  }
}

std::uint64_t StagingRing::reserve(std::uint64_t bytes, std::uint64_t align,
                                   std::uint64_t& waited) {
  LFC_CHECK_MSG(bytes <= capacity(),
                "staging ring of " << capacity() << " bytes asked for " << bytes);
  std::uint64_t off = align_up(head_, align);
  if (off + bytes > capacity()) off = 0;
  const std::uint64_t end = off + bytes;
  // Drop finished flushes from the front; wait for those that still read [off, end).
  while (!in_flight_.empty() && in_flight_.front().done.done()) {
    spare_events_.push_back(std::move(in_flight_.front().done));
    in_flight_.pop_front();
  }
  for (auto it = in_flight_.begin(); it != in_flight_.end();) {
    if (it->begin < end && off < it->end) {
      it->done.synchronize();
      ++waited;
      spare_events_.push_back(std::move(it->done));
      it = in_flight_.erase(it);
    } else {
      ++it;
    }
  }
  head_ = end;
  return off;
}

bool StagingRing::would_wrap(std::uint64_t bytes, std::uint64_t align) const {
  return align_up(head_, align) + bytes > capacity();
}

void StagingRing::retire(std::uint64_t begin, std::uint64_t end, cudaStream_t stream) {
  if (begin >= end) return;
  Event e;
  if (!spare_events_.empty()) {
    e = std::move(spare_events_.back());
    spare_events_.pop_back();
  }
  e.record(stream);
  in_flight_.push_back(Segment{begin, end, std::move(e)});
}

// ---------------------------------------------------------------------------------------
// DevicePageCache

DevicePageCache::DevicePageCache(PageIndex page_count, std::uint32_t page_size,
                                 const DeviceCacheSettings& settings)
    : page_count_(page_count), page_size_(page_size) {
  if (page_size == 0) throw Error("device page cache: page size must be positive");
  if (page_count == 0 || page_count == kNoPage)
    throw Error("device page cache: invalid page count " + std::to_string(page_count));
  if (!(settings.free_memory_fraction > 0.0 && settings.free_memory_fraction <= 1.0))
    throw Error("device page cache: free memory fraction must be in (0, 1], got " +
                std::to_string(settings.free_memory_fraction));
  page_bytes_ = std::uint64_t(page_size) * page_size * 4u;
  flush_bytes_ = settings.flush_bytes;
  d_table_.resize(page_count, "device index table");
  ring_ = StagingRing(settings.staging_bytes, page_bytes_, "page staging ring");
  // Descriptors: a flush holds at most a ring of pages; evictions are sent in chunks.
  const std::uint64_t max_pages = std::max<std::uint64_t>(1, ring_.capacity() / page_bytes_);
  descs_ = StagingRing(std::max<std::uint64_t>(1u << 20, 4 * sizeof(ScatterDesc) * max_pages),
                       64u << 10, "page descriptor ring");

  std::size_t free_bytes = 0, total_bytes = 0;
  device_memory_info(free_bytes, total_bytes);
  std::uint64_t want = settings.request_bytes
                           ? settings.request_bytes
                           : std::uint64_t(settings.free_memory_fraction * double(free_bytes));
  if (settings.max_bytes) want = std::min(want, settings.max_bytes);
  const std::uint64_t max_slots =
      std::min<std::uint64_t>(page_count, std::numeric_limits<std::int32_t>::max());
  std::uint64_t slots = std::min(want / page_bytes_, max_slots);
  if (slots == 0)
    throw Error("device page cache: " + mib(want) + " holds no page of " + mib(page_bytes_));
  const std::uint64_t asked = slots;
  std::string refusal;
  for (;;) {
    try {
      d_slots_.resize(slots * page_bytes_, "device page slots");
      break;
    } catch (const DeviceOutOfMemory& e) {
      if (refusal.empty()) refusal = e.what();
      // Half of what is free now, then keep halving: the GPU may hold other work.
      device_memory_info(free_bytes, total_bytes);
      std::uint64_t next = std::min(slots / 2, std::uint64_t(free_bytes / 2) / page_bytes_);
      if (next == 0)
        throw Error("device page cache: the GPU has no room for even one page slot (" + refusal +
                    ")");
      slots = next;
    }
  }
  slots_ = std::int32_t(slots);
  reduced_ = slots < asked;
  std::ostringstream msg;
  msg << "device page cache: " << slots_ << " slots of " << (page_bytes_ >> 10)
      << " KB = " << mib(capacity_bytes());
  if (!settings.request_bytes)
    msg << " (" << settings.free_memory_fraction << " of " << mib(free_bytes) << " free)";
  msg << ", staging ring " << mib(ring_.capacity());
  if (reduced_)
    msg << "; asked for " << mib(asked * page_bytes_) << " but " << refusal
        << ": the cache is smaller";
  message_ = msg.str();
  readers_.resize(kReaderRing);
  if (settings.staging_threads < 1 || settings.staging_threads > 256)
    throw Error("device page cache: staging threads must be 1..256, got " +
                std::to_string(settings.staging_threads));
  if (settings.staging_threads > 1)
    workers_ = std::make_unique<WorkerPool>(settings.staging_threads);
}

DevicePageCache::~DevicePageCache() {
  // In-flight copies read the pinned ring: let them finish before it is freed.
  if (stream_.get()) cudaStreamSynchronize(stream_.get());
}

void DevicePageCache::attach(PageCache& cache, const PageSource& source) {
  const PageLayout& layout = source.layout();
  if (layout.page_count() != page_count_ || layout.page_size() != page_size_ ||
      cache.page_count() != page_count_ || cache.page_size() != page_size_)
    throw Error("device page cache: for " + std::to_string(page_count_) + " pages of " +
                std::to_string(page_size_) + " texels; page source has " +
                std::to_string(layout.page_count()) + " of " + std::to_string(layout.page_size()) +
                ", cache " + std::to_string(cache.page_count()) + " of " +
                std::to_string(cache.page_size()));
  if (cache.slot_count() > slots_)
    throw Error("device page cache: the host cache has " + std::to_string(cache.slot_count()) +
                " slots, the device " + std::to_string(slots_));
  if (cache.used_slot_count() != 0)
    throw Error("device page cache: attach to a cache that holds no pages yet");
  for (PageIndex p = 0; p < page_count_; ++p)
    if (source.page_is_empty(p) && cache.state(p) == CacheState::NotResident) cache.mark_empty(p);
  cache_ = &cache;
  source_ = &source;
  pending_mark_.assign(page_count_, 0);
  reader_of_page_.assign(page_count_, 0);
  frame_seen_ = cache.frame();
  evictions_applied_ = evictions_checked_ = cache.transfers().evictions.size();
  d_table_.upload(cache.index_table().data(), page_count_, stream_);
  stream_.synchronize();  // start-up only: the host table may change right after
  ready_.record(stream_);
}

void DevicePageCache::sync_frame() {
  LFC_CHECK_MSG(cache_, "device page cache: attach() before use");
  if (cache_->frame() == frame_seen_) return;
  // begin_frame cleared the transfer log: whatever it held must have been flushed.
  if (dirty_)
    throw Error("device page cache: publish() was not called after frame " +
                std::to_string(frame_seen_));
  frame_seen_ = cache_->frame();
  evictions_applied_ = evictions_checked_ = 0;
}

void DevicePageCache::upload(const SlotAssignment* uploads, std::size_t count) {
  sync_frame();
  call_begin_ = pending_.size();
  call_flushed_.clear();
  in_upload_ = true;
  try {
    stage(uploads, count);
    read_pending();  // the texels are in the ring when upload() returns
  } catch (...) {
    // The caller aborts every load of this call (CacheFrameDriver does): forget the ones
    // still staged and take back the entries of those already flushed, so that the
    // device table keeps matching the host's.
    in_upload_ = false;
    for (std::size_t i = call_begin_; i < pending_.size(); ++i) {
      pending_mark_[pending_[i].page] = 0;
      --stats_.pages_uploaded;
      stats_.bytes_uploaded -= page_bytes_;
    }
    pending_.resize(call_begin_);
    unread_ = std::min(unread_, pending_.size());
    if (pending_.empty())
      run_open_ = false;
    else
      run_end_ = pending_.back().offset + page_bytes_;
    std::vector<PageIndex> undo;
    undo.swap(call_flushed_);
    clear_entries(undo.data(), undo.size());
    throw;
  }
  in_upload_ = false;
  call_flushed_.clear();
}

void DevicePageCache::stage(const SlotAssignment* uploads, std::size_t count) {
  const std::vector<SlotAssignment>& ev = cache_->transfers().evictions;
  const std::uint64_t max_pending = std::max<std::uint64_t>(1, ring_.capacity() / page_bytes_);
  for (std::size_t i = 0; i < count; ++i) {
    const SlotAssignment& u = uploads[i];
    LFC_CHECK_MSG(
        u.page < page_count_ && cache_->state(u.page) == CacheState::Loading &&
            cache_->assigned_slot(u.page) == u.slot,
        "upload of page " << u.page << " into slot " << u.slot << " that it does not own");
    dirty_ = true;
    // An eviction logged after a staged upload of the same page must reach the device
    // after it: flush the staged run first (the log order is kept exactly).
    for (std::size_t e = evictions_checked_; e < ev.size(); ++e)
      if (pending_mark_[ev[e].page]) {
        flush();
        break;
      }
    evictions_checked_ = ev.size();
    if (run_open_ && (ring_.would_wrap(page_bytes_, 16) || pending_.size() >= max_pending)) flush();
    const std::uint64_t off = ring_.reserve(page_bytes_, 16, stats_.staging_waits);
    if (!run_open_) {
      run_begin_ = off;
      run_open_ = true;
    }
    run_end_ = off + page_bytes_;
    pending_.push_back({u.page, u.slot, off});
    pending_mark_[u.page] = 1;
    ++stats_.pages_uploaded;
    stats_.bytes_uploaded += page_bytes_;
    if (flush_bytes_ && run_end_ - run_begin_ >= flush_bytes_) flush();
  }
}

void DevicePageCache::read_pending() {
  const std::size_t n = pending_.size() - unread_;
  if (n == 0) return;
  const UploadDesc* first = pending_.data() + unread_;
  const std::function<void(std::size_t)> read = [&](std::size_t i) {
    source_->read_page(first[i].page, ring_.host(first[i].offset));
  };
  if (workers_)
    workers_->run(n, read);
  else
    for (std::size_t i = 0; i < n; ++i) read(i);
  unread_ = pending_.size();
}

void DevicePageCache::publish() {
  sync_frame();
  flush();
  ready_.record(stream_);
  dirty_ = false;
}

void DevicePageCache::wait_ready(cudaStream_t stream) const {
  ready_.wait_on(stream);
}

void DevicePageCache::reader_enqueued(cudaStream_t stream, const std::vector<PageIndex>& pages) {
  LFC_CHECK_MSG(cache_, "device page cache: attach() before use");
  std::uint32_t serial = ++reader_serial_;
  if (serial == 0) serial = ++reader_serial_;  // 0 means "no reader"
  Reader& r = readers_[serial % kReaderRing];
  // Recycling the oldest reader's event: order the upload stream after it first.
  if (!r.waited) {
    r.done.wait_on(stream_);
    r.waited = true;
  }
  r.done.record(stream);
  r.serial = serial;
  r.waited = false;
  for (const PageIndex p : pages) {
    LFC_CHECK_MSG(p < page_count_, "reader of page " << p);
    reader_of_page_[p] = serial;
  }
}

void DevicePageCache::wait_for_readers_of(PageIndex page) {
  const std::uint32_t s = reader_of_page_[page];
  if (s == 0) return;
  const Reader& r = readers_[s % kReaderRing];
  if (r.serial != s || r.waited) return;  // recycled (waited then) or already waited for
  // Wait for this reader and every older one still unwaited (they may be on other streams).
  for (Reader& o : readers_)
    if (!o.waited && o.serial <= s) {
      o.done.wait_on(stream_);
      o.waited = true;
    }
  if (!waited_this_flush_) ++stats_.reader_waits;
  waited_this_flush_ = true;
}

void DevicePageCache::flush() {
  const std::vector<SlotAssignment>& ev = cache_->transfers().evictions;
  const std::size_t e0 = evictions_applied_, e1 = ev.size();
  if (pending_.empty() && e0 == e1) return;
  ++stats_.flushes;
  waited_this_flush_ = false;
  for (std::size_t e = e0; e < e1; ++e) wait_for_readers_of(ev[e].page);
  for (const UploadDesc& d : pending_) wait_for_readers_of(d.page);

  // 1. Evictions: their entries become kNotResident.
  if (e1 > e0) {
    evicted_.clear();
    for (std::size_t e = e0; e < e1; ++e) evicted_.push_back(ev[e].page);
    enqueue_clears(evicted_.data(), evicted_.size());
    stats_.evictions += e1 - e0;
  }
  evictions_applied_ = evictions_checked_ = e1;

  // 2. Staged pages: one copy of the whole run, descriptors, scatter, then the entries.
  read_pending();
  if (!pending_.empty()) {
    const std::uint32_t n = std::uint32_t(pending_.size());
    LFC_CUDA_CHECK(cudaMemcpyAsync(ring_.device(run_begin_), ring_.host(run_begin_),
                                   run_end_ - run_begin_, cudaMemcpyHostToDevice, stream_));
    ++stats_.copies;
    const std::uint64_t dbytes = n * sizeof(ScatterDesc);
    const std::uint64_t off = descs_.reserve(dbytes, 16, stats_.staging_waits);
    auto* h = reinterpret_cast<ScatterDesc*>(descs_.host(off));
    for (std::uint32_t i = 0; i < n; ++i)
      h[i] = {pending_[i].page, pending_[i].slot, pending_[i].offset};
    LFC_CUDA_CHECK(cudaMemcpyAsync(descs_.device(off), h, dbytes, cudaMemcpyHostToDevice, stream_));
    const auto* d_descs = reinterpret_cast<const ScatterDesc*>(descs_.device(off));
    const unsigned chunks = unsigned((page_bytes_ + kScatterChunk - 1) / kScatterChunk);
    const bool vec16 = page_bytes_ % 16 == 0;  // ring offsets are 16-aligned
    scatter_pages<<<dim3(n, chunks), kScatterThreads, 0, stream_>>>(
        d_descs, ring_.device(0), d_slots_.data(), page_bytes_, vec16);
    LFC_CUDA_CHECK_LAUNCH();
    publish_entries<<<(n + 255) / 256, 256, 0, stream_>>>(d_descs, n, d_table_.data());
    LFC_CUDA_CHECK_LAUNCH();
    descs_.retire(off, off + dbytes, stream_);
    ring_.retire(run_begin_, run_end_, stream_);
    for (const UploadDesc& d : pending_) pending_mark_[d.page] = 0;
    if (in_upload_)  // this upload() call's pages now committed on the device
      for (std::size_t i = call_begin_; i < pending_.size(); ++i)
        call_flushed_.push_back(pending_[i].page);
    call_begin_ = 0;
    pending_.clear();
    unread_ = 0;
    run_open_ = false;
  }
}

void DevicePageCache::mark_empty(const PageIndex* pages, std::size_t count) {
  enqueue_clears(pages, count, kEmptyPage);
}

void DevicePageCache::enqueue_clears(const PageIndex* pages, std::size_t count,
                                     std::int32_t value) {
  // In chunks that fit the descriptor ring: page numbers, then a kernel that clears them.
  const std::size_t chunk = std::size_t(descs_.capacity() / 2 / sizeof(std::uint32_t));
  for (std::size_t b = 0; b < count; b += chunk) {
    const std::uint32_t n = std::uint32_t(std::min(chunk, count - b));
    const std::uint64_t off = descs_.reserve(n * sizeof(std::uint32_t), 16, stats_.staging_waits);
    auto* h = reinterpret_cast<std::uint32_t*>(descs_.host(off));
    for (std::uint32_t i = 0; i < n; ++i) h[i] = pages[b + i];
    LFC_CUDA_CHECK(cudaMemcpyAsync(descs_.device(off), h, n * sizeof(std::uint32_t),
                                   cudaMemcpyHostToDevice, stream_));
    set_entries<<<(n + 255) / 256, 256, 0, stream_>>>(
        d_table_.data(), reinterpret_cast<const std::uint32_t*>(descs_.device(off)), n, value);
    LFC_CUDA_CHECK_LAUNCH();
    descs_.retire(off, off + n * sizeof(std::uint32_t), stream_);
  }
}

void DevicePageCache::clear_entries(const PageIndex* pages, std::size_t count) {
  if (count == 0) return;
  waited_this_flush_ = false;
  for (std::size_t i = 0; i < count; ++i) wait_for_readers_of(pages[i]);
  enqueue_clears(pages, count);
}

PageTableView DevicePageCache::view() const {
  PageTableView v;
  v.slot_of_page = d_table_.data();
  v.slot_texels = d_slots_.data();
  v.page_size = page_size_;
  return v;
}

std::vector<std::int32_t> DevicePageCache::download_table() const {
  std::vector<std::int32_t> t(page_count_);
  d_table_.download(t.data(), t.size(), stream_);
  stream_.synchronize();
  return t;
}

void DevicePageCache::download_slot(std::int32_t slot, std::uint8_t* h_dst) const {
  LFC_CHECK_MSG(slot >= 0 && slot < slots_, "slot " << slot << " of " << slots_);
  d_slots_.download(h_dst, page_bytes_, stream_, std::uint64_t(slot) * page_bytes_);
  stream_.synchronize();
}

namespace {
__global__ void __launch_bounds__(256)
    checksum_kernel(PageTableView table, std::uint64_t page_bytes, const std::uint32_t* pages,
                    unsigned long long* out) {
  __shared__ unsigned long long part[256];
  const std::int32_t e = table.slot_of_page[pages[blockIdx.x]];
  unsigned long long s = 0;
  if (e >= 0) {
    const std::uint8_t* t = table.slot_texels + std::uint64_t(e) * page_bytes;
    for (std::uint64_t i = threadIdx.x; i < page_bytes; i += 256) s += t[i];
  } else if (threadIdx.x == 0) {
    s = e == kNotResident ? 1u : 2u;
  }
  part[threadIdx.x] = s;
  __syncthreads();
  for (int stride = 128; stride > 0; stride >>= 1) {
    if (int(threadIdx.x) < stride) part[threadIdx.x] += part[threadIdx.x + stride];
    __syncthreads();
  }
  if (threadIdx.x == 0) atomicAdd(out, part[0] * (unsigned long long)(blockIdx.x + 1));
}
}  // namespace

void checksum_pages(const PageTableView& table, std::uint64_t page_bytes,
                    const std::uint32_t* d_pages, std::uint32_t n, unsigned long long* d_out,
                    cudaStream_t stream) {
  if (n == 0) return;
  checksum_kernel<<<n, 256, 0, stream>>>(table, page_bytes, d_pages, d_out);
  LFC_CUDA_CHECK_LAUNCH();
}

unsigned long long checksum_pages_host(const PageTableView& table, std::uint64_t page_bytes,
                                       const std::uint32_t* pages, std::uint32_t n) {
  unsigned long long total = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::int32_t e = table.slot_of_page[pages[i]];
    unsigned long long s = 0;
    if (e >= 0) {
      const std::uint8_t* t = table.slot_texels + std::uint64_t(e) * page_bytes;
      for (std::uint64_t j = 0; j < page_bytes; ++j) s += t[j];
    } else {
      s = e == kNotResident ? 1u : 2u;
    }
    total += s * (unsigned long long)(i + 1);
  }
  return total;
}

}  // namespace lfc::cuda
