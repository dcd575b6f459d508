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
