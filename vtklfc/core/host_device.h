// LFC_HOST_DEVICE marks functions that nvcc compiles for host and device and g++ for host.
// Per-pixel and per-page maths is written once with it (no STL containers, exceptions or
// virtual calls inside), so the CPU reference and the CUDA kernels run the same body.
#pragma once

#if defined(__CUDACC__)
#define LFC_HOST_DEVICE __host__ __device__
#define LFC_INLINE __forceinline__
#else
#define LFC_HOST_DEVICE
#define LFC_INLINE inline
#endif
