#include "vtklfc/core/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace lfc {
namespace {

TEST(WorkerPool, RunsEveryIndexOnceOnAnyThreadCount) {
  for (const int threads : {1, 2, 5}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (const std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(3), std::size_t(257)}) {
      for (int round = 0; round < 3; ++round) {  // the same workers serve every batch
        std::vector<std::atomic<int>> hits(n);
        pool.run(n, [&](std::size_t i) { hits[i].fetch_add(1); });
        for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << threads << " " << i;
      }
    }
  }
}

TEST(WorkerPool, RethrowsTheFirstErrorAfterTheOthersRan) {
  WorkerPool pool(3);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.run(100,
                        [&](std::size_t i) {
                          ran.fetch_add(1);
                          if (i % 10 == 3) throw std::runtime_error("call failed");
                        }),
               std::runtime_error);
  EXPECT_EQ(ran.load(), 100);
  // The pool is usable after an error.
  std::atomic<int> again{0};
  pool.run(10, [&](std::size_t) { again.fetch_add(1); });
  EXPECT_EQ(again.load(), 10);
}

}  // namespace
}  // namespace lfc
