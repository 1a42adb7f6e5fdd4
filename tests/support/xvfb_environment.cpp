#include "tests/support/xvfb_environment.h"

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

namespace lfc::testing {

namespace {

constexpr int kStartTimeoutMs = 20000;

/// Reads the display number Xvfb writes to -displayfd (digits then '\n'); -1 on timeout
/// or when the server exits first.
int read_display_number(int fd) {
  std::string text;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(kStartTimeoutMs);
  while (text.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return -1;
    pollfd p{fd, POLLIN, 0};
    const int r = poll(&p, 1, int(left));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return -1;
    char buf[32];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) return -1;  // EOF: the server exited
    text.append(buf, std::size_t(n));
  }
  return std::atoi(text.c_str());
}

bool socket_exists(int display) {
  struct stat st;
  const std::string path = "/tmp/.X11-unix/X" + std::to_string(display);
  return stat(path.c_str(), &st) == 0;
}

}  // namespace

void XvfbEnvironment::SetUp() {
  if (const char* d = std::getenv("DISPLAY"); d && *d) {
    display_ = d;
    std::printf("[ xvfb     ] using DISPLAY=%s\n", d);
    return;
  }
  // The write end stays open across exec for Xvfb; everything the child needs is prepared
  // before fork, so the child only makes async-signal-safe calls.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0) << "pipe: " << std::strerror(errno);
  fcntl(fds[0], F_SETFD, FD_CLOEXEC);
  const std::string fd_arg = std::to_string(fds[1]);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0) << "fork: " << std::strerror(errno);
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // die with the test process
    if (getppid() != parent) _exit(127);
    const int devnull = open("/dev/null", O_WRONLY);
    if (devnull >= 0) {
      dup2(devnull, STDOUT_FILENO);
      dup2(devnull, STDERR_FILENO);
    }
    execlp("Xvfb", "Xvfb", "-displayfd", fd_arg.c_str(), "-screen", "0", "1280x1024x24",
           "-nolisten", "tcp", "-noreset", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  pid_ = pid;
  const int number = read_display_number(fds[0]);
  close(fds[0]);
  if (number < 0) {
    int status = 0;
    const bool exited = waitpid(pid_, &status, WNOHANG) == pid_;
    if (!exited) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
    pid_ = -1;
    FAIL() << "Xvfb did not start (is the xvfb package installed? "
           << (exited ? "it exited" : "no display number within 20 s") << ")";
  }
  // -displayfd reports once the server listens; the socket check is belt and braces.
  for (int i = 0; i < 200 && !socket_exists(number); ++i) usleep(10000);
  display_ = ":" + std::to_string(number);
  setenv("DISPLAY", display_.c_str(), 1);
  std::printf("[ xvfb     ] started Xvfb on %s (pid %d)\n", display_.c_str(), int(pid_));
}

void XvfbEnvironment::TearDown() {
  if (pid_ <= 0) return;
  kill(pid_, SIGTERM);
  int status = 0;
  for (int i = 0; i < 300; ++i) {
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      break;
    }
    usleep(10000);
  }
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  unsetenv("DISPLAY");
}

namespace {
// Registered for every test executable this file is linked into.
[[maybe_unused]] ::testing::Environment* const kXvfb =
    ::testing::AddGlobalTestEnvironment(new XvfbEnvironment);
}  // namespace

}  // namespace lfc::testing
