// The device page cache against the CPU backend: the same strategy, budget and trace drive
// a PageCache with a CpuSlotPool and one with a DevicePageCache; per frame the bookkeeping
// (reports, transfer lists, host tables) must be identical, the device index table must
// equal the host one, and a reader kernel that runs on its own stream without any host
// synchronisation between frames (waiting only on the cache's events) must see exactly the
// frame's pages: its checksums over the frame's page set equal the CPU's. Slot texels are
// compared at the end. Also: out-of-memory at start-up gives a smaller cache and a message.
#include "cuda/cache/page_cache.cuh"

#include <atomic>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "tests/cuda/gpu_test_support.h"
#include "bench/cache/synthetic_light_field.h"
#include "vtklfc/core/cache/frame_driver.h"
#include "vtklfc/core/trace/trace_generate.h"

namespace lfc {
namespace {

struct Case {
  std::string strategy;
  Budget budget;
  std::uint64_t staging_pages;  ///< staging ring size in pages (small: wraps and waits)
  int staging_threads = 1;
  std::uint64_t flush_pages = 0;  ///< flush every this many pages (0: at publish)
};

void run_against_cpu(const Case& c, const SyntheticSphereLightField& lf, const Trace& trace,
                     std::int32_t slots) {
  SCOPED_TRACE(c.strategy + " budget " + c.budget.to_string() + " ring " +
               std::to_string(c.staging_pages) + " pages, " + std::to_string(c.staging_threads) +
               " staging threads");
  const PageIndex pages = lf.layout().page_count();
  const std::uint32_t P = lf.layout().page_size();
  const std::uint64_t page_bytes = std::uint64_t(P) * P * 4;
  cuda::DeviceCacheSettings ds;
  ds.request_bytes = std::uint64_t(slots) * page_bytes;
  ds.staging_bytes = c.staging_pages * page_bytes;
  ds.staging_threads = c.staging_threads;
  ds.flush_bytes = c.flush_pages * page_bytes;
  cuda::DevicePageCache dev(pages, P, ds);
  ASSERT_EQ(dev.slot_count(), slots) << dev.message();
  PageCache host_cpu(pages, P, dev.capacity_bytes()), host_gpu(pages, P, dev.capacity_bytes());
  CpuSlotPool cpu(host_cpu, lf);
  dev.attach(host_gpu, lf);
  auto s_cpu = make_strategy(c.strategy), s_gpu = make_strategy(c.strategy);
  CacheFrameDriver d_cpu(host_cpu, lf, *s_cpu, c.budget, trace.frame_rate, &cpu);
  CacheFrameDriver d_gpu(host_gpu, lf, *s_gpu, c.budget, trace.frame_rate, &dev);

  // The readers' page lists, known in advance (the page test is deterministic), on the
  // device before the loop so that the loop itself never synchronises.
  const std::size_t frames = trace.frames.size();
  std::vector<std::vector<PageIndex>> page_sets(frames);
  std::vector<std::uint32_t> all, offset(frames + 1, 0);
  for (std::size_t f = 0; f < frames; ++f) {
    lf.pages_for_view(trace.frames[f].view, page_sets[f]);
    all.insert(all.end(), page_sets[f].begin(), page_sets[f].end());
    offset[f + 1] = std::uint32_t(all.size());
  }
  cuda::Stream render;
  cuda::DeviceBuffer<std::uint32_t> d_all(std::max<std::size_t>(1, all.size()));
  d_all.upload(all.data(), all.size(), render);
  cuda::DeviceBuffer<unsigned long long> d_sums(frames);
  d_sums.fill_bytes(0, render);
  render.synchronize();

  std::vector<unsigned long long> cpu_sums(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const TraceFrame& tf = trace.frames[f];
    const FrameReport r_cpu = d_cpu.step(tf.time_s, tf.view);
    const FrameReport r_gpu = d_gpu.step(tf.time_s, tf.view);
    ASSERT_EQ(r_gpu.loaded, r_cpu.loaded) << "frame " << f;
    ASSERT_EQ(r_gpu.evicted, r_cpu.evicted) << "frame " << f;
    ASSERT_EQ(r_gpu.missing, r_cpu.missing) << "frame " << f;
    ASSERT_EQ(r_gpu.hits, r_cpu.hits) << "frame " << f;
    ASSERT_EQ(d_gpu.last_transfers().uploads, d_cpu.last_transfers().uploads) << "frame " << f;
    ASSERT_EQ(d_gpu.last_transfers().evictions, d_cpu.last_transfers().evictions) << "frame " << f;
    ASSERT_EQ(host_gpu.index_table(), host_cpu.index_table()) << "frame " << f;
    ASSERT_EQ(d_gpu.current_pages(), page_sets[f]) << "frame " << f;
    dev.publish();
    // The reader: waits for the frame's uploads on the device, reads the frame's pages.
    dev.wait_ready(render);
    cuda::checksum_pages(dev.view(), page_bytes, d_all.data() + offset[f],
                         offset[f + 1] - offset[f], d_sums.data() + f, render);
    dev.reader_enqueued(render, d_gpu.current_pages());
    cpu_sums[f] = cuda::checksum_pages_host(cpu.view(), page_bytes, page_sets[f].data(),
                                            std::uint32_t(page_sets[f].size()));
    if (f % 25 == 24) {
      ASSERT_EQ(dev.download_table(), host_gpu.index_table()) << "frame " << f;
    }
  }
  std::vector<unsigned long long> gpu_sums(frames);
  d_sums.download(gpu_sums.data(), frames, render);
  render.synchronize();
  for (std::size_t f = 0; f < frames; ++f)
    ASSERT_EQ(gpu_sums[f], cpu_sums[f]) << "reader of frame " << f << " saw another state";
  ASSERT_EQ(dev.download_table(), host_gpu.index_table());
  host_gpu.check_invariants();
  std::vector<std::uint8_t> texels(page_bytes);
  std::uint32_t resident = 0;
  for (std::int32_t s = 0; s < host_gpu.slot_count(); ++s) {
    if (!host_gpu.slot_resident(s)) continue;
    ++resident;
    dev.download_slot(s, texels.data());
    ASSERT_EQ(0, std::memcmp(texels.data(), cpu.slot_texels(s), page_bytes))
        << "slot " << s << " page " << host_gpu.slot_page(s);
  }
  EXPECT_GT(resident, 0u);
  const cuda::DeviceCacheStats& st = dev.stats();
  EXPECT_GT(st.pages_uploaded, 0u);
  std::printf("    %s: %llu flushes, %llu copies, %llu reader waits, %llu staging waits\n",
              c.strategy.c_str(), (unsigned long long)st.flushes, (unsigned long long)st.copies,
              (unsigned long long)st.reader_waits, (unsigned long long)st.staging_waits);
}

TEST(CudaPageCache, BookkeepingAndReadersMatchCpuBackendOverATrace) {
  LFC_REQUIRE_GPU();
  SyntheticSphereSpec spec;
  spec.cameras = 200;
  spec.width = 256;
  spec.page_size = 32;  // 64 pages per camera, 4 KB each
  const SyntheticSphereLightField lf(spec);
  TraceSpec ts;
  ts.kind = "session";
  ts.frames = 120;
  ts.seed = 3;
  ts.start.aperture = 1.5;
  const Trace trace = generate_trace(ts);
  const std::vector<Case> cases = {
      {"on-demand", Budget::pages(96), 1024},
      {"lru", Budget::pages(48), 1024},
      {"perspective-dr", Budget::pages(64), 1024},
      {"probability", Budget::pages(64), 1024},
      {"probability", Budget::pages(64), 5},  // the ring wraps every few pages
      {"lru", Budget::bytes(40 * 4096), 3},
      {"probability", Budget::pages(64), 1024, 4, 7},  // parallel staging, 7-page flushes
      {"on-demand", Budget::pages(96), 20, 3, 0}};
  for (const Case& c : cases) run_against_cpu(c, lf, trace, 600);
}

// The synthetic light field, with a read that fails on request (the n-th read from now).
class FailingSource : public PageSource {
 public:
  explicit FailingSource(const SyntheticSphereLightField& lf) : lf_(lf) {}
  const PageLayout& layout() const override { return lf_.layout(); }
  bool page_is_empty(PageIndex p) const override { return lf_.page_is_empty(p); }
  void read_page(PageIndex p, std::uint8_t* dst) const override {
    if (countdown_.fetch_sub(1) == 1) throw Error("page " + std::to_string(p) + " unreadable");
    lf_.read_page(p, dst);
  }
  void fail_on_read(int n) { countdown_.store(n); }

