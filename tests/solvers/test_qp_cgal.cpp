// Optimal objective values of the QP solver against CGAL's exact QP solver (Gmpzf arithmetic).
// Compiled only with TENDRIL_HAVE_CGAL (header-only CGAL from libcgal-dev, linked with -lgmp);
// without it this file is empty.
#ifdef TENDRIL_HAVE_CGAL
#include <gtest/gtest.h>

#include <CGAL/Gmpzf.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include "qp_problems.hpp"

namespace tendril::solvers {
namespace {

using test::OwnedQp;

// CGAL's optimum of p (exact in the double input data), rounded to double; NaN when CGAL finds
// the data infeasible (equalities rounded to doubles can be inconsistent in exact arithmetic).
double cgal_objective(const OwnedQp& p) {
  CGAL::Quadratic_program<double> qp(CGAL::SMALLER, false, 0, false, 0);
  for (int j = 0; j < p.n; ++j) {
    if (std::isfinite(p.lb[j])) qp.set_l(j, true, p.lb[j]);
    if (std::isfinite(p.ub[j])) qp.set_u(j, true, p.ub[j]);
    qp.set_c(j, p.c[j]);
    for (int i = j; i < p.n; ++i) qp.set_d(i, j, p.q[i + j * p.n]);  // CGAL takes 2D with objective x^T D x
  }
  int row = 0;
  for (int i = 0; i < p.m; ++i)
    for (int side = 0; side < 2; ++side) {
      const double v = side ? p.hi[i] : p.lo[i];
      if (!std::isfinite(v) || (side && p.lo[i] == p.hi[i])) continue;
      for (int j = 0; j < p.n; ++j) qp.set_a(j, row, p.a[i + j * p.m]);
      qp.set_b(row, v);
      qp.set_r(row, p.lo[i] == p.hi[i] ? CGAL::EQUAL : side ? CGAL::SMALLER : CGAL::LARGER);
      ++row;
    }
  const auto sol = CGAL::solve_quadratic_program(qp, CGAL::Gmpzf());
  EXPECT_FALSE(sol.is_unbounded());
  if (sol.is_infeasible()) return std::nan("");
  return CGAL::to_double(sol.objective_value());
}

// 300 random feasible QPs (definite and semi-definite, n <= 8, m <= 10, equalities and
// infinite limits mixed; Q = J^T J with J on a 1/4 grid, exactly PSD): optimal objectives
// agree to 1e-9 relative to 1 + |f|; problems CGAL finds exactly infeasible are skipped.
TEST(QpCgal, ObjectiveMatchesExactSolver) {
  std::mt19937 rng(4242);
  QpSolver s;
  int compared = 0;
  for (int t = 0; t < 300; ++t) {
    const int n = 1 + static_cast<int>(rng() % 8), m = static_cast<int>(rng() % 11);
    const int rank = t % 2 && n > 1 ? 1 + static_cast<int>(rng() % (n - 1)) : n;
    OwnedQp p = test::random_qp(rng, n, m, rank);
    // Q must be PSD exactly for CGAL: J on a 1/4 grid makes J^T J exact in doubles.
    p.j = (4 * p.j).array().round() / 4;
    const Eigen::MatrixXd q = p.j.transpose() * p.j;
    p.q.assign(q.data(), q.data() + n * n);
    const Eigen::VectorXd c = p.j.transpose() * Eigen::VectorXd::LinSpaced(rank, -2, 3);
    p.c.assign(c.data(), c.data() + n);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    const QpResult r = s.solve(p.view(), x.data(), false);
    ASSERT_EQ(r.status, QpStatus::Optimal);
    const double ref = cgal_objective(p);
    if (std::isnan(ref)) continue;
    ++compared;
    EXPECT_NEAR(r.objective, ref, 1e-9 * (1 + std::abs(ref))) << "problem " << t;
  }
  EXPECT_GT(compared, 250);
}

}  // namespace
}  // namespace tendril::solvers
#endif
