// Symmetric upper-CSC storage and its multiplies, checked against Eigen dense products.
#include <gtest/gtest.h>

#include <tbb/task_arena.h>

#include <cstring>
#include <random>

#include "solvers/pcg.hpp"
#include "solvers/sparse.hpp"
#include "spd_matrices.hpp"

namespace tendril::solvers {
namespace {

// A random symmetric matrix (some diagonal entries absent) as upper CSC, and its dense form.
test::TestMatrix random_symmetric(int32_t n, double density, unsigned seed, Eigen::MatrixXd& dense) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), coin(0.0, 1.0);
  test::TestMatrix m;
  m.pattern.n = n;
  m.pattern.colptr.assign(1, 0);
  dense = Eigen::MatrixXd::Zero(n, n);
  for (int32_t j = 0; j < n; ++j) {
    for (int32_t i = 0; i <= j; ++i)
      if (coin(rng) < density) {
        const double v = u(rng);
        m.pattern.rowind.push_back(i);
        m.values.push_back(v);
        dense(i, j) = dense(j, i) = v;
      }
    m.pattern.colptr.push_back(static_cast<int32_t>(m.pattern.rowind.size()));
  }
  return m;
}

// Reference: Eigen's dense product; relative tolerance 1e-14 (sums of tens of terms).
TEST(Sparse, SymCscMultiplyMatchesDense) {
  Eigen::MatrixXd dense;
  const test::TestMatrix a = random_symmetric(60, 0.2, 1, dense);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(60, -1.0, 2.0);
  Eigen::VectorXd y(60), diag(60);
  sym_csc_multiply(a.view(), x.data(), y.data());
  EXPECT_LT((y - dense * x).norm() / (dense * x).norm(), 1e-14);
  sym_csc_diagonal(a.view(), diag.data());
  EXPECT_EQ(diag, dense.diagonal());
}

TEST(Sparse, ValidatePattern) {
  CscPattern p;
  p.n = 3;
  p.colptr = {0, 1, 2, 4};
  p.rowind = {0, 1, 0, 2};
  EXPECT_NO_THROW(validate_pattern(p));
  p.rowind = {0, 1, 2, 0};  // unsorted column 2
  EXPECT_THROW(validate_pattern(p), std::invalid_argument);
  p.rowind = {0, 2, 0, 2};  // row 2 in column 1: below the diagonal
  EXPECT_THROW(validate_pattern(p), std::invalid_argument);
  p.colptr = {0, 1, 2};
  EXPECT_THROW(validate_pattern(p), std::invalid_argument);
}

// Reference: Eigen's dense product, relative tolerance 1e-14.
TEST(Sparse, SymCscOperatorMatchesDense) {
  Eigen::MatrixXd dense;
  const test::TestMatrix a = random_symmetric(200, 0.1, 2, dense);
  SymCscOperator op(a.pattern);
  op.set_values(a.values.data());
  EXPECT_EQ(op.n(), 200);
  const Eigen::VectorXd x = test::random_matrix(200, 1, 31);
  Eigen::VectorXd y(200);
  op.apply(x.data(), y.data());
  EXPECT_LT((y - dense * x).norm() / (dense * x).norm(), 1e-14);
}

// Reference: the serial sym_csc_multiply on a matrix spanning several parallel blocks; the
// operator must give identical bits with 1 and 2 threads and match the reference to 1e-14.
TEST(Sparse, SymCscOperatorParallelDeterministic) {
  const test::TestMatrix a = test::grid_spd(14, 12, 12, 3);
  SymCscOperator op(a.pattern);
  op.set_values(a.values.data());
  const int32_t n = a.pattern.n;
  const Eigen::VectorXd x = test::random_matrix(n, 1, 32);
  Eigen::VectorXd ref(n), y1(n), y2(n);
  sym_csc_multiply(a.view(), x.data(), ref.data());
  tbb::task_arena(1).execute([&] { op.apply(x.data(), y1.data()); });
  tbb::task_arena(2).execute([&] { op.apply(x.data(), y2.data()); });
  EXPECT_LT((y1 - ref).norm() / ref.norm(), 1e-14);
  EXPECT_EQ(std::memcmp(y1.data(), y2.data(), sizeof(double) * n), 0);
}

}  // namespace
}  // namespace tendril::solvers
