// libFuzzer target for the z-stack reader: each input is a TIFF file's bytes, read through
// an in-memory file (memfd) as lfcvr reads a stack. Any crash, sanitizer report, leak,
// timeout or memory blow-up is a finding; an lfc::Error is the expected answer to junk.
// Build with -DLFC_BUILD_FUZZERS=ON under clang (tests/fuzz/README.md), run e.g.
//   build-fuzz/tests/fuzz/zstack_fuzzer -max_total_time=300 -rss_limit_mb=400 -timeout=2 \
//       findings/ tests/io/fixtures/fuzz
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = ::memfd_create("zstack_fuzz", MFD_CLOEXEC);
  if (fd < 0) return 0;
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n <= 0) break;
    done += std::size_t(n);
  }
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  lfc::io::ReadOptions options;
  options.memory_limit = std::uint64_t(256) << 20;
  options.threads = 1;  // libFuzzer's own accounting is per process; keep it simple
  try {
    lfc::io::StackReader reader(path, options);
    reader.read_all();
  } catch (const lfc::Error&) {
  } catch (const lfc::Cancelled&) {
  }
  ::close(fd);
  return 0;
}
