#pragma once
// The native factorization's dense level-3 kernels (C -= A B^T, the panel's LL^T and triangular
// solve) with their packing space supplied by the caller.
//
// Eigen's expression API packs the operands of a matrix product, a triangular solve with a
// matrix right-hand side or a rank-k update into blocks that it allocates on the heap once they
// pass EIGEN_STACK_ALLOCATION_LIMIT (128 KiB): wide supernodes did (136 blocks per
// factorization of a 24,000-tet bar), and no stage may allocate (tests/alloc). These call the
// same Eigen kernels with the blocking sizes the expressions would compute, so the results are
// bitwise those of the expressions (tests/solvers checks it), and read the packing space from a
// workspace sized once per pattern from the *_pack functions.
//
// They use Eigen 3.4's internal kernel interfaces (Debian 12 ships 3.4.0); another Eigen version
// fails to compile here rather than misbehave.
#include <cstddef>
#include <cstdint>

namespace tendril::solvers::detail::dense {

/// Doubles of packing space: a for the left operand's blocks, b for the right one's.
struct PackSize {
  std::size_t a = 0, b = 0;
  void cover(const PackSize& o) {
    a = a > o.a ? a : o.a;
    b = b > o.b ? b : o.b;
  }
};

/// Packing space, 64-byte aligned, of `capacity` doubles each.
struct Pack {
  double* a = nullptr;
  double* b = nullptr;
  PackSize capacity;
};

/// What gemm_nt needs for a rows x cols result of inner dimension depth.
PackSize gemm_nt_pack(int64_t rows, int64_t cols, int64_t depth);

/// c (rows x cols, column-major, leading dimension ldc) -= a * b^T, or = a * b^T when `assign`,
/// with a rows x depth (lda) and b cols x depth (ldb), both column-major.
void gemm_nt(int64_t rows, int64_t cols, int64_t depth, const double* a, int64_t lda, const double* b, int64_t ldb,
             double* c, int64_t ldc, bool assign, Pack pack);

/// What panel_llt needs for an nsrow x nscol panel.
PackSize panel_llt_pack(int64_t nsrow, int64_t nscol);

/// In place on the column-major nsrow x nscol panel x (leading dimension nsrow): L11 L11^T of its
/// top nscol x nscol block (lower triangle, Eigen's blocked LL^T), then the rows below times
/// L11^-T. Returns -1, or the column where the block is not positive definite.
int64_t panel_llt(double* x, int64_t nsrow, int64_t nscol, Pack pack);

}  // namespace tendril::solvers::detail::dense