 private:
  const SyntheticSphereLightField& lf_;
  mutable std::atomic<int> countdown_{0};
};

TEST(CudaPageCache, FailedReadLeavesDeviceAndHostTablesInAgreement) {
  LFC_REQUIRE_GPU();
  SyntheticSphereSpec spec;
  spec.cameras = 120;
  spec.width = 128;
  spec.page_size = 16;  // 64 pages per camera, 1 KB each
  const SyntheticSphereLightField lf(spec);
  FailingSource src_gpu(lf), src_cpu(lf);
  const PageIndex pages = lf.layout().page_count();
  const std::uint64_t page_bytes = 16 * 16 * 4;
  TraceSpec ts;
  ts.kind = "orbit";
  ts.frames = 30;
  ts.start.aperture = 1.0;
  const Trace trace = generate_trace(ts);
  for (const std::uint64_t flush_pages : {std::uint64_t(0), std::uint64_t(2)}) {
    SCOPED_TRACE("flush every " + std::to_string(flush_pages) + " pages");
    cuda::DeviceCacheSettings ds;
    ds.request_bytes = 300 * page_bytes;
    ds.staging_bytes = 64 * page_bytes;
    ds.flush_bytes = flush_pages * page_bytes;  // 2: the failing call has flushed pages
    cuda::DevicePageCache dev(pages, 16, ds);
    PageCache host_gpu(pages, 16, dev.capacity_bytes()), host_cpu(pages, 16, dev.capacity_bytes());
    dev.attach(host_gpu, src_gpu);
    CpuSlotPool cpu(host_cpu, src_cpu);
    auto s_gpu = make_strategy("lru"), s_cpu = make_strategy("lru");
    CacheFrameDriver d_gpu(host_gpu, lf, *s_gpu, Budget::pages(24), 25.0, &dev);
    CacheFrameDriver d_cpu(host_cpu, lf, *s_cpu, Budget::pages(24), 25.0, &cpu);
    int failures = 0;
    for (std::size_t f = 0; f < trace.frames.size(); ++f) {
      const TraceFrame& tf = trace.frames[f];
      if (f % 7 == 3) {  // the 5th read of this frame fails, in both backends
        src_gpu.fail_on_read(5);
        src_cpu.fail_on_read(5);
      }
      bool threw_gpu = false, threw_cpu = false;
      try {
        d_gpu.step(tf.time_s, tf.view);
      } catch (const Error&) {
        threw_gpu = true;
      }
      try {
        d_cpu.step(tf.time_s, tf.view);
      } catch (const Error&) {
        threw_cpu = true;
      }
      src_gpu.fail_on_read(0);
      src_cpu.fail_on_read(0);
      ASSERT_EQ(threw_gpu, threw_cpu) << "frame " << f;
      failures += threw_gpu;
      host_gpu.check_invariants();
      ASSERT_EQ(host_gpu.index_table(), host_cpu.index_table()) << "frame " << f;
      dev.publish();
      ASSERT_EQ(dev.download_table(), host_gpu.index_table()) << "frame " << f;
    }
    EXPECT_GT(failures, 0);
    std::vector<std::uint8_t> texels(page_bytes);
    for (std::int32_t s = 0; s < host_gpu.slot_count(); ++s) {
      if (!host_gpu.slot_resident(s)) continue;
      dev.download_slot(s, texels.data());
      ASSERT_EQ(0, std::memcmp(texels.data(), cpu.slot_texels(s), page_bytes)) << "slot " << s;
    }
  }
}

TEST(CudaPageCache, OutOfMemoryAtStartUpGivesSmallerCacheAndMessage) {
  LFC_REQUIRE_GPU();
  std::size_t free_bytes = 0, total = 0;
  cuda::device_memory_info(free_bytes, total);
  const std::uint32_t P = 512;  // 1 MiB pages
  const std::uint64_t page_bytes = std::uint64_t(P) * P * 4;
  const PageIndex pages = PageIndex(std::min<std::uint64_t>(4 * total / page_bytes, 1u << 30));
  cuda::DeviceCacheSettings ds;
  ds.request_bytes = 4 * std::uint64_t(total);  // more than the card has
  ds.staging_bytes = 8 * page_bytes;
  cuda::DevicePageCache dev(pages, P, ds);
  EXPECT_TRUE(dev.reduced());
  EXPECT_GT(dev.slot_count(), 0);
  EXPECT_LT(dev.capacity_bytes(), std::uint64_t(total));
  EXPECT_NE(dev.message().find("smaller"), std::string::npos) << dev.message();
  EXPECT_NE(dev.message().find("out of memory"), std::string::npos) << dev.message();
  // The device is still usable after the refused allocation.
  cuda::DeviceBuffer<int> probe(16);
  EXPECT_EQ(probe.size(), 16u);
}

TEST(CudaPageCache, FractionOfFreeMemoryAndCaps) {
  LFC_REQUIRE_GPU();
  cuda::DeviceCacheSettings ds;
  ds.free_memory_fraction = 0.01;
  ds.max_bytes = 64ull << 20;
  cuda::DevicePageCache capped(1u << 20, 64, ds);  // 16 KB pages
  EXPECT_EQ(capped.capacity_bytes(), 64ull << 20);
  EXPECT_FALSE(capped.reduced());
  cuda::DevicePageCache few(10, 64, ds);  // never more slots than pages
  EXPECT_EQ(few.slot_count(), 10);
  ds.free_memory_fraction = 0.0;
  EXPECT_THROW(cuda::DevicePageCache(10, 64, ds), Error);
  ds.free_memory_fraction = 0.5;
  ds.max_bytes = 100;  // less than one page
  EXPECT_THROW(cuda::DevicePageCache(10, 64, ds), Error);
}

TEST(CudaPageCache, RejectsMisuse) {
  LFC_REQUIRE_GPU();
  SyntheticSphereSpec spec;
  spec.cameras = 20;
  spec.width = 64;
  spec.page_size = 16;
  const SyntheticSphereLightField lf(spec);
  const PageIndex pages = lf.layout().page_count();
  cuda::DeviceCacheSettings ds;
  ds.request_bytes = 50 * 16 * 16 * 4;
  cuda::DevicePageCache dev(pages, 16, ds);
  EXPECT_THROW(dev.publish(), Error);  // not attached
  PageCache wrong_size(pages, 32, 1u << 20);
  EXPECT_THROW(dev.attach(wrong_size, lf), Error);
  PageCache too_big(pages, 16, 1u << 24);
  EXPECT_THROW(dev.attach(too_big, lf), Error);
  PageCache ok(pages, 16, dev.capacity_bytes());
  dev.attach(ok, lf);
  // An upload of a page that is not LOADING into that slot.
  const SlotAssignment bogus{0, 0};
  EXPECT_THROW(dev.upload(&bogus, 1), Error);
  // Frames must be published before the next one starts.
  auto strategy = make_strategy("lru");
  CacheFrameDriver driver(ok, lf, *strategy, Budget::pages(10), 25.0, &dev);
  ViewParams v;
  driver.step(0.0, v);
  v.azimuth_deg += 40.0;
  EXPECT_THROW(driver.step(0.04, v), Error);
}

}  // namespace
}  // namespace lfc
