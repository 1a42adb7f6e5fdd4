// Ctrl-C (SIGINT) and SIGTERM as a request to stop: long commands poll g_interrupted and
// end by lfc::Cancelled, so that destructors remove temporary files and nothing half
// written is left beside the target. A repeated signal more than a second after the first
// kills as usual, for work that does not poll; closer repeats are the same request
// (timeout(1) signals the command and then its whole process group).
#pragma once

#include <time.h>

#include <atomic>
#include <csignal>

namespace lfcvr {

inline std::atomic<bool> g_interrupted{false};
inline std::atomic<long long> g_interrupted_at_ns{0};

extern "C" inline void lfcvr_on_interrupt(int signal) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
  const long long ns = now.tv_sec * 1000000000LL + now.tv_nsec;
  // The time before the flag: a handler for the other signal, running in between, then
  // never compares with a stale time.
  if (!g_interrupted) {
    g_interrupted_at_ns = ns;
    g_interrupted = true;
  } else if (ns - g_interrupted_at_ns > 1000000000LL) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
}

// Installs the handler for SIGINT and SIGTERM for its lifetime.
struct InterruptGuard {
  void (*old_int)(int) = nullptr;
  void (*old_term)(int) = nullptr;
  InterruptGuard() {
    g_interrupted = false;
    old_int = std::signal(SIGINT, lfcvr_on_interrupt);
    old_term = std::signal(SIGTERM, lfcvr_on_interrupt);
    // A signal the caller ignores (a shell's background job ignores SIGINT, nohup SIGHUP)
    // stays ignored.
    if (old_int == SIG_IGN) std::signal(SIGINT, SIG_IGN);
    if (old_term == SIG_IGN) std::signal(SIGTERM, SIG_IGN);
  }
  ~InterruptGuard() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

}  // namespace lfcvr
