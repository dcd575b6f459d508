// Preconditioned CG, checked against Eigen's SimplicialLDLT solution of the same system.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "solvers/pcg.hpp"
#include "spd_matrices.hpp"

namespace tendril::solvers {
namespace {

using test::eigen_solve;
using test::grid_spd;
using test::rel_error;
using test::TestMatrix;

Eigen::VectorXd diagonal(const TestMatrix& a) {
  Eigen::VectorXd d(a.pattern.n);
  sym_csc_diagonal(a.view(), d.data());
  return d;
}

struct Solve {
  PcgResult result;
  Eigen::VectorXd x;
};

Solve run_pcg(const TestMatrix& a, const Preconditioner& m, const Eigen::VectorXd& b, double tol) {
  SymCscOperator op(a.pattern);
  op.set_values(a.values.data());
  PcgWorkspace work;
  Solve s{{}, Eigen::VectorXd::Zero(b.size())};
  s.result = pcg_solve(op, m, b.data(), s.x.data(), {tol, 5000}, work);
  return s;
}

// Relative residual 1e-12 with condition ~1e3 gives a solution within 1e-8 of Eigen's.
TEST(Pcg, JacobiMatchesEigen) {
  const TestMatrix a = grid_spd(8, 7, 6, 2);
  const Eigen::VectorXd b = test::random_matrix(a.pattern.n, 1, 21);
  JacobiPreconditioner jacobi;
  const Eigen::VectorXd d = diagonal(a);
  jacobi.set_diagonal(d.data(), a.pattern.n);
  const Solve s = run_pcg(a, jacobi, b, 1e-12);
  EXPECT_TRUE(s.result.converged);
  EXPECT_LE(s.result.rel_residual, 1e-12);
  EXPECT_LT(rel_error(s.x, eigen_solve(a, b)), 1e-8);
}

// The factor of A0 preconditions A1 (element stiffnesses up to 10% larger): few iterations,
// far fewer than Jacobi, and the solution within 1e-8 of Eigen's solution of A1.
TEST(Pcg, StaleCholeskyPreconditioner) {
  const TestMatrix a0 = grid_spd(10, 9, 8, 3), a1 = grid_spd(10, 9, 8, 3, 0.1);
  CholeskyFactor f(analyze_cholesky(a0.pattern));
  ASSERT_TRUE(f.factorize(a0.view()));
  CholeskyPreconditioner stale(&f);
  const Eigen::VectorXd b = test::random_matrix(a1.pattern.n, 1, 22);
  const Solve s = run_pcg(a1, stale, b, 1e-12);
  EXPECT_TRUE(s.result.converged);
  EXPECT_LE(s.result.iterations, 15);
  EXPECT_LT(rel_error(s.x, eigen_solve(a1, b)), 1e-8);

  JacobiPreconditioner jacobi;
  const Eigen::VectorXd d = diagonal(a1);
  jacobi.set_diagonal(d.data(), a1.pattern.n);
  const Solve sj = run_pcg(a1, jacobi, b, 1e-12);
  EXPECT_TRUE(sj.result.converged);
  EXPECT_GT(sj.result.iterations, 5 * s.result.iterations);
  std::cout << "iterations: stale Cholesky " << s.result.iterations << ", Jacobi " << sj.result.iterations << "\n";
}

// Fixed blocking makes the reductions independent of the thread count: identical bits.
TEST(Pcg, BitIdenticalWithOneAndTwoThreads) {
  const TestMatrix a = grid_spd(16, 14, 12, 4);  // 8064 DOFs: several blocks
  const Eigen::VectorXd b = test::random_matrix(a.pattern.n, 1, 21);
  JacobiPreconditioner jacobi;
  const Eigen::VectorXd d = diagonal(a);
  jacobi.set_diagonal(d.data(), a.pattern.n);
  Solve s1, s2;
  tbb::task_arena(1).execute([&] { s1 = run_pcg(a, jacobi, b, 1e-10); });
  tbb::task_arena(2).execute([&] { s2 = run_pcg(a, jacobi, b, 1e-10); });
  ASSERT_TRUE(s1.result.converged);
  EXPECT_EQ(s1.result.iterations, s2.result.iterations);
  EXPECT_EQ(s1.result.rel_residual, s2.result.rel_residual);
  EXPECT_EQ(std::memcmp(s1.x.data(), s2.x.data(), sizeof(double) * a.pattern.n), 0);
}

// diag(1, -1, 1, ...) with the identity preconditioner: p^T A p <= 0 within a few steps.
TEST(Pcg, StopsOnIndefiniteOperator) {
  TestMatrix a;
  a.pattern.n = 50;
  for (int32_t i = 0; i <= 50; ++i) a.pattern.colptr.push_back(i);
  for (int32_t i = 0; i < 50; ++i) {
    a.pattern.rowind.push_back(i);
    a.values.push_back(i % 2 ? -1.0 : 1.0);
  }
  JacobiPreconditioner identity;
  const std::vector<double> ones(50, 1.0);
  identity.set_diagonal(ones.data(), 50);
  const Solve s = run_pcg(a, identity, Eigen::VectorXd::Ones(50), 1e-12);
  EXPECT_FALSE(s.result.converged);
  EXPECT_LT(s.result.iterations, 50);
}

TEST(Pcg, StopsOnNan) {
  const TestMatrix a = grid_spd(4, 4, 4);
  JacobiPreconditioner jacobi;
  const Eigen::VectorXd d = diagonal(a);
  jacobi.set_diagonal(d.data(), a.pattern.n);
  Eigen::VectorXd b = Eigen::VectorXd::Ones(a.pattern.n);
  b[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(run_pcg(a, jacobi, b, 1e-12).result.converged);
}

TEST(Pcg, ZeroRightHandSide) {
  const TestMatrix a = grid_spd(4, 4, 4);
  JacobiPreconditioner jacobi;
  const Eigen::VectorXd d = diagonal(a);
  jacobi.set_diagonal(d.data(), a.pattern.n);
  const Solve s = run_pcg(a, jacobi, Eigen::VectorXd::Zero(a.pattern.n), 1e-12);
  EXPECT_TRUE(s.result.converged);
  EXPECT_EQ(s.result.iterations, 0);
  EXPECT_EQ(s.x.norm(), 0.0);
}

TEST(Pcg, JacobiRejectsNonPositiveDiagonal) {
  JacobiPreconditioner jacobi;
  const double diag[2] = {1.0, 0.0};
  EXPECT_THROW(jacobi.set_diagonal(diag, 2), std::invalid_argument);
}

}  // namespace
}  // namespace tendril::solvers
