// lfc_bench_zstack_read STACK [THREADS]: reads a stack with lfc::io::read_stack (the
// parallel decode straight into the volume) and prints the time, the rate and a checksum,
// so that its whole-process time and peak memory can be set beside another reader's
// (docs/io.md compares with tifffile.imread). THREADS 0 (default) = the reader's choice.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "vtklfc/core/error.h"
#include "vtklfc/io/zstack_reader.h"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s STACK [THREADS]\n", argv[0]);
    return 2;
  }
  lfc::io::ReadOptions options;
  if (argc == 3) options.threads = std::atoi(argv[2]);
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const lfc::VolumePtr v = lfc::io::read_stack(argv[1], options);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // A checksum over every 4 KiB, so the volume is really there and not optimised away.
    const auto* p = static_cast<const unsigned char*>(v->data());
    unsigned long long sum = 0;
    for (std::size_t i = 0; i < v->bytes(); i += 4096) sum += p[i];
    std::printf("read %s: %lld x %lld x %lld %s, %.3f s, %.2f GB/s, checksum %llu\n", argv[1],
                static_cast<long long>(v->grid().nx), static_cast<long long>(v->grid().ny),
                static_cast<long long>(v->grid().nz), lfc::to_string(v->type()), s,
                double(v->bytes()) / s / 1e9, sum);
  } catch (const lfc::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
