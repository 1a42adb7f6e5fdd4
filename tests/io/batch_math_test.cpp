// batch_math: the vectorised functions agree with libm within libmvec's documented 4 ulp
// over the ranges the sample generator uses, at every array length (the tail is padded).
#include "vtklfc/io/batch_math.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace lfc::io::batch {
namespace {

// Distance in units in the last place between two finite doubles of the same sign.
std::int64_t ulps(double a, double b) {
  if (a == b) return 0;
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, 8);
  std::memcpy(&ib, &b, 8);
  if ((ia < 0) != (ib < 0)) return std::abs(ia & INT64_MAX) + std::abs(ib & INT64_MAX);
  return std::abs(ia - ib);
}

using Fn = void (*)(const double*, double*, std::size_t);

std::int64_t worst_ulps(Fn fast, Fn ref, double lo, double hi, std::size_t n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> x(n), a(n), b(n);
  for (double& v : x) v = u(rng);
  fast(x.data(), a.data(), n);
  ref(x.data(), b.data(), n);
  std::int64_t worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_TRUE(std::isfinite(a[i])) << "x = " << x[i];
    worst = std::max(worst, ulps(a[i], b[i]));
  }
  return worst;
}

TEST(BatchMath, VectorisedFunctionsStayWithinFourUlpOfLibm) {
  if (!vectorised()) GTEST_SKIP() << "no AVX2 or no libmvec: the batch functions are libm";
  const std::size_t n = 200000;
  EXPECT_LE(worst_ulps(exp, reference::exp, -700.0, 0.0, n), 4);
  EXPECT_LE(worst_ulps(exp, reference::exp, -15.0, 0.0, n), 4);
  EXPECT_LE(worst_ulps(log, reference::log, 1e-300, 1.0, n), 4);
  EXPECT_LE(worst_ulps(log, reference::log, 1e-6, 1.0, n), 4);
  EXPECT_LE(worst_ulps(sin, reference::sin, 0.0, 6.283185307179586, n), 4);
  EXPECT_LE(worst_ulps(cos, reference::cos, 0.0, 6.283185307179586, n), 4);
  EXPECT_LE(worst_ulps(erf, reference::erf, -7.0, 7.0, n), 4);
}

TEST(BatchMath, EveryLengthIsComputedInPlaceAndWhole) {
  for (std::size_t n = 0; n <= 9; ++n) {
    std::vector<double> x(n + 1, -1.0), y(n + 1, 42.0);
    for (std::size_t i = 0; i < n; ++i) x[i] = -0.25 * double(i);
    exp(x.data(), y.data(), n);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(y[i], std::exp(x[i]), 1e-15) << n;
    EXPECT_EQ(y[n], 42.0) << "wrote past the end, n = " << n;
    std::vector<double> same = x;
    log(same.data(), same.data(), 0);
    erf(same.data(), same.data(), n);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(same[i], std::erf(x[i]), 1e-15) << n;
  }
}

TEST(BatchMath, ExactValuesStayExact) {
  const double x[] = {0.0, 0.0, 0.0, 0.0, 0.0};
  double y[5];
  exp(x, y, 5);
  for (double v : y) EXPECT_EQ(v, 1.0);
  erf(x, y, 5);
  for (double v : y) EXPECT_EQ(v, 0.0);
  const double big[] = {6.0, -6.0, 30.0, -30.0};
  erf(big, y, 4);
  EXPECT_EQ(y[0], 1.0);
  EXPECT_EQ(y[1], -1.0);
  EXPECT_EQ(y[2], 1.0);
  EXPECT_EQ(y[3], -1.0);
  const double one[] = {1.0};
  log(one, y, 1);
  EXPECT_EQ(y[0], 0.0);
}

}  // namespace
}  // namespace lfc::io::batch
