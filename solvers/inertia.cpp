#include "solvers/inertia.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>

namespace tendril::solvers {

Inertia ldlt_inertia(const SymCsc& a, const double* rhs, double* x) {
  const CscPattern& p = *a.pattern;
  Eigen::SparseMatrix<double> m(p.n, p.n);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(p.nnz());
  for (int32_t c = 0; c < p.n; ++c)
    for (int32_t k = p.colptr[c]; k < p.colptr[c + 1]; ++k) entries.emplace_back(p.rowind[k], c, a.values[k]);
  m.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper> ldlt(m);
  Inertia out;
  if (ldlt.info() != Eigen::Success) return out;
  const Eigen::VectorXd d = ldlt.vectorD();
  if (!d.allFinite()) return out;
  out.factored = true;
  const double largest = d.cwiseAbs().maxCoeff();
  double smallest = largest;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const double v = d[i];
    smallest = std::min(smallest, std::abs(v));
    if (std::abs(v) <= 1e-13 * largest) ++out.zero;
    else if (v < 0) ++out.negative;
    else ++out.positive;
  }
  out.smallest_pivot = largest > 0 ? smallest / largest : 0;
  if (rhs && x && out.zero == 0) {
    const Eigen::VectorXd y = ldlt.solve(Eigen::Map<const Eigen::VectorXd>(rhs, p.n));
    Eigen::Map<Eigen::VectorXd>(x, p.n) = y;
  }
  return out;
}

}  // namespace tendril::solvers
