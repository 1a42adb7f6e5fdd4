// Ctrl-C (SIGINT) and SIGTERM as a request to stop: long commands poll g_interrupted and
// end by lfc::Cancelled, so that destructors remove temporary files and nothing half
// written is left beside the target. A second signal kills as usual (the handler puts the
// default back), for work that does not poll.
#pragma once

#include <atomic>
#include <csignal>

namespace lfcvr::vtkcli {

inline std::atomic<bool> g_interrupted{false};
extern "C" inline void lfcvr_on_interrupt(int signal) {
  g_interrupted = true;
  std::signal(signal, SIG_DFL);
}

// Installs the handler for SIGINT and SIGTERM for its lifetime.
struct InterruptGuard {
  void (*old_int)(int) = nullptr;
  void (*old_term)(int) = nullptr;
  InterruptGuard() {
    g_interrupted = false;
    old_int = std::signal(SIGINT, lfcvr_on_interrupt);
    old_term = std::signal(SIGTERM, lfcvr_on_interrupt);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

}  // namespace lfcvr::vtkcli
