#pragma once
// The inertia of a sparse symmetric matrix (how many eigenvalues are negative, zero, positive)
// from an LDL^T factorization: by Sylvester's law of inertia it is the inertia of D. Used to tell a
// limit point (the tangent has lost definiteness, or nearly) from an iteration that stalled.
#include <cstdint>

#include "solvers/sparse.hpp"

namespace tendril::solvers {

struct Inertia {
  bool factored = false;  ///< the LDL^T factorization exists (false: a zero pivot stopped it)
  int64_t negative = 0, zero = 0, positive = 0;
  double smallest_pivot = 0;  ///< the smallest |D_ii| over the largest (0 with a zero pivot)
};

/// The inertia of the symmetric matrix stored as its upper triangle (simplicial LDL^T with a
/// fill-reducing ordering; no pivoting, so a zero pivot on an indefinite matrix ends it with
/// factored = false). A pivot counts as zero when |D_ii| <= 1e-13 max |D|. With `rhs`, also
/// solves A x = rhs with the same factors (x untouched when not factored).
Inertia ldlt_inertia(const SymCsc& a, const double* rhs = nullptr, double* x = nullptr);

}  // namespace tendril::solvers
