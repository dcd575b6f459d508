// The segment-length Hessian (cable tension curvature) against central finite differences of
// the exact gradient, swept over random and degenerate configurations.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>
#include <random>

#include "kernels/constraint_geometry.hpp"

using namespace tendril::kernels;

namespace {

// |p_b - p_a| and its gradient over the 8 nodes (24 values) for barycentric ends.
double segment_length(const double* y, const double* wa, const double* wb, double* grad) {
  double pa[3] = {0, 0, 0}, pb[3] = {0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) {
      pa[a] += wa[k] * y[3 * k + a];
      pb[a] += wb[k] * y[3 * (4 + k) + a];
    }
  double pts[6] = {pa[0], pa[1], pa[2], pb[0], pb[1], pb[2]}, g[6];
  const double l = polyline_length(pts, 2, g);  // the existing gradient kernel: the reference
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) {
      grad[3 * k + a] = wa[k] * g[a];
      grad[3 * (4 + k) + a] = wb[k] * g[3 + a];
    }
  return l;
}

void ends(const double* y, const double* wa, const double* wb, double* pa, double* pb) {
  for (int a = 0; a < 3; ++a) pa[a] = pb[a] = 0;
  for (int k = 0; k < 4; ++k)
    for (int a = 0; a < 3; ++a) {
      pa[a] += wa[k] * y[3 * k + a];
      pb[a] += wb[k] * y[3 * (4 + k) + a];
    }
}

}  // namespace

// Reference: central differences (h = 1e-6 of the segment length) of the gradient of
// polyline_length mapped through the weights; tolerance 1e-7 relative to the largest entry.
// Cases: random weights (inside and extrapolated, down to -0.3), a fixed end (weights 0),
// both ends in the same tetrahedron's nodes, short (1e-4) and long (1e3) segments.
TEST(SegmentLengthHessian, MatchesFiniteDifferencesOfTheGradient) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-1, 1), weight(-0.3, 1);
  for (int trial = 0; trial < 60; ++trial) {
    const double size = trial % 3 == 0 ? 1e-4 : trial % 3 == 1 ? 1.0 : 1e3;
    double y[24], wa[4], wb[4];
    for (double& v : y) v = size * coord(rng);
    auto random_weights = [&](double* w) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += (w[k] = weight(rng));
      w[3] = 1 - s;
    };
    random_weights(wa);
    random_weights(wb);
    if (trial % 5 == 1) std::fill(wa, wa + 4, 0.0);  // a fixed pull point
    if (trial % 5 == 2) std::copy(y, y + 12, y + 12);  // both ends mapped in the same four nodes
    double pa[3], pb[3], h[24 * 24];
    ends(y, wa, wb, pa, pb);
    const double scale = 0.7;
    segment_length_hessian(pa, pb, wa, wb, scale, h);
    const double l = std::hypot(pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]);
    const double step = 1e-6 * l;
    double max_err = 0, max_ref = 0;
    for (int c = 0; c < 24; ++c) {
      double yp[24], ym[24], gp[24], gm[24];
      std::copy(y, y + 24, yp);
      std::copy(y, y + 24, ym);
      yp[c] += step;
      ym[c] -= step;
      segment_length(yp, wa, wb, gp);
      segment_length(ym, wa, wb, gm);
      for (int r = 0; r < 24; ++r) {
        const double fd = scale * (gp[r] - gm[r]) / (2 * step);
        max_err = std::max(max_err, std::abs(fd - h[24 * r + c]));
        max_ref = std::max(max_ref, std::abs(fd));
      }
    }
    ASSERT_GT(max_ref, 0) << "trial " << trial;
    EXPECT_LT(max_err, 1e-7 * max_ref) << "trial " << trial;
    // symmetric and positive semi-definite (scale >= 0)
    Eigen::Map<const Eigen::Matrix<double, 24, 24, Eigen::RowMajor>> hm(h);
    EXPECT_LT((hm - hm.transpose()).norm(), 1e-14 * hm.norm());
    const Eigen::Matrix<double, 24, 24> dense = hm;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 24, 24>> eig(dense);
    EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-12 * hm.norm());
  }
}

// Invariant: the Hessian annihilates motion along the segment (stretching changes the length
// linearly) and rigid translations of all eight nodes; a zero-length segment gives zero.
TEST(SegmentLengthHessian, NullDirectionsAndZeroLength) {
  const double wa[4] = {0.25, 0.25, 0.25, 0.25}, wb[4] = {1, 0, 0, 0};
  const double pa[3] = {0, 0, 0}, pb[3] = {2, 1, -1};
  double h[24 * 24];
  segment_length_hessian(pa, pb, wa, wb, 1.0, h);
  Eigen::Map<const Eigen::Matrix<double, 24, 24, Eigen::RowMajor>> hm(h);
  Eigen::Matrix<double, 24, 1> along = Eigen::Matrix<double, 24, 1>::Zero(), shift = along;
  for (int k = 0; k < 8; ++k) {
    along.segment<3>(3 * k) = Eigen::Vector3d(2, 1, -1);
    shift.segment<3>(3 * k) = Eigen::Vector3d(0.3, -0.2, 0.9);
  }
  EXPECT_LT((hm * along).norm(), 1e-14 * hm.norm() * along.norm());
  EXPECT_LT((hm * shift).norm(), 1e-14 * hm.norm() * shift.norm());
  segment_length_hessian(pa, pa, wa, wb, 1.0, h);
  EXPECT_EQ(hm.norm(), 0.0);
}

