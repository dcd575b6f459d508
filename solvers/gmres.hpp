#pragma once
// Right-preconditioned GMRES (Saad and Schultz) on an abstract, possibly nonsymmetric operator:
// the exact Jacobian of SOFA's `large` forces, preconditioned by the Cholesky factor of the
// symmetric polar Hessian beside it (engine/step/exact_jacobian.cpp). Serial, deterministic.
#include <cstdint>
#include <vector>

#include "solvers/pcg.hpp"

namespace tendril::solvers {

struct GmresOptions {
  double rel_tolerance = 1e-10;  ///< stop when ||b - A x|| <= rel_tolerance * ||b||
  int max_iterations = 30;       ///< Krylov dimension; no restart
};

struct GmresResult {
  int iterations = 0;
  double rel_residual = 0;  ///< ||b - A x|| / ||b|| at exit (the Arnoldi estimate)
  bool converged = false;
};

/// Work buffers reused across solves (no allocation once sized for n and max_iterations).
struct GmresWorkspace {
  std::vector<double> v;   ///< (k + 1) x n Krylov basis
  std::vector<double> h;   ///< (k + 1) x k Hessenberg matrix, column-major
  std::vector<double> cs, sn, g, y, w, z;
};

/// Solves A x = b; x holds the initial guess on entry and the best iterate of the Krylov space
/// on exit: GMRES minimizes ||b - A x|| over x0 + M^-1 K_k, so the returned x is never worse than
/// x0 in that norm, converged or not. Stops, not converged, on a non-finite value (x keeps x0).
GmresResult gmres_solve(const LinearOperator& a, const Preconditioner& m, const double* b, double* x,
                        const GmresOptions& options, GmresWorkspace& work);

}  // namespace tendril::solvers
