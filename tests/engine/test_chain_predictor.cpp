// The chain predictor against polynomials it must reproduce exactly: a quadratic along a line of
// inputs (three past points), a straight line off a corner (secant only).
#include <gtest/gtest.h>

#include <cmath>

#include "engine/batch/chain_predictor.hpp"

using namespace tendril;

namespace {

// u(s) = (1 + 2 s - 3 s^2, 0.5 s^2), lambda(s) = 4 - s^2 at the point in(s) = p0 + s v
std::vector<double> quadratic_u(double s) { return {1 + 2 * s - 3 * s * s, 0.5 * s * s}; }
std::vector<double> quadratic_l(double s) { return {4 - s * s}; }
std::vector<double> on_line(double s) { return {0.2 + 0.3 * s, -1 + 0.1 * s}; }

}  // namespace

// Three equilibria on a line (unevenly spaced): the quadratic prediction is exact, at the next
// point and at one a little past the clamp's reach.
TEST(ChainPredictor, QuadraticAlongALineIsExact) {
  ChainPredictor p;
  for (double s : {0.0, 0.7, 1.2}) p.push(on_line(s), quadratic_u(s), quadratic_l(s));
  for (double s : {1.5, 2.1}) {
    std::vector<double> u(2), l(1);
    EXPECT_EQ(p.predict(on_line(s), u, l), 2);
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(u[i], quadratic_u(s)[i], 1e-12);
    EXPECT_NEAR(l[0], quadratic_l(s)[0], 1e-12);
  }
}

// With only two equilibria, or when the third is off the line (a serpentine turn), the secant:
// exact for a linear response, and not for the quadratic one (the test can tell them apart).
TEST(ChainPredictor, SecantWhenTheThirdPointIsOffTheLine) {
  auto lin = [](double s) { return std::vector<double>{3 - s, 2 * s}; };
  ChainPredictor p;
  p.push({5.0, 0.0}, {0.0, 0.0}, {0.0});  // off the line of the next two
  p.push(on_line(0), lin(0), {1.0});
  p.push(on_line(1), lin(1), {2.0});
  std::vector<double> u(2), l(1);
  EXPECT_EQ(p.predict(on_line(2), u, l), 1);
  EXPECT_NEAR(u[0], lin(2)[0], 1e-12);
  EXPECT_NEAR(u[1], lin(2)[1], 1e-12);
  EXPECT_NEAR(l[0], 3.0, 1e-12);

  ChainPredictor q;
  q.push(on_line(0), quadratic_u(0), quadratic_l(0));
  q.push(on_line(1), quadratic_u(1), quadratic_l(1));
  EXPECT_EQ(q.predict(on_line(2), u, l), 1);
  EXPECT_GT(std::abs(u[0] - quadratic_u(2)[0]), 1.0);  // secant error 3 s^2 terms: not exact
}

// Nothing is predicted from fewer than two equilibria, after clear(), or from a repeated input.
TEST(ChainPredictor, NoPredictionWithoutTwoDistinctPoints) {
  ChainPredictor p;
  std::vector<double> u{7, 7}, l{7};
  EXPECT_EQ(p.predict(on_line(1), u, l), 0);
  p.push(on_line(0), quadratic_u(0), quadratic_l(0));
  EXPECT_EQ(p.predict(on_line(1), u, l), 0);
  p.push(on_line(0), quadratic_u(0), quadratic_l(0));
  EXPECT_EQ(p.predict(on_line(1), u, l), 0);
  p.push(on_line(1), quadratic_u(1), quadratic_l(1));
  p.clear();
  EXPECT_EQ(p.predict(on_line(2), u, l), 0);
  EXPECT_EQ(u[0], 7);
  EXPECT_EQ(l[0], 7);
}
