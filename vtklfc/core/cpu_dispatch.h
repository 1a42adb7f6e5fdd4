// LFC_CPU_CLONES: compile a hot CPU function twice, for the baseline x86-64 ISA and for
// x86-64-v3 (AVX2 + FMA), and pick one at load time. Shared per-pixel bodies inlined into
// such a function then use the FMA instruction for std::fma (a libm call otherwise) and
// wider vectors, without changing results: fma is correctly rounded either way, and the
// build turns off implicit contraction (-ffp-contract=off, cmake/LfcHelpers.cmake). GCC on
// x86-64 Linux only; elsewhere the macro is empty. ThreadSanitizer builds crash at start-up
// in the clones' ifunc resolvers: add -DLFC_NO_CPU_CLONES to them.
#pragma once

#include "vtklfc/core/host_device.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__) && \
    !defined(LFC_NO_CPU_CLONES) && !LFC_CUDA_COMPILER
#define LFC_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define LFC_CPU_CLONES
#endif

/// Inline every call inside the function (recursively), so that the bodies it calls are
/// compiled for each LFC_CPU_CLONES target rather than called out of line.
#if defined(__GNUC__) && !LFC_CUDA_COMPILER
#define LFC_FLATTEN __attribute__((flatten))
#else
#define LFC_FLATTEN
#endif
