// The native factorization's dense kernels with given packing space (solvers/dense_kernels.hpp)
// against the Eigen expressions they replace: bitwise equal, on shapes that take each of Eigen's
// paths (coefficient-based, matrix-vector, level 3) and on blocks large enough that Eigen would
// pack into heap blocks (above 128 KiB).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "solvers/dense_kernels.hpp"

namespace tendril::solvers::detail::dense {
namespace {

using Panel = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using ConstPanel = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

struct Space {
  std::vector<double> a, b;
  explicit Space(PackSize s) : a(s.a + 8), b(s.b + 8) {}
  Pack pack() { return {align(a.data()), align(b.data()), {a.size() - 8, b.size() - 8}}; }
  static double* align(double* p) {
    const auto u = reinterpret_cast<std::uintptr_t>(p);
    return reinterpret_cast<double*>((u + 63) / 64 * 64);
  }
};

std::vector<double> random_values(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> v(n);
  for (double& x : v) x = u(rng);
  return v;
}

bool bitwise_equal(const std::vector<double>& x, const std::vector<double>& y) {
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
}

TEST(DenseKernels, GemmIsBitwiseEigensProduct) {
  struct Shape {
    int64_t rows, cols, depth;
  };
  // coefficient-based (sum < 20), vectors, level 3 below and above Eigen's stack limit
  const std::vector<Shape> shapes = {{5, 4, 3}, {1, 7, 30}, {40, 1, 12}, {30, 12, 12}, {250, 48, 96}, {700, 120, 300}};
  unsigned seed = 1;
  for (const Shape& s : shapes)
    for (bool assign : {false, true}) {
      SCOPED_TRACE(testing::Message() << s.rows << "x" << s.cols << " depth " << s.depth << (assign ? " =" : " -="));
      const int64_t lda = s.rows + 3, ldb = s.cols + 5, ldc = assign ? s.rows : s.rows + 2;
      const std::vector<double> a = random_values(std::size_t(lda * s.depth), seed++);
      const std::vector<double> b = random_values(std::size_t(ldb * s.depth), seed++);
      std::vector<double> c = random_values(std::size_t(ldc * s.cols), seed++), ref = c;
      const std::vector<double> c0 = c;
      const ConstPanel am(a.data(), s.rows, s.depth, Eigen::OuterStride<>(lda));
      const ConstPanel bm(b.data(), s.cols, s.depth, Eigen::OuterStride<>(ldb));
      if (assign)
        Eigen::Map<Eigen::MatrixXd>(ref.data(), s.rows, s.cols).noalias() = am * bm.transpose();
      else
        Panel(ref.data(), s.rows, s.cols, Eigen::OuterStride<>(ldc)).noalias() -= am * bm.transpose();
      Space space(gemm_nt_pack(s.rows, s.cols, s.depth));
      gemm_nt(s.rows, s.cols, s.depth, a.data(), lda, b.data(), ldb, c.data(), ldc, assign, space.pack());
      EXPECT_TRUE(bitwise_equal(c, ref));
      // and it is the product: against a plain triple loop, to round-off
      double worst = 0;
      for (int64_t j = 0; j < s.cols; ++j)
        for (int64_t i = 0; i < s.rows; ++i) {
          double dot = 0;
          for (int64_t k = 0; k < s.depth; ++k) dot += a[i + k * lda] * b[j + k * ldb];
          const double expected = assign ? dot : c0[std::size_t(i + j * ldc)] - dot;
          worst = std::max(worst, std::abs(c[std::size_t(i + j * ldc)] - expected));
        }
      EXPECT_LT(worst, 1e-12 * double(s.depth));
    }
}

TEST(DenseKernels, LargeProductNeedsPackingSpaceAboveEigensStackLimit) {
  const PackSize s = gemm_nt_pack(700, 120, 300);
  EXPECT_GT((s.a + s.b) * sizeof(double), std::size_t(128 * 1024));
  EXPECT_EQ(gemm_nt_pack(5, 4, 3).a, 0u);  // coefficient-based: no packing
}

TEST(DenseKernels, PanelLltIsBitwiseEigensBlockedLltAndSolve) {
  struct Shape {
    int64_t nsrow, nscol;
  };
  const std::vector<Shape> shapes = {{33, 33}, {90, 40}, {160, 100}, {1100, 260}};
  unsigned seed = 100;
  for (const Shape& s : shapes) {
    SCOPED_TRACE(testing::Message() << s.nsrow << " x " << s.nscol);
    // An SPD top block (B B^T + n I) over random rows below.
    const Eigen::MatrixXd bmat = Eigen::Map<const Eigen::MatrixXd>(random_values(std::size_t(s.nscol * s.nscol), seed++).data(), s.nscol, s.nscol);
    std::vector<double> x = random_values(std::size_t(s.nsrow * s.nscol), seed++);
    Panel xm(x.data(), s.nscol, s.nscol, Eigen::OuterStride<>(s.nsrow));
    xm = bmat * bmat.transpose() + double(s.nscol) * Eigen::MatrixXd::Identity(s.nscol, s.nscol);
    std::vector<double> ref = x;
    Panel diag(ref.data(), s.nscol, s.nscol, Eigen::OuterStride<>(s.nsrow));
    ASSERT_LT((Eigen::internal::llt_inplace<double, Eigen::Lower>::blocked(diag)), 0);
    if (s.nsrow > s.nscol) {
      Panel below(ref.data() + s.nscol, s.nsrow - s.nscol, s.nscol, Eigen::OuterStride<>(s.nsrow));
      diag.transpose().triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(below);
    }
    const Eigen::MatrixXd a0 = xm;  // the SPD block, for the reconstruction check
    Space space(panel_llt_pack(s.nsrow, s.nscol));
    ASSERT_EQ(panel_llt(x.data(), s.nsrow, s.nscol, space.pack()), -1);
    EXPECT_TRUE(bitwise_equal(x, ref));
    const Eigen::MatrixXd l = Panel(x.data(), s.nscol, s.nscol, Eigen::OuterStride<>(s.nsrow)).triangularView<Eigen::Lower>();
    EXPECT_LT((l * l.transpose() - a0).norm() / a0.norm(), 1e-14);
  }
}

TEST(DenseKernels, PanelLltReportsTheFailedColumn) {
  const int64_t n = 64;
  std::vector<double> x(std::size_t(n * n), 0.0);
  for (int64_t j = 0; j < n; ++j) x[std::size_t(j + j * n)] = j == 50 ? -1.0 : 2.0;
  Space space(panel_llt_pack(n, n));
  EXPECT_EQ(panel_llt(x.data(), n, n, space.pack()), 50);
}

TEST(DenseKernels, RefusesTooLittlePackingSpace) {
  std::vector<double> a(700 * 300), b(120 * 300), c(700 * 120);
  std::vector<double> small(16);
  const Pack pack{Space::align(small.data()), Space::align(small.data()), {8, 8}};
  EXPECT_THROW(gemm_nt(700, 120, 300, a.data(), 700, b.data(), 120, c.data(), 700, false, pack), std::logic_error);
}

}  // namespace
}  // namespace tendril::solvers::detail::dense
