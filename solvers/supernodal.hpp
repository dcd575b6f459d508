#pragma once
// Tendril's own supernodal LL^T (FactorKind::Native): the numeric factorization and the
// triangular solves over a supernodal structure taken from a symbolic analysis (CHOLMOD's, with
// its relaxed amalgamation), in the permuted ordering. Left-looking: each supernode gathers the
// updates of its descendants, precomputed once per pattern as a list of dense blocks with their
// target positions, then factors its diagonal block and solves its off-diagonal panel. All the
// arithmetic is dense (Eigen kernels on blocks, solvers/dense_kernels.hpp), there is no call
// into BLAS, nothing allocated per factorization, no shared mutable state: distinct factors run concurrently and scale.
//
// Layout: supernode t owns columns super[t] .. super[t+1]-1 (nscol of them) and the row list
// rows[rowptr[t] .. rowptr[t+1]) (nsrow entries, its own columns first, ascending); its values
// are a column-major nsrow x nscol panel at lx + xptr[t]. Only the lower triangle of the panel's
// top nscol x nscol block is meaningful (the upper one holds scratch).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include "solvers/dense_kernels.hpp"
#include "solvers/sparse.hpp"

namespace tendril::solvers::detail {

/// 64-byte aligned storage. Every buffer the native kernels read or write starts on the same
/// alignment in every State, so the vectorized kernels take the same path (the same rounding)
/// whichever State or thread runs a sample: results do not depend on the thread count.
template <class T>
struct Aligned64Allocator {
  using value_type = T;
  Aligned64Allocator() = default;
  template <class U>
  Aligned64Allocator(const Aligned64Allocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = ((n * sizeof(T) + 63) / 64) * 64;
    void* p = std::aligned_alloc(64, bytes == 0 ? 64 : bytes);
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { std::free(p); }
  template <class U>
  bool operator==(const Aligned64Allocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const Aligned64Allocator<U>&) const noexcept { return false; }
};
using AlignedVector = std::vector<double, Aligned64Allocator<double>>;

/// The update of target supernode t by descendant d: rows d.rows[first .. first + nrows) of d's
/// panel (L1, nrows x nscol_d) times its first ncols rows (L2) transposed, subtracted from t at
/// target-relative rows rel[rel_offset + i] and columns rel[rel_offset + j] (j < ncols), or, when
/// `contiguous`, from the dense block starting at row and column `rel0` of t's panel.
struct SupernodalUpdate {
  int32_t source = 0;
  int32_t first = 0;
  int32_t ncols = 0;
  int32_t nrows = 0;
  int64_t rel_offset = 0;
  int32_t rel0 = 0;
  bool contiguous = false;
};

struct SupernodalPlan {
  int32_t n = 0;
  int32_t nsuper = 0;
  std::vector<int32_t> super;   ///< nsuper + 1: first column of each supernode
  std::vector<int32_t> rowptr;  ///< nsuper + 1: offsets into rows
  std::vector<int32_t> rows;    ///< row indices of each supernode (permuted ordering)
  std::vector<int64_t> xptr;    ///< nsuper + 1: offset of each panel in the factor's values
  std::vector<int32_t> uptr;    ///< nsuper + 1: updates[uptr[t] .. uptr[t+1]) target t
  std::vector<SupernodalUpdate> updates;
  std::vector<int32_t> rel;     ///< target-relative positions of the non-contiguous updates
  std::vector<int64_t> a_to_x;  ///< entry p of the unpermuted matrix -> index in the factor values
  std::size_t update_buffer = 0;  ///< doubles of the largest non-contiguous update block
  std::size_t max_below = 0;      ///< the largest nsrow - nscol (solve workspace per rhs)
  dense::PackSize pack;           ///< the dense kernels' packing space (the largest need)
  double flops = 0;               ///< multiply-adds of one factorization, padding included
  int64_t xsize() const { return xptr.empty() ? 0 : xptr.back(); }
  /// Doubles of supernodal_factorize's workspace: the update block, then the packing space,
  /// each part starting on 64 bytes.
  std::size_t factor_work() const { return round8(update_buffer) + round8(pack.a) + round8(pack.b); }
  static std::size_t round8(std::size_t n) { return (n + 7) / 8 * 8; }
};

/// The plan from a supernodal structure (nsuper supernodes: super nsuper + 1, pi nsuper + 1,
/// s the row indices, as in CHOLMOD's cholmod_factor) of the permuted lower-triangle pattern
/// `lower`, with a_scatter mapping each entry of the original matrix to its entry in `lower`.
SupernodalPlan make_supernodal_plan(int32_t nsuper, const int32_t* super, const int32_t* pi, const int32_t* s,
                                    const CscPattern& lower, const std::vector<int32_t>& a_scatter);

/// Factorizes the original matrix's values (in its pattern's order) into lx (plan.xsize()),
/// with work of plan.factor_work() doubles, 64-byte aligned; allocates nothing. Returns -1, or the permuted column where
/// the matrix is not (numerically) positive definite, a non-finite value included.
int32_t supernodal_factorize(const SupernodalPlan& plan, const double* a_values, double* lx, double* work);

/// Y := L^-1 Y for Y column-major n x nrhs (permuted ordering); work: plan.max_below * nrhs.
/// Supernodes whose block of Y is still zero are skipped, so sparse right-hand sides (the
/// constraint rows H^T) only touch the paths from their nonzeros to the root.
void supernodal_forward(const SupernodalPlan& plan, const double* lx, double* y, int nrhs, double* work);

/// Y := L^-T Y for Y column-major n x nrhs (permuted ordering); work: plan.max_below * nrhs.
void supernodal_backward(const SupernodalPlan& plan, const double* lx, double* y, int nrhs, double* work);

/// Smallest and largest diagonal entry of a factor.
void supernodal_diagonal_range(const SupernodalPlan& plan, const double* lx, double& lo, double& hi);

}  // namespace tendril::solvers::detail
