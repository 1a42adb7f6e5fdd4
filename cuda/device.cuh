// CUDA device discovery and error checking for lfc::cuda. A machine without a usable GPU
// (no device, or a driver too old for this toolkit) reports zero devices, never throws.
#pragma once

#include <string>

#include <cuda_runtime.h>

#include "vtklfc/core/error.h"

namespace lfc::cuda {

/// Number of usable CUDA devices; 0 when the runtime cannot talk to a driver.
int device_count();
/// One line naming device 0: name, compute capability, memory, SMs.
std::string device_summary();

/// Throws lfc::Error with file, line, expression and CUDA's error string.
[[noreturn]] void throw_cuda_error(cudaError_t err, const char* expr, const char* file, int line);

}  // namespace lfc::cuda

#define LFC_CUDA_CHECK(expr)                                                   \
  do {                                                                         \
    cudaError_t lfc_cuda_err_ = (expr);                                        \
    if (lfc_cuda_err_ != cudaSuccess)                                          \
      ::lfc::cuda::throw_cuda_error(lfc_cuda_err_, #expr, __FILE__, __LINE__); \
  } while (0)

/// Checks the last launch (configuration errors) without synchronising.
#define LFC_CUDA_CHECK_LAUNCH() LFC_CUDA_CHECK(cudaGetLastError())
