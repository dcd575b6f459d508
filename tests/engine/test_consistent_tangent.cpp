// The consistent tangent (solver.tangent: consistent) at work: Newton's rate on a large-deflection
// cantilever against the elastic tangent, and the PneuNet at 100 kPa (where the elastic tangent
// stalls) against SOFA v25.06.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/scene/scene_def.hpp"
#include "engine/tasks/static_task.hpp"
#include "engine_fixtures.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

StaticResult bend(bool consistent, kernels::RotationMethod method) {
  SceneDef s = test::cantilever_scene(1, 0.1, 1e4, 0.3);
  test::add_body_load(s, 30);  // tip deflection about 0.5 of the length: rotations near 0.7 rad
  s.method = method;
  s.solver.consistent_tangent = consistent;
  s.solver.max_iterations = 200;
  s.solver.tolerance = 1e-11;
  auto m = build_model(s, box_mesh({1, 0.1, 0.1}, {20, 2, 2}));
  State st = m->make_state();
  return solve_static(*m, st);
}

// The smallest ratio r_(k+1) / r_k over the iterations above `floor`.
double best_contraction(const StaticResult& r, double floor) {
  double best = 1;
  for (std::size_t k = 0; k + 1 < r.history.size(); ++k)
    if (r.history[k + 1].residual > floor) best = std::min(best, r.history[k + 1].residual / r.history[k].residual);
  return best;
}

}  // namespace

// Quadratic convergence, shown on the iterates: with polar, the last two iterations above the
// round-off floor (1e-13) satisfy r_(k+1) <= C r_k^2 with C = 50, and the last contraction is
// below 1e-3, which linear convergence at any rate above 1e-3 cannot do. The elastic tangent on
// the same load converges linearly (its best contraction stays above 0.005: measured 0.009).
TEST(ConsistentTangent, CantileverConvergesQuadraticallyWithPolar) {
  const StaticResult exact = bend(true, kernels::RotationMethod::Polar);
  const StaticResult elastic = bend(false, kernels::RotationMethod::Polar);
  ASSERT_TRUE(exact.converged) << exact.status;
  ASSERT_TRUE(elastic.converged) << elastic.status;
  std::vector<double> r;
  for (const NewtonRecord& h : exact.history) r.push_back(h.residual);
  r.push_back(exact.residual);
  std::vector<double> above;
  for (double x : r)
    if (x > 1e-13) above.push_back(x);
  ASSERT_GE(above.size(), 3u);
  const std::size_t n = above.size();
  for (std::size_t k = n - 3; k + 1 < n; ++k) EXPECT_LE(above[k + 1], 50 * above[k] * above[k]) << "iteration " << k;
  EXPECT_LT(above[n - 1] / above[n - 2], 1e-3);
  EXPECT_GT(best_contraction(elastic, 1e-13), 5e-3);
  // Measured (2-core dev box): consistent 22 iterations, elastic 17. Far from the solution the
  // residual-norm line search keeps the consistent Newton steps at 1/16..1/4 for a dozen iterations
  // (the exact Hessian softens under compression); the globalization, not the tangent, is what is
  // left to fix (docs/nonlinear.md). Pinned so that a fix shows here.
  EXPECT_LE(exact.iterations, 30);
  // the same equilibrium (the tangent changes the path, not the answer): tip energies agree
  EXPECT_NEAR(exact.energy, elastic.energy, 1e-8 * elastic.energy);
}

// With large (SOFA's frame, no energy) the consistent tangent is the symmetric part of the exact
// Jacobian: the same equilibrium as the elastic tangent. Measured: 25 iterations against 16 (the
// same line-search creep as with polar, and no quadratic end: the skew part is left out).
TEST(ConsistentTangent, LargeReachesTheSameEquilibrium) {
  const StaticResult exact = bend(true, kernels::RotationMethod::Large);
  const StaticResult elastic = bend(false, kernels::RotationMethod::Large);
  ASSERT_TRUE(exact.converged) << exact.status;
  ASSERT_TRUE(elastic.converged) << elastic.status;
  EXPECT_LE(exact.iterations, 40);
  EXPECT_NEAR(exact.energy, elastic.energy, 1e-8 * elastic.energy);
}

// SOFA v25.06 reference (../shared/reference/sofa-runs, pneunet_100kPa: coarse PneuNet, E 500 plus
// the E 1500 layer, method large, gravity, cavity at 100 kPa, settled): volume growth 7,737.8 mm^3
// and node 30 (file order) at (-101.123168, 73.576760, -1.263371). With the consistent tangent
// (pressure stiffness included) the forward task converges there; the issue asks 1% on the volume.
TEST(ConsistentTangent, PneuNetAt100kPaMatchesSofa) {
  const auto dir = test::temp_dir("pneunet-100");
  SceneDef s = load_scene(test::source_path("scenes/pneunet/pneunet.yaml"));
  s.task = TaskKind::Forward;
  s.effectors.clear();
  s.actuators[0].value_type = ValueType::Force;  // a cavity's force control is its pressure
  s.actuators[0].value = 100;
  s.solver.consistent_tangent = true;
  const auto m = build_model(s);
  State st = m->make_state();
  const ConstrainedResult r = solve_constrained(*m, st);
  ASSERT_TRUE(r.converged) << r.status;
  const ConstraintSample& last = r.samples.back();
  EXPECT_NEAR(last.delta[0], 7737.8, 0.01 * 7737.8);
  EXPECT_NEAR(last.delta[0], 7737.8, 2.0);  // measured: 7736.9
  const double sofa[3] = {-101.123168, 73.576760, -1.263371};  // node 30 moved by about 44 mm
  double d2 = 0;
  for (int a = 0; a < 3; ++a) d2 += std::pow(st.position(30, a) - sofa[a], 2);
  EXPECT_LT(std::sqrt(d2), 0.1);  // measured: 0.071 mm
  EXPECT_LE(r.iterations, 400);
}
