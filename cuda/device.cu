#include "cuda/device.cuh"

#include <sstream>

namespace lfc::cuda {

int device_count() {
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky "driver insufficient" error
    return 0;
  }
  return n;
}

std::string device_summary() {
  if (device_count() == 0) return "no CUDA device";
  cudaDeviceProp p{};
  LFC_CUDA_CHECK(cudaGetDeviceProperties(&p, 0));
  std::ostringstream out;
  out << p.name << " (sm_" << p.major << p.minor << ", " << (p.totalGlobalMem >> 20) << " MiB, "
      << p.multiProcessorCount << " SMs, L2 " << (p.l2CacheSize >> 20) << " MiB)";
  return out.str();
}

void throw_cuda_error(cudaError_t err, const char* expr, const char* file, int line) {
  std::ostringstream out;
  out << "CUDA error " << cudaGetErrorName(err) << " (" << cudaGetErrorString(err) << ") in "
      << expr << " at " << file << ":" << line;
  throw Error(out.str());
}

}  // namespace lfc::cuda
