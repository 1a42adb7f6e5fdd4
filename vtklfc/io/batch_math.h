// Transcendental functions over arrays, for generators whose per-element work is a few libm
// calls: glibc's vector math library (libmvec, four doubles per AVX2 instruction, within 4
// ulp of libm) where the CPU has AVX2, libm elsewhere. Results may differ from libm's in
// the last bits, never more (tests/io/batch_math_test.cpp measures the gap).
#pragma once

#include <cstddef>

namespace lfc::io::batch {

/// y[i] = f(x[i]) for i < n; x and y may be the same array.
void exp(const double* x, double* y, std::size_t n);
void log(const double* x, double* y, std::size_t n);
void sin(const double* x, double* y, std::size_t n);
void cos(const double* x, double* y, std::size_t n);
void erf(const double* x, double* y, std::size_t n);

/// Whether the functions above run on libmvec (AVX2 CPU, glibc with libmvec).
bool vectorised();

/// libm element by element: the reference the tests compare the vectorised path with.
namespace reference {
void exp(const double* x, double* y, std::size_t n);
void log(const double* x, double* y, std::size_t n);
void sin(const double* x, double* y, std::size_t n);
void cos(const double* x, double* y, std::size_t n);
void erf(const double* x, double* y, std::size_t n);
}  // namespace reference

}  // namespace lfc::io::batch
