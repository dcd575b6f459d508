// GMRES against a dense LU solve of the same nonsymmetric system, with and without a
// preconditioner; an unconverged run returns an iterate no worse than its start.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "solvers/gmres.hpp"

using namespace tendril::solvers;

namespace {

class DenseOperator final : public LinearOperator {
 public:
  explicit DenseOperator(const Eigen::MatrixXd& a) : a_(a) {}
  int32_t n() const override { return int32_t(a_.rows()); }
  void apply(const double* x, double* y) const override {
    Eigen::Map<Eigen::VectorXd>(y, a_.rows()) = a_ * Eigen::Map<const Eigen::VectorXd>(x, a_.cols());
  }

 private:
  Eigen::MatrixXd a_;
};

// M^-1 = the inverse of a symmetric matrix near A (its symmetric part), like the polar Hessian
// beside the large Jacobian
class DensePreconditioner final : public Preconditioner {
 public:
  explicit DensePreconditioner(const Eigen::MatrixXd& m) : inv_(m.inverse()) {}
  void apply(const double* r, double* z) const override {
    Eigen::Map<Eigen::VectorXd>(z, inv_.rows()) = inv_ * Eigen::Map<const Eigen::VectorXd>(r, inv_.cols());
  }

 private:
  Eigen::MatrixXd inv_;
};

class Identity final : public Preconditioner {
 public:
  explicit Identity(int n) : n_(n) {}
  void apply(const double* r, double* z) const override { std::copy(r, r + n_, z); }

 private:
  int n_;
};

Eigen::MatrixXd test_matrix(int n, double skew, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd b(n, n), s(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) b(i, j) = g(rng), s(i, j) = g(rng);
  Eigen::MatrixXd spd = b * b.transpose() / n + Eigen::MatrixXd::Identity(n, n);
  return spd + skew * (s - s.transpose()) / std::sqrt(double(n));
}

}  // namespace

TEST(Gmres, SolvesANonsymmetricSystemLikeLu) {
  const int n = 60;
  const Eigen::MatrixXd a = test_matrix(n, 0.3, 1);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1, 2);
  const Eigen::VectorXd ref = a.partialPivLu().solve(b);
  GmresWorkspace work;
  GmresOptions opt;
  opt.rel_tolerance = 1e-12;
  opt.max_iterations = n;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  const GmresResult r = gmres_solve(DenseOperator(a), Identity(n), b.data(), x.data(), opt, work);
  EXPECT_TRUE(r.converged);
  EXPECT_LT((x - ref).norm(), 1e-10 * ref.norm());
  EXPECT_LT((a * x - b).norm(), 1e-11 * b.norm());  // the true residual, not the estimate
}

// Preconditioned by the inverse of the symmetric part, the iteration count collapses: the
// preconditioned operator is the identity plus a small skew part.
TEST(Gmres, ASymmetricPreconditionerNearTheOperatorConvergesInFewIterations) {
  const int n = 200;
  const Eigen::MatrixXd a = test_matrix(n, 0.05, 2);
  const Eigen::MatrixXd sym = 0.5 * (a + a.transpose());
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  const Eigen::VectorXd ref = a.partialPivLu().solve(b);
  GmresWorkspace work;
  GmresOptions opt;
  opt.rel_tolerance = 1e-10;
  opt.max_iterations = 40;
  Eigen::VectorXd plain = Eigen::VectorXd::Zero(n), pre = Eigen::VectorXd::Zero(n);
  const GmresResult rp = gmres_solve(DenseOperator(a), DensePreconditioner(sym), b.data(), pre.data(), opt, work);
  EXPECT_TRUE(rp.converged);
  EXPECT_LT(rp.iterations, 15);
  EXPECT_LT((pre - ref).norm(), 1e-8 * ref.norm());
  const GmresResult r0 = gmres_solve(DenseOperator(a), Identity(n), b.data(), plain.data(), opt, work);
  EXPECT_GT(r0.iterations, rp.iterations);
}

TEST(Gmres, AnUnconvergedSolveIsNoWorseThanItsStart) {
  const int n = 80;
  const Eigen::MatrixXd a = test_matrix(n, 1.0, 3);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 1, 3);
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(n, 0.1);
  Eigen::VectorXd x = x0;
  GmresWorkspace work;
  GmresOptions opt;
  opt.rel_tolerance = 1e-14;
  opt.max_iterations = 3;
  const GmresResult r = gmres_solve(DenseOperator(a), Identity(n), b.data(), x.data(), opt, work);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_LT((a * x - b).norm(), (a * x0 - b).norm());
  EXPECT_NEAR((a * x - b).norm() / b.norm(), r.rel_residual, 1e-10);
  // a zero right-hand side gives x = 0 at once
  Eigen::VectorXd z = x0;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  EXPECT_TRUE(gmres_solve(DenseOperator(a), Identity(n), zero.data(), z.data(), opt, work).converged);
  EXPECT_EQ(z.norm(), 0.0);
}

// Breakdown: with A = M = I the first Krylov vector spans an invariant space (h_10 = 0), the
// "lucky" breakdown: x = b after one iteration, converged. A singular operator (A = 0) gives
// nothing: not converged, x unchanged, the residual that of the start.
TEST(Gmres, BreakdownCases) {
  const int n = 5;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 1, 5);
  GmresWorkspace work;
  GmresOptions opt;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  const GmresResult r = gmres_solve(DenseOperator(Eigen::MatrixXd::Identity(n, n)), Identity(n), b.data(), x.data(), opt, work);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_LT((x - b).norm(), 1e-15 * b.norm());
  Eigen::VectorXd y = Eigen::VectorXd::Zero(n);
  const GmresResult z = gmres_solve(DenseOperator(Eigen::MatrixXd::Zero(n, n)), Identity(n), b.data(), y.data(), opt, work);
  EXPECT_FALSE(z.converged);
  EXPECT_EQ(y.norm(), 0.0);
  EXPECT_NEAR(z.rel_residual, 1.0, 1e-15);
}
