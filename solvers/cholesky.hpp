#pragma once
// Sparse Cholesky through CHOLMOD. The symbolic analysis (ordering, elimination tree,
// supernodes) is done once per Model and shared read-only; every State owns a numeric
// factor that is refactorized each step. L L^T = P A P^T, always in LL^T form (simplicial
// factors are computed as LL^T too), so Y = L^-1 P B satisfies Y^T Y = B^T A^-1 B.
//
// The permutation P is applied by Tendril, not by CHOLMOD: the symbolic analysis stores P and
// the pattern of P A P^T, and each factorize scatters A's values into that pattern (a
// preallocated array) and factorizes it in CHOLMOD's natural ordering. This removes the two
// permuted copies of A that cholmod_factorize would otherwise allocate per call. After the
// first factorize and the first solve with a given nrhs, the solves allocate nothing in Tendril's
// code (tests/alloc). Still allocating per call: CHOLMOD's supernodal numeric factorization (its
// update buffer, and libgomp for its OpenMP regions), CHOLMOD's simplicial solve (two blocks), and
// the native factorization's Eigen level-3 kernels for panels above 128 KiB (open).
#include <cstdint>
#include <memory>
#include <string>
#include "solvers/sparse.hpp"

namespace tendril::solvers {

/// Supernodal and Simplicial are CHOLMOD's; Native is Tendril's own supernodal LL^T over the same
/// symbolic structure with dense Eigen block kernels (solvers/supernodal.hpp): no BLAS calls, so
/// it is fast on robot-sized tangents and scales across TBB workers.
enum class FactorKind { Auto, Supernodal, Simplicial, Native };
enum class Ordering { Auto, Amd, Metis, Natural };

struct CholeskyOptions {
  FactorKind kind = FactorKind::Auto;  ///< Auto: the calibrated size rule of choose_factor_kind
  /// Auto: CHOLMOD's default (nmethods = 0): AMD, and METIS too when AMD's ordering has
  /// flops/nnz(L) >= 500 and nnz(L)/nnz(A) >= 5, keeping the one with the smaller nnz(L).
  /// Natural keeps the given order up to an elimination-tree postorder (no fill change).
  Ordering ordering = Ordering::Auto;
};

/// "auto", "supernodal", "simplicial" or "native".
const char* factor_kind_name(FactorKind kind);
/// The kind named by factor_kind_name (std::invalid_argument otherwise).
FactorKind parse_factor_kind(const std::string& name);
/// "auto", "amd", "metis" or "natural".
const char* ordering_name(Ordering o);
/// The ordering named by ordering_name (std::invalid_argument otherwise).
Ordering parse_ordering(const std::string& name);

/// The calibrated deterministic rule (bench/bench_cholesky.cpp) choosing the factorization kind
/// from the pattern (runs an AMD analysis of it).
FactorKind choose_factor_kind(const CscPattern& pattern);
/// The same rule from the statistics of an ordering: flops and nnz(L) of its LL^T.
FactorKind choose_factor_kind(double flops, double nnz_factor);

/// Statistics of a symbolic analysis.
struct FactorStats {
  FactorKind kind = FactorKind::Auto;  ///< resolved kind
  Ordering ordering = Ordering::Auto;  ///< resolved ordering
  double nnz_factor = 0;               ///< nonzeros of L (sum of column counts, diagonal included)
  double flops = 0;                    ///< sum over columns of count^2: flops of one factorization
};

class CholeskySymbolic;  // opaque, defined in cholesky.cpp

/// Symbolic analysis of a pattern, shared by many numeric factors (thread-safe to share).
/// Throws std::invalid_argument for a malformed pattern, std::runtime_error if CHOLMOD fails.
std::shared_ptr<const CholeskySymbolic> analyze_cholesky(const CscPattern& pattern,
                                                         const CholeskyOptions& options = {});
/// The statistics of an analysis.
FactorStats factor_stats(const CholeskySymbolic& symbolic);

/// A numeric factor owned by one State. Not thread-safe; one per thread/State. Distinct
/// factors of one symbolic analysis may be used concurrently.
class CholeskyFactor {
 public:
  explicit CholeskyFactor(std::shared_ptr<const CholeskySymbolic> symbolic);
  ~CholeskyFactor();
  CholeskyFactor(CholeskyFactor&&) noexcept;
  CholeskyFactor& operator=(CholeskyFactor&&) noexcept;
  CholeskyFactor(const CholeskyFactor&) = delete;
  CholeskyFactor& operator=(const CholeskyFactor&) = delete;

  /// Numeric refactorization of A (same pattern as analysed). Returns false when A is not
  /// positive definite (then failed_column() says where); the factor is then unusable until
  /// the next successful factorize.
  bool factorize(const SymCsc& a);
  /// Original (unpermuted) index of the column where the last factorize broke down, else -1.
  int32_t failed_column() const;
  /// True after a successful factorize.
  bool valid() const;
  /// CHOLMOD's cheap reciprocal condition estimate (min/max of diag(L))^2 of a valid factor:
  /// near machine epsilon means numerically singular even when the factorization succeeded.
  double rcond() const;

  /// X = A^-1 B for nrhs right-hand sides, column-major n x nrhs (b and x may alias).
  void solve(const double* b, double* x, int nrhs = 1) const;
  /// Y = L^-1 P B (forward solve, permutation included), column-major n x nrhs, so that
  /// Y^T Y = B^T A^-1 B (b and y may alias).
  void solve_forward(const double* b, double* y, int nrhs = 1) const;
  /// X = P^T L^-T Y (backward solve, permutation included): solve_backward(solve_forward(B))
  /// = A^-1 B (y and x may alias).
  void solve_backward(const double* y, double* x, int nrhs = 1) const;

  /// Dimension of the factored matrix.
  int32_t n() const;
  /// The shared analysis this factor was made from.
  const CholeskySymbolic& symbolic() const;
  /// Number of objects CHOLMOD currently holds allocated for this factor (for tests).
  std::size_t cholmod_allocations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The BLAS CHOLMOD calls, as reported by the library (e.g. "OpenBLAS 0.3.21 ... pthread"),
/// with the path of the loaded library that provides dgemm_.
std::string blas_description();
/// Sets the BLAS thread count (1 inside TBB workers to avoid oversubscribing the cores);
/// a no-op for a BLAS without a known thread-count entry point.
void set_blas_threads(int n);
/// Enables or disables OpenMP parallel regions process-wide (omp_set_max_active_levels; a
/// no-op without an OpenMP runtime). Debian's CHOLMOD opens a 4-thread OpenMP team, fixed at
/// its compile time, in every supernodal factorization: disabled, small and mid-size
/// supernodal factorizations run 2-3x faster on 2 cores and TBB workers are not
/// oversubscribed (bench/bench_cholesky.cpp). Tendril itself uses TBB, not OpenMP.
void set_cholmod_openmp(bool enabled);

}  // namespace tendril::solvers
