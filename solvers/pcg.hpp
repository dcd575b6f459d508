#pragma once
// Preconditioned conjugate gradients on an abstract symmetric positive definite operator,
// with TBB-parallel vector operations.
#include <cstdint>
#include <functional>
#include <vector>
#include "solvers/cholesky.hpp"
#include "solvers/sparse.hpp"

namespace tendril::solvers {

/// y = A x, with n-vectors. Implementations may run in parallel inside.
class LinearOperator {
 public:
  virtual ~LinearOperator() = default;
  virtual int32_t n() const = 0;
  virtual void apply(const double* x, double* y) const = 0;
};

/// An assembled symmetric CSC matrix (upper triangle) as an operator, TBB-parallel and
/// deterministic (the transpose part is prepared once per pattern in the constructor).
class SymCscOperator final : public LinearOperator {
 public:
  /// Prepares the row-wise layout; the pattern must outlive the operator.
  explicit SymCscOperator(const CscPattern& pattern);
  /// The values array (nnz, in the pattern's order) used by apply; must outlive its use.
  void set_values(const double* values) { values_ = values; }
  int32_t n() const override { return pattern_->n; }
  void apply(const double* x, double* y) const override;
 private:
  const CscPattern* pattern_;
  const double* values_ = nullptr;
  // The strictly-lower part as CSC (the strictly-upper part by rows): entry k of column i is
  // A(lower_rowind_[k], i) = values_[lower_src_[k]], with row > i.
  std::vector<int32_t> lower_colptr_, lower_rowind_, lower_src_;
};

/// z = M^-1 r.
class Preconditioner {
 public:
  virtual ~Preconditioner() = default;
  virtual void apply(const double* r, double* z) const = 0;
};

/// z = D^-1 r with D the diagonal of A.
class JacobiPreconditioner final : public Preconditioner {
 public:
  /// diag: n entries of A's diagonal (must be positive, else std::invalid_argument).
  void set_diagonal(const double* diag, int32_t n);
  void apply(const double* r, double* z) const override;
 private:
  std::vector<double> inv_diag_;
};

/// A (possibly stale) Cholesky factor of an earlier tangent as preconditioner (thesis 3.4).
class CholeskyPreconditioner final : public Preconditioner {
 public:
  explicit CholeskyPreconditioner(const CholeskyFactor* factor) : factor_(factor) {}
  void apply(const double* r, double* z) const override { factor_->solve(r, z, 1); }
 private:
  const CholeskyFactor* factor_;
};

struct PcgOptions {
  double rel_tolerance = 1e-10;  ///< stop when ||r|| <= rel_tolerance * ||b||
  int max_iterations = 10000;
};

struct PcgResult {
  int iterations = 0;
  double rel_residual = 0;  ///< ||b - A x|| / ||b|| (recursively updated) at exit
  bool converged = false;
};

/// Work buffers reused across solves (no allocation once sized).
struct PcgWorkspace {
  std::vector<double> r, z, p, q;
  std::vector<double> partial;  ///< per-block partial sums of the deterministic dot products
};

/// Solves A x = b; x holds the initial guess on entry. The vector operations run in parallel
/// on fixed blocks and reduce block sums in a fixed order, so the result is bit-identical for
/// any thread count (given a deterministic operator and preconditioner). Stops, not
/// converged, on breakdown: p^T A p <= 0 or r^T M^-1 r <= 0 (not SPD), or a non-finite value.
PcgResult pcg_solve(const LinearOperator& a, const Preconditioner& m, const double* b, double* x,
                    const PcgOptions& options, PcgWorkspace& work);

}  // namespace tendril::solvers
