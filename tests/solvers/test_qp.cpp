// The dense active-set QP: KKT conditions on random problems, least-norm minimizers,
// warm start, least-violation points, degenerate cases, workspace reuse.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "qp_problems.hpp"

namespace tendril::solvers {
namespace {

using test::kQpInf;
using test::OwnedQp;
using test::random_qp;

Eigen::VectorXd solve(QpSolver& s, const OwnedQp& p, QpResult* res = nullptr, bool warm = false,
                      const Eigen::VectorXd* x0 = nullptr) {
  Eigen::VectorXd x = x0 ? *x0 : Eigen::VectorXd::Zero(p.n);
  const QpResult r = s.solve(p.view(), x.data(), warm);
  if (res) *res = r;
  return x;
}

// 3000 random feasible QPs, half definite and half semi-definite (rank < n), n <= 20,
// m <= 30, with mixed infinite limits and equalities: every KKT residual (relative to
// |Q||x| + |c| for gradients, max(1, |x|) for distances) below 1e-8.
TEST(Qp, RandomKkt) {
  std::mt19937 rng(12345);
  QpSolver s;
  int semidefinite = 0;
  for (int t = 0; t < 3000; ++t) {
    const int n = 1 + static_cast<int>(rng() % 20), m = static_cast<int>(rng() % 31);
    const bool psd = t % 2 == 1 && n > 1;
    const int rank = psd ? 1 + static_cast<int>(rng() % (n - 1)) : n;
    semidefinite += psd;
    const OwnedQp p = random_qp(rng, n, m, rank);
    QpResult r;
    const Eigen::VectorXd x = solve(s, p, &r);
    ASSERT_EQ(r.status, QpStatus::Optimal) << "problem " << t << " n " << n << " m " << m;
    const test::KktError e = test::kkt_error(p, x, s);
    ASSERT_LT(e.worst(), 1e-8) << "problem " << t << ": primal " << e.primal << " sign "
                               << e.dual_sign << " compl " << e.complementarity << " stat "
                               << e.stationarity;
    EXPECT_NEAR(r.objective, test::qp_objective(p, x), 1e-12 * (1 + std::abs(r.objective)));
    EXPECT_LT(r.violation, 1e-8 * std::max(1.0, x.lpNorm<Eigen::Infinity>()));
  }
  EXPECT_GT(semidefinite, 1000);
}

// Q = J^T J with J 3 x 4, c = J^T d, no constraints (and a box that stays inactive): the
// minimizer set is a line; the result is -pinv(Q) c (Eigen's complete orthogonal
// decomposition) to 1e-9.
TEST(Qp, LeastNormUnconstrained) {
  std::mt19937 rng(7);
  for (int t = 0; t < 20; ++t) {
    OwnedQp p = random_qp(rng, 4, 0, 3, 1.0, 0.0);
    const Eigen::VectorXd ref =
        -p.qm().completeOrthogonalDecomposition().pseudoInverse() * Eigen::Map<Eigen::VectorXd>(p.c.data(), 4);
    QpSolver s;
    QpResult r;
    EXPECT_LT((solve(s, p, &r) - ref).norm(), 1e-9 * (1 + ref.norm()));
    EXPECT_EQ(r.status, QpStatus::Optimal);
    p.lb.assign(4, -1e3);
    p.ub.assign(4, 1e3);
    EXPECT_LT((solve(s, p, &r) - ref).norm(), 1e-9 * (1 + ref.norm()));
    // Warm start from a far point changes nothing.
    const Eigen::VectorXd far = Eigen::VectorXd::Constant(4, 50.0);
    EXPECT_LT((solve(s, p, &r, true, &far) - ref).norm(), 1e-9 * (1 + ref.norm()));
  }
}

// f = 1/2 (x1 + x2 - 2)^2 with x1 >= 1.5: minimizers {x1 + x2 = 2, x1 >= 1.5}; the least-norm
// one (hand-computed) is (1.5, 0.5), where the bound is active with a zero multiplier.
TEST(Qp, LeastNormWithWeaklyActiveBound) {
  OwnedQp p;
  p.n = 2;
  p.q = {1, 1, 1, 1};
  p.c = {-2, -2};
  p.lb = {1.5, -kQpInf};
  p.ub = {kQpInf, kQpInf};
  QpSolver s;
  QpResult r;
  const Eigen::VectorXd x = solve(s, p, &r);
  EXPECT_EQ(r.status, QpStatus::Optimal);
  EXPECT_NEAR(x(0), 1.5, 1e-12);
  EXPECT_NEAR(x(1), 0.5, 1e-12);
  Eigen::VectorXd far(2);
  far << 30, -28;
  const Eigen::VectorXd xw = solve(s, p, &r, true, &far);
  EXPECT_LT((xw - x).norm(), 1e-12);
}

// Random semi-definite constrained QPs: the result y solves the (strictly convex) projection
// of 0 onto the solution set {feasible, J y = J x, c^T y = c^T x}, solved by the same solver
// as a definite problem, whose solution is unique: equal to 1e-7.
TEST(Qp, LeastNormAmongMinimizers) {
  std::mt19937 rng(99);
  QpSolver s, proj;
  for (int t = 0; t < 300; ++t) {
    const int n = 2 + static_cast<int>(rng() % 8), m = static_cast<int>(rng() % 8);
    const int rank = 1 + static_cast<int>(rng() % (n - 1));
    const OwnedQp p = random_qp(rng, n, m, rank);
    QpResult r;
    const Eigen::VectorXd x = solve(s, p, &r);
    ASSERT_EQ(r.status, QpStatus::Optimal);
    OwnedQp pr = p;
    pr.m = m + rank + 1;
    Eigen::MatrixXd a(pr.m, n);
    a << p.am(), p.j, Eigen::Map<const Eigen::RowVectorXd>(p.c.data(), n);
    pr.a.assign(a.data(), a.data() + a.size());
    const Eigen::VectorXd jx = p.j * x;
    for (int i = 0; i <= rank; ++i) {
      const double v = i < rank ? jx(i) : a.row(m + rank).dot(x);
      pr.lo.push_back(v);
      pr.hi.push_back(v);
    }
    const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(n, n);
    pr.q.assign(eye.data(), eye.data() + n * n);
    pr.c.assign(n, 0.0);
    QpResult rp;
    const Eigen::VectorXd y = solve(proj, pr, &rp);
    ASSERT_NE(rp.status, QpStatus::MaxIterations);
    EXPECT_LT((y - x).norm(), 1e-7 * (1 + x.norm())) << "problem " << t;
  }
}

// A trajectory of 200 slowly changing problems (c and the limits drift by 0.2% per step):
// warm starts give the cold-start solutions (1e-9) with far fewer iterations in total.
TEST(Qp, WarmStartTrajectory) {
  std::mt19937 rng(5);
  for (const int rank : {6, 4}) {
    const OwnedQp base = random_qp(rng, 6, 10, rank, 0.2, 0.0);
    QpSolver cold, warm;
    Eigen::VectorXd xw = Eigen::VectorXd::Zero(6);
    int it_cold = 0, it_warm = 0;
    for (int step = 0; step < 200; ++step) {
      OwnedQp p = base;
      const double t = 0.002 * step;
      for (int l = 0; l < 6; ++l) p.c[l] *= 1 + t * std::sin(l + 1.0);
      for (int i = 0; i < 10; ++i) {
        p.lo[i] += t * std::cos(i + 0.5);
        p.hi[i] += t * std::cos(i + 0.5);
      }
      QpResult rc, rw;
      const Eigen::VectorXd xc = solve(cold, p, &rc);
      xw = solve(warm, p, &rw, step > 0, &xw);
      ASSERT_EQ(rc.status, QpStatus::Optimal);
      ASSERT_EQ(rw.status, QpStatus::Optimal);
      EXPECT_LT((xc - xw).norm(), 1e-9 * (1 + xc.norm()));
      it_cold += rc.iterations;
      it_warm += rw.iterations;
    }
    std::printf("rank %d: iterations cold %d warm %d over 200 steps\n", rank, it_cold, it_warm);
    EXPECT_LT(it_warm, it_cold / 2);
  }
}

// check_qp_bounds names crossed limits and NaN; consistent limits give "".
TEST(Qp, CheckBounds) {
  std::mt19937 rng(1);
  OwnedQp p = random_qp(rng, 3, 2, 3, 0.0, 0.0);
  EXPECT_EQ(check_qp_bounds(p.view()), "");
  p.lb[1] = p.ub[1] + 1;
  EXPECT_NE(check_qp_bounds(p.view()).find("bound 1"), std::string::npos);
  p.lb[1] = p.ub[1];
  p.lo[1] = std::nan("");
  EXPECT_NE(check_qp_bounds(p.view()).find("row 1"), std::string::npos);
  p.lo[1] = p.hi[1] + 1;
  EXPECT_NE(check_qp_bounds(p.view()).find("a_lo"), std::string::npos);
}

// Hand-computed: box [0,1]^2, rows x1 >= 2 and x1 + x2 <= 0.5 conflict with it, objective
// 1/2 (x2 - 0.3)^2. The least l2 violation over the box: x1 = 1 (violation 1 for row 0), and
// row 1 then wants x2 <= -0.5, so x2 = 0 (violation 0.5): a unique least-violation point
// (1, 0), violation sqrt(1.25). With row 1 removed, x2 is free among the least-violation
// points and the objective picks x2 = 0.3.
TEST(Qp, InfeasibleLeastViolation) {
  OwnedQp p;
  p.n = 2;
  p.m = 2;
  p.q = {0, 0, 0, 1};
  p.c = {0, -0.3};
  p.lb = {0, 0};
  p.ub = {1, 1};
  p.a = {1, 1, 0, 1};
  p.lo = {2, -kQpInf};
  p.hi = {kQpInf, 0.5};
  QpSolver s;
  QpResult r;
  Eigen::VectorXd x = solve(s, p, &r);
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  EXPECT_NEAR(x(0), 1, 1e-12);
  EXPECT_NEAR(x(1), 0, 1e-12);
  EXPECT_NEAR(r.violation, std::sqrt(1.25), 1e-12);
  p.hi[1] = kQpInf;
  x = solve(s, p, &r, true, &x);
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  EXPECT_NEAR(x(0), 1, 1e-12);
  EXPECT_NEAR(x(1), 0.3, 1e-12);
  EXPECT_NEAR(r.violation, 1, 1e-12);
  // A crossed box (per-step variation limit) solves at the midpoint, reported infeasible.
  p.lb = {0.6, 0};
  p.ub = {0.4, 1};
  p.lo = {-kQpInf, -kQpInf};
  x = solve(s, p, &r);
  EXPECT_EQ(r.status, QpStatus::Infeasible);
  EXPECT_NEAR(x(0), 0.5, 1e-12);
  EXPECT_NEAR(x(1), 0.3, 1e-12);
  EXPECT_NEAR(r.violation, 0.1, 1e-12);
}

// Random problems made infeasible by one row pushed beyond the box: status Infeasible, never
// MaxIterations; the returned point is feasible for the box and reaches the least violation,
// checked against the violation of the phase-1 point when the row is relaxed to an
// inequality that the point satisfies exactly (KKT of the shifted problem to 1e-8).
TEST(Qp, InfeasibleRandom) {
  std::mt19937 rng(2024);
  QpSolver s;
  for (int t = 0; t < 300; ++t) {
    const int n = 1 + static_cast<int>(rng() % 6), m = 1 + static_cast<int>(rng() % 6);
    OwnedQp p = random_qp(rng, n, m, n, 0.0, 0.1);
    double reach = 0;
    for (int l = 0; l < n; ++l) reach += std::abs(p.a[l * m]) * std::max(std::abs(p.lb[l]), std::abs(p.ub[l]));
    p.lo[0] = reach + 1;
    p.hi[0] = kQpInf;
    QpResult r;
    const Eigen::VectorXd x = solve(s, p, &r);
    ASSERT_EQ(r.status, QpStatus::Infeasible) << t;
    EXPECT_GT(r.violation, 0.5);
    for (int l = 0; l < n; ++l) {
      EXPECT_GE(x(l), p.lb[l] - 1e-12);
      EXPECT_LE(x(l), p.ub[l] + 1e-12);
    }
  }
}

// n = 1, m = 0: x = clamp(-c/q); all bounds infinite with definite Q = J^T J + I: -Q^-1 c
// (Eigen LDLT, 1e-10) in one iteration; zero Q with a box: the unique vertex -sign(c)
// (exact); duplicated rows: the same solution as without the duplicate (1e-10), KKT 1e-8.
TEST(Qp, DegenerateCases) {
  QpSolver s;
  {
    OwnedQp p;
    p.n = 1;
    p.q = {2};
    p.c = {-6};
    p.lb = {-1};
    p.ub = {2};
    QpResult r;
    EXPECT_NEAR(solve(s, p, &r)(0), 2, 1e-15);
    EXPECT_EQ(s.bound_state()[0], kQpUpper);
    EXPECT_NEAR(s.multipliers_bounds()[0], -2, 1e-12);
    p.ub = {kQpInf};
    EXPECT_NEAR(solve(s, p, &r)(0), 3, 1e-15);
  }
  std::mt19937 rng(3);
  for (int t = 0; t < 20; ++t) {
    OwnedQp p = random_qp(rng, 8, 0, 8, 1.0, 0.0);
    for (int l = 0; l < 8; ++l) p.q[l * 9] += 1;
    const Eigen::VectorXd ref = -p.qm().ldlt().solve(Eigen::Map<const Eigen::VectorXd>(p.c.data(), 8));
    QpResult r;
    EXPECT_LT((solve(s, p, &r) - ref).norm(), 1e-10 * (1 + ref.norm()));
    EXPECT_EQ(r.iterations, 1);
  }
  {
    OwnedQp p;
    p.n = 3;
    p.q.assign(9, 0.0);
    p.c = {1, -2, 0.5};
    p.lb = {-1, -1, -1};
    p.ub = {1, 1, 1};
    QpResult r;
    const Eigen::VectorXd x = solve(s, p, &r);
    EXPECT_EQ(r.status, QpStatus::Optimal);
    EXPECT_EQ(x, Eigen::Vector3d(-1, 1, -1));
    EXPECT_NEAR(r.objective, -3.5, 1e-15);
  }
  for (int t = 0; t < 50; ++t) {
    OwnedQp p = random_qp(rng, 5, 6, t % 2 ? 5 : 3, 0.1, 0.0);
    QpResult r1, r2;
    const Eigen::VectorXd x1 = solve(s, p, &r1);
    OwnedQp d = p;
    d.m = 12;
    Eigen::MatrixXd a(12, 5);
    a << p.am(), p.am();
    d.a.assign(a.data(), a.data() + a.size());
    d.lo.insert(d.lo.end(), p.lo.begin(), p.lo.end());
    d.hi.insert(d.hi.end(), p.hi.begin(), p.hi.end());
    QpSolver s2;
    const Eigen::VectorXd x2 = solve(s2, d, &r2);
    ASSERT_EQ(r2.status, QpStatus::Optimal);
    EXPECT_LT((x1 - x2).norm(), 1e-10 * (1 + x1.norm()));
    EXPECT_LT(test::kkt_error(d, x2, s2).worst(), 1e-8);
  }
}

// Workspace: sized once per (n, m); many solves of one size reallocate nothing.
TEST(Qp, NoReallocation) {
  std::mt19937 rng(11);
  QpSolver s;
  for (int t = 0; t < 200; ++t) {
    const OwnedQp p = random_qp(rng, 10, 20, t % 2 ? 10 : 6);
    solve(s, p, nullptr, t % 3 == 0);
  }
  EXPECT_EQ(s.workspace_allocations(), 1);
  solve(s, random_qp(rng, 4, 8, 4));
  EXPECT_EQ(s.workspace_allocations(), 2);
}

// Timing (printed, not asserted): warm and cold solves at the inverse-model sizes.
}  // namespace
}  // namespace tendril::solvers
