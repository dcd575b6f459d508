// Sobol' points: the net properties that define them (Sobol' 1967, Niederreiter 1992) checked
// by counting points in elementary intervals, the first points against the hand-computed
// Gray-code sequence, and the sweep's scaling to the input ranges.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "engine/batch/sobol.hpp"
#include "engine/batch/sweep.hpp"
#include "engine/error.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

// True when the first 2^m points, projected on dimensions a and b, form a (t, m, 2)-net: every
// elementary interval [i 2^-p, (i+1) 2^-p) x [j 2^-q, (j+1) 2^-q) with p + q = m - t holds
// exactly 2^t points. b < 0: the one-dimensional projection (a (t, m, 1)-net).
bool is_net(const std::vector<double>& x, int d, int m, int t, int a, int b) {
  const std::size_t n = std::size_t(1) << m;
  const int k = m - t;
  for (int p = (b < 0 ? k : 0); p <= k; ++p) {
    const int q = k - p;
    std::vector<int> count(std::size_t(1) << k, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto cx = std::size_t(x[i * d + a] * double(1u << p));
      const auto cy = b < 0 ? 0 : std::size_t(x[i * d + b] * double(1u << q));
      ++count[(cx << q) | cy];
    }
    for (int c : count)
      if (c != (1 << t)) return false;
  }
  return true;
}

// The smallest t for which the 2D projection is a (t, m, 2)-net.
int t_value(const std::vector<double>& x, int d, int m, int a, int b) {
  for (int t = 0; t <= m; ++t)
    if (is_net(x, d, m, t, a, b)) return t;
  return m + 1;
}

}  // namespace

// Reference: the Gray-code Sobol' sequence by hand. Dimension 1 is van der Corput in Gray order
// (0, 1/2, 3/4, 1/4, 3/8, 7/8, 5/8, 1/8); dimension 2 (polynomial x + 1, m_1 = 1) gives
// v = 1/2, 3/4, 5/8, ... so 0, 1/2, 1/4, 3/4, 3/8, 7/8, 1/8, 5/8.
TEST(Sobol, FirstPointsByHand) {
  const std::vector<double> x = sobol_points(8, 2);
  const double d0[8] = {0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125};
  const double d1[8] = {0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(x[2 * i], d0[i]) << i;
    EXPECT_EQ(x[2 * i + 1], d1[i]) << i;
  }
}

// Every 2^k prefix is a (0, k, 1)-net in every dimension: each of the 2^k dyadic intervals
// holds exactly one point (up to 2^12 points, all 21 dimensions), scrambled or not.
TEST(Sobol, EveryDimensionIsAZeroNet) {
  const int d = kSobolMaxDimension, mmax = 12;
  for (bool scramble : {false, true}) {
    const std::vector<double> x = sobol_points(1 << mmax, d, scramble, 7);
    for (int m = 0; m <= mmax; ++m)
      for (int j = 0; j < d; ++j) EXPECT_TRUE(is_net(x, d, m, 0, j, -1)) << "dim " << j << " m " << m << " scramble " << scramble;
  }
}

// 2D projections of the first six dimensions: (t, m, 2)-nets with t at most the bound of
// Sobol's construction, t <= (e_a - 1) + (e_b - 1) for primitive polynomials of degrees e_a, e_b
// (dimensions 1 and 2: t = 0, the pair is a (0, m, 2)-net). Checked for m up to 12.
TEST(Sobol, TwoDimensionalProjectionsAreNets) {
  const int d = 6, mmax = 12;
  const std::vector<double> x = sobol_points(1 << mmax, d);
  for (int a = 0; a < d; ++a)
    for (int b = a + 1; b < d; ++b) {
      const int bound = sobol_degree(a) - 1 + sobol_degree(b) - 1;
      for (int m = 1; m <= mmax; ++m) EXPECT_LE(t_value(x, d, m, a, b), std::min(bound, m)) << a << "," << b << " m " << m;
    }
  for (int m = 1; m <= mmax; ++m) EXPECT_EQ(t_value(x, d, m, 0, 1), 0) << m;
  // a digital shift keeps the property
  const std::vector<double> s = sobol_points(1 << 10, 3, true, 42);
  EXPECT_EQ(t_value(s, 3, 10, 0, 1), 0);
  EXPECT_LE(t_value(s, 3, 10, 1, 2), 1);
}

TEST(Sobol, BadDimensionsThrow) {
  EXPECT_THROW(sobol_points(4, 0), std::invalid_argument);
  EXPECT_THROW(sobol_points(4, kSobolMaxDimension + 1), std::invalid_argument);
}

// A sweep's sobol samples lie in the input ranges and are the unit points scaled to them.
TEST(Sobol, SweepSamplesHonourTheRanges) {
  SweepDef w;
  w.sampling = Sampling::Sobol;
  w.samples = 64;
  w.inputs = {{"a", "a", -1, -1, -2, 3, 0, {}, ""}, {"b", "b", -1, -1, 10, 10.5, 0, {}, ""}};
  const auto s = sweep_samples(w);
  const auto u = sobol_points(64, 2);
  ASSERT_EQ(s.size(), 64u);
  for (int i = 0; i < 64; ++i) {
    EXPECT_GE(s[i][0], -2);
    EXPECT_LT(s[i][0], 3);
    EXPECT_GE(s[i][1], 10);
    EXPECT_LT(s[i][1], 10.5);
    EXPECT_DOUBLE_EQ(s[i][0], -2 + 5 * u[2 * i]);
    EXPECT_DOUBLE_EQ(s[i][1], 10 + 0.5 * u[2 * i + 1]);
  }
}
