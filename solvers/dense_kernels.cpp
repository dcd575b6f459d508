#include "solvers/dense_kernels.hpp"

// Eigen's GEMM must not open OpenMP teams inside TBB workers.
#ifndef EIGEN_DONT_PARALLELIZE
#define EIGEN_DONT_PARALLELIZE
#endif
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <cmath>
#include <stdexcept>

#if !EIGEN_VERSION_AT_LEAST(3, 4, 0) || EIGEN_VERSION_AT_LEAST(3, 4, 90)
#error "solvers/dense_kernels.cpp calls Eigen 3.4's internal level-3 kernels: check their signatures for this Eigen"
#endif

namespace tendril::solvers::detail::dense {

namespace {

namespace ei = Eigen::internal;
using Index = Eigen::Index;
using Panel = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using ConstPanel = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

// The blocking of a column-major rows x cols result of inner dimension depth, computed as
// Eigen's gemm_blocking_space<ColMajor, double, double, Dynamic, Dynamic, Dynamic, KcFactor>
// computes it (l3: its last constructor argument), over packing space the caller owns.
template <int KcFactor>
class GivenBlocking : public ei::level3_blocking<double, double> {
 public:
  GivenBlocking(Index rows, Index cols, Index depth, bool l3) {
    this->m_mc = rows;
    this->m_nc = cols;
    this->m_kc = depth;
    if (l3) {
      ei::computeProductBlockingSizes<double, double, KcFactor, Index>(this->m_kc, this->m_mc, this->m_nc, 1);
    } else {
      Index n = this->m_nc;
      ei::computeProductBlockingSizes<double, double, KcFactor, Index>(this->m_kc, this->m_mc, n, 1);
    }
  }
  PackSize size() const { return {std::size_t(this->m_mc * this->m_kc), std::size_t(this->m_kc * this->m_nc)}; }
  void use(Pack pack) {
    const PackSize need = size();
    if (need.a > pack.capacity.a || need.b > pack.capacity.b || !pack.a || !pack.b)
      throw std::logic_error("dense kernels: packing space smaller than planned");
    this->m_blockA = pack.a;
    this->m_blockB = pack.b;
  }
};

// Eigen's GEMM (GeneralMatrixMatrix.h, generic_product_impl<..., GemmProduct>) takes its
// coefficient-based or matrix-vector paths for these shapes, which pack nothing on the heap.
bool gemm_is_level3(Index rows, Index cols, Index depth) {
  if (depth + rows + cols < EIGEN_GEMM_TO_COEFFBASED_THRESHOLD && depth > 0) return false;
  return rows > 1 && cols > 1 && depth > 0;
}

// Eigen's blocked LL^T's block size (LLT.h, llt_inplace<Lower>::blocked).
Index llt_block_size(Index size) {
  Index b = size / 8;
  b = (b / 16) * 16;
  return std::min(std::max(b, Index(8)), Index(128));
}

using Trsm = ei::triangular_solve_matrix<double, Index, Eigen::OnTheRight, Eigen::Upper, false, Eigen::RowMajor,
                                         Eigen::ColMajor, 1>;
using Syrk = ei::general_matrix_matrix_triangular_product<Index, double, Eigen::ColMajor, false, double, Eigen::RowMajor,
                                                          false, Eigen::ColMajor, 1, Eigen::Lower>;
using Gemm = ei::general_matrix_matrix_product<Index, double, Eigen::ColMajor, false, double, Eigen::RowMajor, false,
                                               Eigen::ColMajor, 1>;

// X (rows x size, ldx) := X T^-T with T the lower size x size block at t (ldt), as
// T.transpose().triangularView<Upper>().solveInPlace<OnTheRight>(X) does it.
void trsm_right_lower_t(Index size, Index rows, const double* t, Index ldt, double* x, Index ldx, Pack pack) {
  GivenBlocking<4> blocking(rows, size, size, false);
  blocking.use(pack);
  Trsm::run(size, rows, t, ldt, x, 1, ldx, blocking);
}

}  // namespace

PackSize gemm_nt_pack(int64_t rows, int64_t cols, int64_t depth) {
  if (!gemm_is_level3(rows, cols, depth)) return {};
  return GivenBlocking<1>(rows, cols, depth, true).size();
}

void gemm_nt(int64_t rows, int64_t cols, int64_t depth, const double* a, int64_t lda, const double* b, int64_t ldb,
             double* c, int64_t ldc, bool assign, Pack pack) {
  Panel cm(c, rows, cols, Eigen::OuterStride<>(ldc));
  const ConstPanel am(a, rows, depth, Eigen::OuterStride<>(lda));
  const ConstPanel bm(b, cols, depth, Eigen::OuterStride<>(ldb));
  if (!gemm_is_level3(rows, cols, depth)) {
    if (assign && ldc == rows) {  // the plain Map the factorization used before (same traversal)
      Eigen::Map<Eigen::MatrixXd>(c, rows, cols).noalias() = am * bm.transpose();
    } else if (assign) {
      cm.noalias() = am * bm.transpose();
    } else {
      cm.noalias() -= am * bm.transpose();
    }
    return;
  }
  if (assign) cm.setZero();  // evalTo: zero, then add 1 * A B^T
  GivenBlocking<1> blocking(rows, cols, depth, true);
  blocking.use(pack);
  Gemm::run(rows, cols, depth, a, lda, b, ldb, c, 1, ldc, assign ? 1.0 : -1.0, blocking, nullptr);
}

PackSize panel_llt_pack(int64_t nsrow, int64_t nscol) {
  PackSize need;
  if (nscol >= 32) {
    const Index bsize = llt_block_size(nscol);
    for (Index k = 0; k < nscol; k += bsize) {
      const Index bs = std::min(bsize, nscol - k), rs = nscol - k - bs;
      if (rs == 0) continue;
      need.cover(GivenBlocking<4>(rs, bs, bs, false).size());
      need.cover(GivenBlocking<1>(rs, rs, bs, false).size());
    }
  }
  if (nsrow > nscol) need.cover(GivenBlocking<4>(nsrow - nscol, nscol, nscol, false).size());
  return need;
}

int64_t panel_llt(double* x, int64_t nsrow, int64_t nscol, Pack pack) {
  Panel diag(x, nscol, nscol, Eigen::OuterStride<>(nsrow));
  if (nscol < 32) {
    const Index info = ei::llt_inplace<double, Eigen::Lower>::unblocked(diag);
    if (info >= 0) return info;
  } else {
    // llt_inplace<Lower>::blocked, its triangular solve and rank update given packing space.
    const Index bsize = llt_block_size(nscol);
    for (Index k = 0; k < nscol; k += bsize) {
      const Index bs = std::min(bsize, nscol - k), rs = nscol - k - bs;
      auto a11 = diag.block(k, k, bs, bs);
      const Index info = ei::llt_inplace<double, Eigen::Lower>::unblocked(a11);
      if (info >= 0) return k + info;
      if (rs == 0) continue;
      double* a21 = x + (k + bs) + k * nsrow;
      trsm_right_lower_t(bs, rs, x + k + k * nsrow, nsrow, a21, nsrow, pack);
      GivenBlocking<1> blocking(rs, rs, bs, false);
      blocking.use(pack);
      Syrk::run(rs, bs, a21, nsrow, a21, nsrow, x + (k + bs) + (k + bs) * nsrow, 1, nsrow, -1.0, blocking);
    }
  }
  for (Index j = 0; j < nscol; ++j)
    if (!std::isfinite(diag(j, j))) return j;
  if (nsrow > nscol) trsm_right_lower_t(nscol, nsrow - nscol, x, nsrow, x + nscol, nsrow, pack);
  return -1;
}

}  // namespace tendril::solvers::detail::dense
