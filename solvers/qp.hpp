#pragma once
// Small dense convex QP for the inverse model (actuator multipliers, thesis inverse model):
//   minimize 1/2 x^T Q x + c^T x  subject to  lb <= x <= ub,  a_lo <= A x <= a_hi,
// Q symmetric positive semi-definite (n x n), A m x n, entries of the limits may be infinite,
// a row (or bound) with equal limits is an equality.
//
// Method: primal active-set with a null-space step (Householder QR of the working rows, the
// reduced Hessian by Cholesky or, when singular, by a Jacobi eigen-decomposition). It is the
// limit eps -> 0+ of the primal active-set method on f(x) + eps/2 ||x||^2, so it minimizes the
// pair (f(x), ||x||^2) lexicographically: the multipliers are checked at order 1 (Q x + c) and,
// for constraints with zero multiplier, at order eps (x itself).
//
// Which solution: among all minimizers, the one of least Euclidean norm ||x||_2 (unique and
// independent of warm start and iteration path). With no active constraints this is
// -pinv(Q) c. When the constraints are infeasible, among the points of least violation the
// same rule applies (least f, then least norm).
//
// Infeasibility: bounds are hard and rows are softened. The solver minimizes
// sum_i dist(A_i x, [a_lo_i, a_hi_i])^2 over the box, then f over the least-violation points
// (the row violations s are unique; the rows are shifted by s and the QP is solved again).
// A bound pair with lb > ub (or a row with a_lo > a_hi) is replaced by the equality at its
// midpoint. NaN limits count as infinite; use check_qp_bounds to reject such input first.
//
// Tolerances are relative: feasibility 1e-9 * max(1, |limits|, |x|) in row-normalized
// distance, multipliers 1e-9 * (|Q| |x| + |c|), reduced-Hessian rank 1e-10 * ||Q||_F.
// After the first solve with a given (n, m) the solver allocates nothing.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tendril::solvers {

/// A QP in caller memory. lb/ub may be null (all infinite); a/a_lo/a_hi may be null when m = 0.
struct QpProblem {
  int n = 0, m = 0;
  const double* q = nullptr;     ///< n x n col-major, symmetric PSD
  const double* c = nullptr;     ///< n
  const double* lb = nullptr;    ///< n
  const double* ub = nullptr;    ///< n
  const double* a = nullptr;     ///< m x n col-major
  const double* a_lo = nullptr;  ///< m
  const double* a_hi = nullptr;  ///< m
  /// false: skip the least-norm refinement (order-eps drops) where the caller knows Q to be
  /// positive definite on the feasible set, so that the minimizer is unique anyway (it then
  /// costs drops and re-adds of weakly active constraints, and no change of x)
  bool least_norm = true;
};

enum class QpStatus {
  Optimal,        ///< feasible, KKT satisfied
  Infeasible,     ///< least-violation point returned (QpResult::violation > 0)
  Unbounded,      ///< f unbounded below on the feasible set; x is the last feasible iterate
  MaxIterations,  ///< iteration limit; x is the last (feasible or least-violation) iterate
  /// a minimizer of f on the feasible set (KKT at order 1), but the least-norm refinement (the
  /// order-eps drops) hit its cap of n + m drops: x may not be the least-norm minimizer
  NotLeastNorm,
};

/// "optimal", "infeasible", "unbounded", "max_iterations", "not_least_norm".
const char* qp_status_name(QpStatus s);

struct QpResult {
  QpStatus status = QpStatus::Optimal;
  int iterations = 0;    ///< active-set iterations over all phases
  double objective = 0;  ///< 1/2 x^T Q x + c^T x at the returned x
  /// ||v||_2 over the given limits, v_i = max(0, lo_i - r_i, r_i - hi_i) for rows r = A x and
  /// bounds r = x; 0 up to the feasibility tolerance when Optimal.
  double violation = 0;
};

/// Empty when the limits are consistent, else a message naming the first entry with
/// lb > ub, a_lo > a_hi or NaN (in q, c, limits or A).
std::string check_qp_bounds(const QpProblem& problem);

/// Active-set states: -1 at lower, +1 at upper, 2 equality, 0 not in the working set.
constexpr int8_t kQpFree = 0, kQpLower = -1, kQpUpper = 1, kQpEquality = 2;

/// Reusable solver with its workspace. Not thread-safe; one per thread.
class QpSolver {
 public:
  QpSolver();
  ~QpSolver();
  QpSolver(QpSolver&&) noexcept;
  QpSolver& operator=(QpSolver&&) noexcept;
  QpSolver(const QpSolver&) = delete;
  QpSolver& operator=(const QpSolver&) = delete;

  /// Solves; x (n) is the warm point on entry when warm_start (else ignored) and the solution
  /// on exit. warm_start starts from the last call's working set (or set_working_set's),
  /// kept where still consistent; it is ignored after a change of (n, m).
  QpResult solve(const QpProblem& problem, double* x, bool warm_start);
  /// Sets the working set used by the next solve with warm_start: bounds (n) and rows (m).
  void set_working_set(int n, int m, const int8_t* bounds, const int8_t* rows);

  /// Final state of each bound (n) / row (m) after the last solve.
  const std::vector<int8_t>& bound_state() const;
  const std::vector<int8_t>& row_state() const;
  /// Multipliers nu (n) / mu (m) with Q x + c - A^T mu - nu = 0: >= 0 at lower, <= 0 at
  /// upper, 0 off the working set (for Infeasible: of the shifted rows).
  const double* multipliers_bounds() const;
  const double* multipliers_rows() const;
  /// Number of times the workspace was sized (1 after any number of solves of one size).
  int workspace_allocations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tendril::solvers
