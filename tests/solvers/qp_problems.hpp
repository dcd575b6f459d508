#pragma once
// Random dense QPs for the QP solver tests, with a KKT checker.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "solvers/qp.hpp"

namespace tendril::solvers::test {

constexpr double kQpInf = std::numeric_limits<double>::infinity();

struct OwnedQp {
  int n = 0, m = 0;
  std::vector<double> q, c, lb, ub, a, lo, hi;
  Eigen::MatrixXd j;  ///< Q = J^T J when built so (rank rows)
  QpProblem view() const { return {n, m, q.data(), c.data(), lb.data(), ub.data(), a.data(), lo.data(), hi.data()}; }
  Eigen::Map<const Eigen::MatrixXd> qm() const { return {q.data(), n, n}; }
  Eigen::Map<const Eigen::MatrixXd> am() const { return {a.data(), m, n}; }
};

/// Feasible by construction (around a random point); Q = J^T J with J rank x n (rank = n:
/// definite), c = J^T d so that f is bounded below; bounds and row limits are infinite with
/// probability p_inf, equalities with probability p_eq.
inline OwnedQp random_qp(std::mt19937& rng, int n, int m, int rank, double p_inf = 0.3,
                         double p_eq = 0.08) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0, 1);
  OwnedQp p;
  p.n = n;
  p.m = m;
  p.j = Eigen::MatrixXd(rank, n);
  for (int i = 0; i < rank; ++i)
    for (int l = 0; l < n; ++l) p.j(i, l) = g(rng);
  const Eigen::MatrixXd q = p.j.transpose() * p.j;
  p.q.assign(q.data(), q.data() + n * n);
  Eigen::VectorXd d(rank);
  for (int i = 0; i < rank; ++i) d(i) = 3 * g(rng);
  const Eigen::VectorXd c = p.j.transpose() * d;
  p.c.assign(c.data(), c.data() + n);
  Eigen::VectorXd xf(n);
  for (int l = 0; l < n; ++l) xf(l) = g(rng);
  p.lb.resize(n);
  p.ub.resize(n);
  for (int l = 0; l < n; ++l) {
    p.lb[l] = u(rng) < p_inf ? -kQpInf : xf(l) - 2 * u(rng);
    p.ub[l] = u(rng) < p_inf ? kQpInf : xf(l) + 2 * u(rng);
    if (u(rng) < p_eq) p.lb[l] = p.ub[l] = xf(l);
  }
  p.a.resize(static_cast<size_t>(m) * n);
  for (auto& v : p.a) v = g(rng);
  const Eigen::VectorXd ax = p.am() * xf;
  p.lo.resize(m);
  p.hi.resize(m);
  for (int i = 0; i < m; ++i) {
    p.lo[i] = u(rng) < p_inf ? -kQpInf : ax(i) - 2 * u(rng);
    p.hi[i] = u(rng) < p_inf ? kQpInf : ax(i) + 2 * u(rng);
    if (u(rng) < p_eq) p.lo[i] = p.hi[i] = ax(i);
  }
  return p;
}

/// Worst relative KKT residuals of (x, states, multipliers).
struct KktError {
  double primal = 0, dual_sign = 0, complementarity = 0, stationarity = 0;
  double worst() const { return std::max({primal, dual_sign, complementarity, stationarity}); }
};

inline KktError kkt_error(const OwnedQp& p, const Eigen::VectorXd& x, const QpSolver& s) {
  const int n = p.n, m = p.m;
  KktError e;
  const double sx = std::max(1.0, x.lpNorm<Eigen::Infinity>());
  const double sg = p.qm().cwiseAbs().maxCoeff() * sx * n +
                    Eigen::Map<const Eigen::VectorXd>(p.c.data(), n).lpNorm<Eigen::Infinity>() + 1e-300;
  const double* nu = s.multipliers_bounds();
  const double* mu = s.multipliers_rows();
  Eigen::VectorXd r = p.qm() * x + Eigen::Map<const Eigen::VectorXd>(p.c.data(), n);
  auto check = [&](double v, double lo, double hi, double norm, int8_t st, double mult) {
    e.primal = std::max({e.primal, (lo - v) / (norm * sx), (v - hi) / (norm * sx)});
    const double ms = mult * norm / sg;  // multiplier of the normalized constraint, relative
    if (st == kQpLower || st == kQpFree) e.dual_sign = std::max(e.dual_sign, -ms);
    if (st == kQpUpper || st == kQpFree) e.dual_sign = std::max(e.dual_sign, ms);
    if (st == kQpFree) e.complementarity = std::max(e.complementarity, std::abs(ms));
    const double gap = st == kQpLower ? v - lo : st == kQpUpper ? hi - v : st == kQpEquality ? v - lo : 0;
    e.complementarity = std::max(e.complementarity, std::abs(gap) / (norm * sx));
  };
  for (int l = 0; l < n; ++l) {
    check(x(l), p.lb[l], p.ub[l], 1, s.bound_state()[l], nu[l]);
    r(l) -= nu[l];
  }
  const Eigen::VectorXd ax = p.am() * x;
  for (int i = 0; i < m; ++i) {
    check(ax(i), p.lo[i], p.hi[i], p.am().row(i).norm(), s.row_state()[i], mu[i]);
    r -= p.am().row(i).transpose() * mu[i];
  }
  e.stationarity = r.lpNorm<Eigen::Infinity>() / sg;
  return e;
}

inline double qp_objective(const OwnedQp& p, const Eigen::VectorXd& x) {
  return 0.5 * x.dot(p.qm() * x) + x.dot(Eigen::Map<const Eigen::VectorXd>(p.c.data(), p.n));
}

}  // namespace tendril::solvers::test
