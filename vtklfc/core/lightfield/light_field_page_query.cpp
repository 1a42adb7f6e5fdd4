#include "vtklfc/core/lightfield/light_field_page_query.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <thread>

#include "vtklfc/core/error.h"
#include "vtklfc/core/lightfield/page_testing.h"
#include "vtklfc/core/lightfield/render_params.h"

namespace lfc {

/// Worker threads that run the items of one batch at a time, with the caller.
class LightFieldPageQuery::Pool {
 public:
  explicit Pool(int workers) : workers_(workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { loop(); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  /// task(i) for every i < n, on the workers and the calling thread; rethrows the first
  /// exception a task threw once every worker is done with the batch.
  void run(std::size_t n, const std::function<void(std::size_t)>& task) {
    {
      std::lock_guard<std::mutex> lock(m_);
      task_ = &task;
      n_ = n;
      next_.store(0);
      error_ = nullptr;
      busy_ = workers_;
      ++batch_;
    }
    wake_.notify_all();
    work();
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [&] { return busy_ == 0; });
    task_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void work() {
    for (;;) {
      const std::size_t i = next_.fetch_add(1);
      if (i >= n_) return;
      try {
        (*task_)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  void loop() {
    std::uint64_t seen = 0;
    std::unique_lock<std::mutex> lock(m_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || batch_ != seen; });
      if (stop_) return;
      seen = batch_;
      lock.unlock();
      work();
      lock.lock();
      if (--busy_ == 0) done_.notify_one();
    }
  }

  const int workers_;
  std::vector<std::thread> threads_;
  std::mutex m_;
  std::condition_variable wake_, done_;
  bool stop_ = false;
  std::uint64_t batch_ = 0;
  int busy_ = 0;
  const std::function<void(std::size_t)>* task_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};
  std::exception_ptr error_;
};

LightFieldPageQuery::LightFieldPageQuery(const LightField& lf, int width, int height,
                                         std::uint32_t tile_size, int threads)
    : lf_(lf), width_(width), height_(height), tile_size_(tile_size) {
  LFC_CHECK_MSG(width > 0 && height > 0, "viewport " << width << " x " << height);
  LFC_CHECK_MSG(tile_size >= 1, "tile size " << tile_size);
  LFC_CHECK_MSG(threads >= 0 && threads <= 1024, "page-testing threads " << threads);
  threads_ = threads > 0 ? threads
                         : std::clamp(int(std::thread::hardware_concurrency()), 1, kMaxAutoThreads);
}

LightFieldPageQuery::~LightFieldPageQuery() = default;

void LightFieldPageQuery::pages_for_view(const ViewParams& view,
                                         std::vector<PageIndex>& out) const {
  thread_local PageTester tester;
  tester.run(lf_, make_render_params(view, lf_, width_, height_), tile_size_, out);
}

void LightFieldPageQuery::pages_for_views(const ViewParams* views, std::size_t n,
                                          std::vector<PageIndex>* outs) const {
  std::unique_lock<std::mutex> lock(pool_mutex_, std::defer_lock);
  if (threads_ <= 1 || n <= 1 || !lock.try_lock()) {
    ViewPageQuery::pages_for_views(views, n, outs);
    return;
  }
  if (!pool_) pool_ = std::make_unique<Pool>(threads_ - 1);
  pool_->run(n, [&](std::size_t i) { pages_for_view(views[i], outs[i]); });
}

}  // namespace lfc
