// What shared host/device code needs to know about where it is compiled, in one place.
// LFC_HOST_DEVICE marks functions that nvcc compiles for host and device and g++ for host.
// Per-pixel and per-page maths is written once with it (no STL containers, exceptions or
// virtual calls inside), so the CPU reference and the CUDA kernels run the same body.
//   LFC_CUDA_COMPILER  1 whenever nvcc compiles the file (its host and device passes), else 0
//   LFC_GPU_CODE       1 in nvcc's device pass only: `#if LFC_GPU_CODE` picks a device
//                      intrinsic inside an LFC_HOST_DEVICE body (never test __CUDA_ARCH__)
//   LFC_UNROLL         before a loop of constant trip count whose arrays must stay in
//                      registers on the device (nvcc's #pragma unroll; nothing for g++)
//   LFC_DCHECK(expr)   a debug check for shared bodies: on the host it throws lfc::Error
//                      (file, line, expression), on the device it prints them and traps;
//                      compiled only when LFC_DCHECKS is 1 (default: builds without
//                      NDEBUG), and then expr is not evaluated at all.
#pragma once

#if defined(__CUDACC__)
#define LFC_CUDA_COMPILER 1
#define LFC_HOST_DEVICE __host__ __device__
#define LFC_INLINE __forceinline__
#define LFC_UNROLL _Pragma("unroll")
#else
#define LFC_CUDA_COMPILER 0
#define LFC_HOST_DEVICE
#define LFC_INLINE inline
#define LFC_UNROLL
#endif

#if defined(__CUDA_ARCH__)
#define LFC_GPU_CODE 1
#else
#define LFC_GPU_CODE 0
#endif

#ifndef LFC_DCHECKS
#ifdef NDEBUG
#define LFC_DCHECKS 0
#else
#define LFC_DCHECKS 1
#endif
#endif

#if LFC_DCHECKS && LFC_GPU_CODE
#include <cstdio>
#define LFC_DCHECK(expr)                                                                  \
  do {                                                                                    \
    if (!(expr)) {                                                                        \
      printf("%s:%d: LFC_DCHECK(%s) failed (block %d, thread %d)\n", __FILE__, __LINE__, \
             #expr, int(blockIdx.x), int(threadIdx.x));                                  \
      __trap();                                                                           \
    }                                                                                     \
  } while (0)
#elif LFC_DCHECKS
namespace lfc::detail {
[[noreturn]] void throw_dcheck_failure(const char* expr, const char* file, int line);
}  // namespace lfc::detail
#define LFC_DCHECK(expr)                                                 \
  do {                                                                   \
    if (!(expr)) ::lfc::detail::throw_dcheck_failure(#expr, __FILE__, __LINE__); \
  } while (0)
#else
#define LFC_DCHECK(expr) \
  do {                   \
  } while (0)
#endif