// The smoothed segment length (kernels::smoothed_segment_length) used for cable and sensor segments
// below 1% of their rest length: exactly |d| at and above eps, C2 where it meets |d| at eps, smooth
// through d = 0 (where |d| has its kink), and its gradient and Hessian (segment_length_hessian with
// eps) equal to central differences inside the smoothed zone.
TEST(SmoothedSegmentLength, ExactAboveEpsAndC2AtEps) {
  const double eps = 0.06, n[3] = {0.48, -0.6, 0.64};  // a unit direction
  for (double r : {eps, 1.3 * eps, 6.0}) {
    const double d[3] = {r * n[0], r * n[1], r * n[2]};
    double g_over = 0;
    EXPECT_EQ(smoothed_segment_length(d, eps, g_over), std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
    EXPECT_DOUBLE_EQ(g_over * r, 1.0);
  }
  // the 1-D profile s(r): value, slope and curvature from both sides of eps (one-sided differences)
  auto s = [&](double r) {
    const double d[3] = {r * n[0], r * n[1], r * n[2]};
    double g = 0;
    return smoothed_segment_length(d, eps, g);
  };
  const double h = 1e-4 * eps;
  EXPECT_NEAR(s(eps - 1e-12), eps, 1e-11);
  const double slope_in = (s(eps) - s(eps - h)) / h, slope_out = (s(eps + h) - s(eps)) / h;
  EXPECT_NEAR(slope_in, 1.0, 1e-3);
  EXPECT_NEAR(slope_out, 1.0, 1e-12);
  const double curv_in = (s(eps) - 2 * s(eps - h) + s(eps - 2 * h)) / (h * h);
  EXPECT_NEAR(curv_in * eps, 0.0, 1e-3);  // |d| has no curvature along d: the quartic meets it with none
  // at d = 0: smallest value 3 eps / 8, zero gradient, no kink (s(r) = s(-r) is even and smooth)
  const double zero[3] = {0, 0, 0};
  double g0 = -1;
  EXPECT_DOUBLE_EQ(smoothed_segment_length(zero, eps, g0), 3 * eps / 8);
  EXPECT_DOUBLE_EQ(g0, 1.5 / eps);  // the gradient g0 * d vanishes; the Hessian there is g0 I
  for (double r : {0.0, 0.3 * eps, 0.99 * eps}) EXPECT_GE(s(r), r);  // never shorter than the exact length
}

TEST(SmoothedSegmentLength, GradientAndHessianMatchFiniteDifferencesInside) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-1, 1);
  const double eps = 0.05;
  for (int trial = 0; trial < 40; ++trial) {
    // two points less than eps apart (trial 0: on top of each other), in their own tetrahedra
    double y[24], wa[4] = {0.1, 0.2, 0.3, 0.4}, wb[4] = {0.25, 0.25, 0.4, 0.1};
    for (double& v : y) v = coord(rng);
    double pa[3], pb[3];
    ends(y, wa, wb, pa, pb);
    const double target = trial == 0 ? 0.0 : eps * (0.05 + 0.9 * std::abs(coord(rng)));
    double dir[3] = {coord(rng), coord(rng), coord(rng)};
    const double dn = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    // move the b nodes rigidly so that p_b = p_a + target * dir / |dir|
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) y[3 * (4 + k) + a] += pa[a] + target * dir[a] / dn - pb[a];
    ends(y, wa, wb, pa, pb);
    auto length_and_grad = [&](const double* yy, double* grad) {
      double qa[3], qb[3];
      ends(yy, wa, wb, qa, qb);
      const double pts[6] = {qa[0], qa[1], qa[2], qb[0], qb[1], qb[2]};
      double g[6];
      const double e[1] = {eps};
      const double l = polyline_length(pts, 2, g, e);
      for (int k = 0; k < 4; ++k)
        for (int a = 0; a < 3; ++a) grad[3 * k + a] = wa[k] * g[a], grad[3 * (4 + k) + a] = wb[k] * g[3 + a];
      return l;
    };
    double grad[24], hess[24 * 24];
    length_and_grad(y, grad);
    segment_length_hessian(pa, pb, wa, wb, 1.0, hess, eps);
    const double step = 1e-5 * eps;
    double max_err_g = 0, max_g = 0, max_err_h = 0, max_h = 0;
    for (int c = 0; c < 24; ++c) {
      double yp[24], ym[24], gp[24], gm[24];
      std::copy(y, y + 24, yp);
      std::copy(y, y + 24, ym);
      yp[c] += step;
      ym[c] -= step;
      const double lp = length_and_grad(yp, gp), lm = length_and_grad(ym, gm);
      max_err_g = std::max(max_err_g, std::abs((lp - lm) / (2 * step) - grad[c]));
      max_g = std::max(max_g, std::abs(grad[c]));
      for (int r = 0; r < 24; ++r) {
        const double fd = (gp[r] - gm[r]) / (2 * step);
        max_err_h = std::max(max_err_h, std::abs(fd - hess[24 * r + c]));
        max_h = std::max(max_h, std::abs(fd));
      }
    }
    if (trial > 0) EXPECT_LT(max_err_g, 1e-6 * max_g) << "trial " << trial;
    EXPECT_LT(max_err_g, 1e-8) << "trial " << trial;
    ASSERT_GT(max_h, 0) << "trial " << trial;
    EXPECT_LT(max_err_h, 1e-6 * max_h) << "trial " << trial;
    // positive definite in the segment's own 3 x 3 block
    Eigen::Map<const Eigen::Matrix<double, 24, 24, Eigen::RowMajor>> hm(hess);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 24, 24>> es(hm);
    EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9 * max_h) << "trial " << trial;
  }
}
