#include "solvers/gmres.hpp"

#include <algorithm>
#include <cmath>

namespace tendril::solvers {

namespace {

double dot(const double* a, const double* b, std::size_t n) {
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

}  // namespace

GmresResult gmres_solve(const LinearOperator& a, const Preconditioner& m, const double* b, double* x,
                        const GmresOptions& options, GmresWorkspace& work) {
  const std::size_t n = std::size_t(a.n());
  const int k = std::max(1, options.max_iterations);
  work.v.resize((std::size_t(k) + 1) * n);
  work.h.assign((std::size_t(k) + 1) * k, 0.0);
  work.cs.assign(k, 0.0);
  work.sn.assign(k, 0.0);
  work.g.assign(std::size_t(k) + 1, 0.0);
  work.y.resize(k);
  work.w.resize(n);
  work.z.resize(n);
  GmresResult res;
  const double bnorm = std::sqrt(dot(b, b, n));
  if (bnorm == 0) {
    std::fill(x, x + n, 0.0);
    res.converged = true;
    return res;
  }
  // r0 = b - A x0 into v_0
  double* v0 = work.v.data();
  a.apply(x, v0);
  for (std::size_t i = 0; i < n; ++i) v0[i] = b[i] - v0[i];
  double beta = std::sqrt(dot(v0, v0, n));
  res.rel_residual = beta / bnorm;
  if (!std::isfinite(beta)) return res;
  if (res.rel_residual <= options.rel_tolerance) {
    res.converged = true;
    return res;
  }
  for (std::size_t i = 0; i < n; ++i) v0[i] /= beta;
  work.g[0] = beta;
  auto h = [&](int i, int j) -> double& { return work.h[std::size_t(j) * (k + 1) + i]; };
  int j = 0;
  for (; j < k; ++j) {
    // w = A M^-1 v_j, orthogonalized against v_0..v_j (modified Gram-Schmidt)
    m.apply(work.v.data() + std::size_t(j) * n, work.z.data());
    a.apply(work.z.data(), work.w.data());
    for (int i = 0; i <= j; ++i) {
      const double* vi = work.v.data() + std::size_t(i) * n;
      const double hij = dot(work.w.data(), vi, n);
      h(i, j) = hij;
      for (std::size_t l = 0; l < n; ++l) work.w[l] -= hij * vi[l];
    }
    const double hn = std::sqrt(dot(work.w.data(), work.w.data(), n));
    if (!std::isfinite(hn)) break;  // the update below uses the j good columns only
    h(j + 1, j) = hn;
    if (hn > 0) {
      double* vn = work.v.data() + std::size_t(j + 1) * n;
      for (std::size_t l = 0; l < n; ++l) vn[l] = work.w[l] / hn;
    }
    // the earlier Givens rotations on the new column, then one that zeroes h(j + 1, j)
    for (int i = 0; i < j; ++i) {
      const double t = work.cs[i] * h(i, j) + work.sn[i] * h(i + 1, j);
      h(i + 1, j) = -work.sn[i] * h(i, j) + work.cs[i] * h(i + 1, j);
      h(i, j) = t;
    }
    const double d = std::hypot(h(j, j), h(j + 1, j));
    work.cs[j] = d > 0 ? h(j, j) / d : 1.0;
    work.sn[j] = d > 0 ? h(j + 1, j) / d : 0.0;
    h(j, j) = d;
    h(j + 1, j) = 0;
    work.g[j + 1] = -work.sn[j] * work.g[j];
    work.g[j] = work.cs[j] * work.g[j];
    res.iterations = j + 1;
    res.rel_residual = std::abs(work.g[j + 1]) / bnorm;
    if (d == 0) {  // a singular preconditioned operator: the Krylov space gives nothing more
      res.rel_residual = std::abs(work.g[j]) / bnorm;
      break;
    }
    if (res.rel_residual <= options.rel_tolerance || hn == 0) {
      ++j;
      res.converged = true;  // to the tolerance, or exactly (hn == 0: the Krylov space is invariant)
      break;
    }
  }
  const int used = std::min(j, k);
  if (used == 0) return res;
  // y = R^-1 g, x += M^-1 V y
  for (int i = used - 1; i >= 0; --i) {
    double s = work.g[i];
    for (int l = i + 1; l < used; ++l) s -= h(i, l) * work.y[l];
    work.y[i] = h(i, i) != 0 ? s / h(i, i) : 0.0;
  }
  std::fill(work.w.begin(), work.w.end(), 0.0);
  for (int i = 0; i < used; ++i) {
    const double* vi = work.v.data() + std::size_t(i) * n;
    for (std::size_t l = 0; l < n; ++l) work.w[l] += work.y[i] * vi[l];
  }
  m.apply(work.w.data(), work.z.data());
  for (std::size_t l = 0; l < n; ++l) x[l] += work.z[l];
  return res;
}

}  // namespace tendril::solvers
