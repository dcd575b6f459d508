// CHOLMOD Cholesky wrapper, checked against Eigen's SimplicialLDLT (an independent
// factorization) on elasticity-like SPD matrices.
#include <gtest/gtest.h>

#include <thread>
#include <tuple>

#include "solvers/cholesky.hpp"
#include "spd_matrices.hpp"

namespace tendril::solvers {
namespace {

using test::eigen_solve;
using test::grid_spd;
using test::rel_error;
using test::TestMatrix;

// Solutions of these systems (condition ~1e3) agree with Eigen's to this relative error.
constexpr double kSolveTolerance = 1e-10;

Eigen::MatrixXd random_rhs(int32_t n, int nrhs, unsigned seed) { return test::random_matrix(n, nrhs, seed); }

Eigen::MatrixXd solve(const CholeskyFactor& f, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd x(b.rows(), b.cols());
  f.solve(b.data(), x.data(), static_cast<int>(b.cols()));
  return x;
}

class CholeskyKinds : public ::testing::TestWithParam<std::tuple<FactorKind, Ordering>> {};

TEST_P(CholeskyKinds, SolvesLikeEigenLdlt) {
  const auto [kind, ordering] = GetParam();
  const TestMatrix a = grid_spd(6, 5, 4, 3);
  auto symbolic = analyze_cholesky(a.pattern, {kind, ordering});
  const FactorStats stats = factor_stats(*symbolic);
  EXPECT_EQ(stats.kind, kind);
  if (ordering != Ordering::Auto) {
    EXPECT_EQ(stats.ordering, ordering);
  }
  EXPECT_GE(stats.nnz_factor, static_cast<double>(a.pattern.nnz()));
  EXPECT_GE(stats.flops, stats.nnz_factor);

  CholeskyFactor f(symbolic);
  ASSERT_TRUE(f.factorize(a.view()));
  EXPECT_TRUE(f.valid());
  EXPECT_EQ(f.failed_column(), -1);
  for (int nrhs : {1, 5}) {
    const Eigen::MatrixXd b = random_rhs(a.pattern.n, nrhs, 11);
    EXPECT_LT(rel_error(solve(f, b), eigen_solve(a, b)), kSolveTolerance) << "nrhs " << nrhs;
  }
  Eigen::MatrixXd bx = random_rhs(a.pattern.n, 3, 12);
  const Eigen::MatrixXd ref = eigen_solve(a, bx);
  f.solve(bx.data(), bx.data(), 3);  // in place
  EXPECT_LT(rel_error(bx, ref), kSolveTolerance);
}

INSTANTIATE_TEST_SUITE_P(AllKindsAndOrderings, CholeskyKinds,
                         ::testing::Combine(::testing::Values(FactorKind::Supernodal, FactorKind::Simplicial, FactorKind::Native),
                                            ::testing::Values(Ordering::Auto, Ordering::Amd, Ordering::Metis,
                                                              Ordering::Natural)));

class CholeskyKind : public ::testing::TestWithParam<FactorKind> {};

// Reference: Eigen's B^T A^-1 B and A^-1 B; the contract Y^T Y = B^T A^-1 B holds to 1e-10.
TEST_P(CholeskyKind, ForwardBackwardContract) {
  const TestMatrix a = grid_spd(5, 5, 5, 4);
  CholeskyFactor f(analyze_cholesky(a.pattern, {GetParam(), Ordering::Auto}));
  ASSERT_TRUE(f.factorize(a.view()));
  const Eigen::MatrixXd b = random_rhs(a.pattern.n, 4, 13);
  const Eigen::MatrixXd ainv_b = eigen_solve(a, b);
  Eigen::MatrixXd y(b.rows(), b.cols()), x(b.rows(), b.cols());
  f.solve_forward(b.data(), y.data(), 4);
  const Eigen::MatrixXd gram = y.transpose() * y, ref = b.transpose() * ainv_b;
  EXPECT_LT((gram - ref).norm() / ref.norm(), kSolveTolerance);
  f.solve_backward(y.data(), x.data(), 4);
  EXPECT_LT(rel_error(x, ainv_b), kSolveTolerance);
  f.solve_backward(y.data(), y.data(), 4);  // in place
  EXPECT_LT(rel_error(y, ainv_b), kSolveTolerance);
}

// Reference: Eigen's solutions of both matrices; after the first factorize and solve, repeating
// them makes CHOLMOD allocate nothing that stays (its count of live objects is unchanged).
TEST_P(CholeskyKind, RefactorizesNewValuesWithoutAllocating) {
  const TestMatrix a0 = grid_spd(6, 6, 5, 5), a1 = grid_spd(6, 6, 5, 6, 0.5);
  CholeskyFactor f(analyze_cholesky(a0.pattern, {GetParam(), Ordering::Amd}));
  const Eigen::MatrixXd b = random_rhs(a0.pattern.n, 2, 14);
  ASSERT_TRUE(f.factorize(a0.view()));
  EXPECT_LT(rel_error(solve(f, b), eigen_solve(a0, b)), kSolveTolerance);
  const std::size_t allocations = f.cholmod_allocations();
  ASSERT_TRUE(f.factorize(a1.view()));
  EXPECT_LT(rel_error(solve(f, b), eigen_solve(a1, b)), kSolveTolerance);
  ASSERT_TRUE(f.factorize(a0.view()));
  EXPECT_LT(rel_error(solve(f, b), eigen_solve(a0, b)), kSolveTolerance);
  EXPECT_EQ(f.cholmod_allocations(), allocations);
}

// A(c, c) made negative: the first failing pivot is column c in every elimination order,
// since every principal submatrix without c is SPD.
TEST_P(CholeskyKind, DetectsNotPositiveDefinite) {
  TestMatrix a = grid_spd(5, 4, 4, 7);
  const int32_t c = 37;
  a.values[a.pattern.colptr[c + 1] - 1] = -5.0;
  CholeskyFactor f(analyze_cholesky(a.pattern, {GetParam(), Ordering::Amd}));
  EXPECT_FALSE(f.factorize(a.view()));
  EXPECT_FALSE(f.valid());
  EXPECT_EQ(f.failed_column(), c);
  const TestMatrix good = grid_spd(5, 4, 4, 7);
  ASSERT_TRUE(f.factorize(good.view()));
  EXPECT_EQ(f.failed_column(), -1);
  const Eigen::MatrixXd b = random_rhs(a.pattern.n, 1, 15);
  EXPECT_LT(rel_error(solve(f, b), eigen_solve(good, b)), kSolveTolerance);
}

// Two factors of one shared analysis, factorizing different matrices on two threads at once.
TEST_P(CholeskyKind, FactorsOfOneSymbolicWorkConcurrently) {
  const TestMatrix a0 = grid_spd(7, 6, 6, 8), a1 = grid_spd(7, 6, 6, 8, 1.0);
  auto symbolic = analyze_cholesky(a0.pattern, {GetParam(), Ordering::Auto});
  const Eigen::MatrixXd b = random_rhs(a0.pattern.n, 3, 16);
  const Eigen::MatrixXd ref0 = eigen_solve(a0, b), ref1 = eigen_solve(a1, b);
  double err[2] = {0, 0};
  bool ok[2] = {true, true};
  auto work = [&](int t) {
    CholeskyFactor f(symbolic);
    for (int rep = 0; rep < 20; ++rep) {
      ok[t] = ok[t] && f.factorize((t == 0 ? a0 : a1).view());
      err[t] = std::max(err[t], rel_error(solve(f, b), t == 0 ? ref0 : ref1));
    }
  };
  std::thread t0(work, 0), t1(work, 1);
  t0.join();
  t1.join();
  EXPECT_TRUE(ok[0] && ok[1]);
  EXPECT_LT(err[0], kSolveTolerance);
  EXPECT_LT(err[1], kSolveTolerance);
}

TEST_P(CholeskyKind, MovedFactorStillSolves) {
  const TestMatrix a = grid_spd(4, 4, 4, 9);
  CholeskyFactor f(analyze_cholesky(a.pattern, {GetParam(), Ordering::Auto}));
  ASSERT_TRUE(f.factorize(a.view()));
  CholeskyFactor g = std::move(f);
  const Eigen::MatrixXd b = random_rhs(a.pattern.n, 1, 17);
  EXPECT_LT(rel_error(solve(g, b), eigen_solve(a, b)), kSolveTolerance);
  EXPECT_EQ(g.n(), a.pattern.n);
}

INSTANTIATE_TEST_SUITE_P(BothKinds, CholeskyKind,
                         ::testing::Values(FactorKind::Supernodal, FactorKind::Simplicial, FactorKind::Native));

// Tendril's own supernodal factor (Native) against Eigen's SimplicialLDLT on a 3-DOF grid big
// enough for wide supernodes, both update paths (contiguous and scattered) and the blocked
// diagonal factorization (supernodes of more than 32 columns), with AMD and METIS orderings.
TEST(Cholesky, NativeMatchesEigenOnLargerGrid) {
  const TestMatrix a = grid_spd(9, 8, 7, 21);
  for (Ordering ordering : {Ordering::Amd, Ordering::Metis}) {
    CholeskyFactor f(analyze_cholesky(a.pattern, {FactorKind::Native, ordering}));
    ASSERT_TRUE(f.factorize(a.view()));
    const Eigen::MatrixXd b = random_rhs(a.pattern.n, 7, 22);
    EXPECT_LT(rel_error(solve(f, b), eigen_solve(a, b)), kSolveTolerance);
    EXPECT_GT(f.rcond(), 1e-8);
    EXPECT_LE(f.rcond(), 1.0);
  }
}

// Sparse right-hand sides (a few nonzeros each, like the constraint rows H^T): the forward
// solve skips supernodes whose block is still zero; Y^T Y must still equal B^T A^-1 B (Eigen).
TEST(Cholesky, NativeSparseRightHandSides) {
  const TestMatrix a = grid_spd(8, 6, 5, 23);
  CholeskyFactor f(analyze_cholesky(a.pattern, {FactorKind::Native, Ordering::Auto}));
  ASSERT_TRUE(f.factorize(a.view()));
  const int32_t n = a.pattern.n;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 3);
  b(5, 0) = 1.0, b(6, 0) = -0.5, b(n / 2, 1) = 2.0, b(n - 1, 2) = 1.0, b(0, 2) = 0.25;
  Eigen::MatrixXd y(n, 3);
  f.solve_forward(b.data(), y.data(), 3);
  const Eigen::MatrixXd ref = b.transpose() * eigen_solve(a, b);
  EXPECT_LT((y.transpose() * y - ref).norm() / ref.norm(), kSolveTolerance);
}

// A NaN in the matrix is reported as a failed factorization, never a silent NaN factor.
TEST(Cholesky, NativeRejectsNonFiniteValues) {
  TestMatrix a = grid_spd(4, 4, 4, 24);
  a.values[a.pattern.colptr[11]] = std::nan("");
  CholeskyFactor f(analyze_cholesky(a.pattern, {FactorKind::Native, Ordering::Amd}));
  EXPECT_FALSE(f.factorize(a.view()));
  EXPECT_FALSE(f.valid());
  EXPECT_GE(f.failed_column(), 0);
}

TEST(Cholesky, SolveBeforeFactorizeThrows) {
  const TestMatrix a = grid_spd(3, 3, 3);
  CholeskyFactor f(analyze_cholesky(a.pattern));
  std::vector<double> b(a.pattern.n, 1.0);
  EXPECT_THROW(f.solve(b.data(), b.data()), std::logic_error);
}

TEST(Cholesky, RejectsOtherPattern) {
  const TestMatrix a = grid_spd(3, 3, 3), other = grid_spd(3, 3, 4);
  CholeskyFactor f(analyze_cholesky(a.pattern));
  EXPECT_THROW(f.factorize(other.view()), std::invalid_argument);
}

TEST(Cholesky, RejectsMalformedPattern) {
  CscPattern p;
  p.n = 2;
  p.colptr = {0, 1, 3};
  p.rowind = {0, 1, 0};  // column 1 unsorted
  EXPECT_THROW(analyze_cholesky(p), std::invalid_argument);
}

// The rule (thresholds in cholesky.cpp): robot-sized patterns go to Tendril's own supernodal
// factor; above 4e9 flops (the measured crossover, bench_factorization) narrow fronts (flops/nnz(L) < 40) go to CHOLMOD simplicial, wide ones
// to CHOLMOD supernodal.
TEST(Cholesky, FactorKindRule) {
  const TestMatrix beam = grid_spd(60, 2, 2);
  const FactorStats beam_stats = factor_stats(*analyze_cholesky(beam.pattern));
  EXPECT_LT(beam_stats.flops, 30 * beam_stats.nnz_factor);
  EXPECT_EQ(choose_factor_kind(beam.pattern), FactorKind::Native);
  EXPECT_EQ(beam_stats.kind, FactorKind::Native);
  const CscPattern cube = test::grid_pattern(10, 10, 10);
  EXPECT_EQ(choose_factor_kind(cube), FactorKind::Native);
  EXPECT_EQ(choose_factor_kind(1e10, 1e8), FactorKind::Supernodal);
  EXPECT_EQ(choose_factor_kind(1e10, 1e9), FactorKind::Simplicial);
  EXPECT_EQ(choose_factor_kind(1e9, 1e8), FactorKind::Native);
  EXPECT_EQ(choose_factor_kind(3.9e9, 5e6), FactorKind::Native);
  EXPECT_EQ(choose_factor_kind(4.1e9, 5e6), FactorKind::Supernodal);
}

TEST(Cholesky, OpenMpToggleKeepsResults) {
  const TestMatrix a = grid_spd(6, 6, 6, 10);
  CholeskyFactor f(analyze_cholesky(a.pattern, {FactorKind::Supernodal, Ordering::Auto}));
  const Eigen::MatrixXd b = random_rhs(a.pattern.n, 1, 18);
  for (bool openmp : {true, false}) {
    set_cholmod_openmp(openmp);
    ASSERT_TRUE(f.factorize(a.view()));
    EXPECT_LT(rel_error(solve(f, b), eigen_solve(a, b)), kSolveTolerance);
  }
}

TEST(Cholesky, BlasDescription) {
  const std::string blas = blas_description();
  EXPECT_FALSE(blas.empty());
  std::cout << "BLAS: " << blas << "\n";
  set_blas_threads(1);
}

}  // namespace
}  // namespace tendril::solvers
