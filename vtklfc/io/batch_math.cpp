#include "vtklfc/io/batch_math.h"

#include <cmath>

#if defined(LFC_HAVE_LIBMVEC)
#include <immintrin.h>

// glibc's AVX2 variants (x86_64 vector ABI, "d" = AVX2, 4 lanes, one vector argument).
extern "C" {
__m256d _ZGVdN4v_exp(__m256d);
__m256d _ZGVdN4v_log(__m256d);
__m256d _ZGVdN4v_sin(__m256d);
__m256d _ZGVdN4v_cos(__m256d);
__m256d _ZGVdN4v_erf(__m256d);
}
#endif

namespace lfc::io::batch {

namespace reference {
#define LFC_REFERENCE(name)                                     \
  void name(const double* x, double* y, std::size_t n) {        \
    for (std::size_t i = 0; i < n; ++i) y[i] = std::name(x[i]); \
  }
LFC_REFERENCE(exp)
LFC_REFERENCE(log)
LFC_REFERENCE(sin)
LFC_REFERENCE(cos)
LFC_REFERENCE(erf)
#undef LFC_REFERENCE
}  // namespace reference

#if defined(LFC_HAVE_LIBMVEC)
namespace {

using VectorFn = __m256d (*)(__m256d);

// Only the loads and stores need AVX; the maths is libmvec's. The tail is padded with a
// copy of the last element (a valid argument of every function) rather than zeros (log).
__attribute__((target("avx2"))) void apply(VectorFn f, const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, f(_mm256_loadu_pd(x + i)));
  if (i < n) {
    alignas(32) double in[4], out[4];
    for (std::size_t k = 0; k < 4; ++k) in[k] = x[i + k < n ? i + k : n - 1];
    _mm256_store_pd(out, f(_mm256_load_pd(in)));
    for (std::size_t k = 0; i + k < n; ++k) y[i + k] = out[k];
  }
}

bool avx2() {
  static const bool has = (__builtin_cpu_init(), __builtin_cpu_supports("avx2"));
  return has;
}

}  // namespace

bool vectorised() {
  return avx2();
}

#define LFC_BATCH(name)                                  \
  void name(const double* x, double* y, std::size_t n) { \
    if (avx2())                                          \
      apply(_ZGVdN4v_##name, x, y, n);                   \
    else                                                 \
      reference::name(x, y, n);                          \
  }
#else
bool vectorised() {
  return false;
}

#define LFC_BATCH(name)                                  \
  void name(const double* x, double* y, std::size_t n) { \
    reference::name(x, y, n);                            \
  }
#endif

LFC_BATCH(exp)
LFC_BATCH(log)
LFC_BATCH(sin)
LFC_BATCH(cos)
LFC_BATCH(erf)
#undef LFC_BATCH

}  // namespace lfc::io::batch
