// task: dynamic (engine/tasks/dynamic_task.hpp): implicit Euler against the closed-form recursion
// of the scheme, a cantilever's first mode against its modal frequency, and settled runs against
// the static answer.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "engine/error.hpp"
#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "engine_fixtures.hpp"
#include "support/test_support.hpp"

namespace tendril {
namespace {

// One linear tetrahedron, nodes 0-2 fixed, node 3 free with mass 1 (totalMass 4 over 4 nodes).
SceneDef single_node_scene(double dt, int steps, double rayleigh_mass, double rayleigh_stiffness) {
  SceneDef s;
  s.path = "single node (test)";
  s.material.young = 100;
  s.material.poisson = 0.3;
  s.material.total_mass = 4;
  s.formulation = Formulation::Linear;
  FixedDef f;
  f.select.kind = Selector::Kind::Nodes;
  f.select.nodes = {0, 1, 2};
  f.select.where = "fixed[0]";
  s.fixed.push_back(f);
  s.task = TaskKind::Dynamic;
  s.dynamic.dt = dt;
  s.dynamic.steps = steps;
  s.dynamic.rayleigh_mass = rayleigh_mass;
  s.dynamic.rayleigh_stiffness = rayleigh_stiffness;
  return s;
}

TetMesh one_tet() {
  TetMesh t;
  t.nodes = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.2, 0.3, 1};
  t.tets = {0, 1, 2, 3};
  t.region = {0};
  t.source = "one tetrahedron (test)";
  return t;
}

// The 3x3 stiffness of the free node at rest (the assembled tangent).
Eigen::Matrix3d free_node_stiffness(const Model& m) {
  State st = m.make_state();
  step::rotations(m, st);
  step::internal_forces(m, st, true, step::Balance::Static);
  return test::dense_from_csc(m, st.values);
}

// The node's displacement after each step of solve_dynamic from u0 at rest.
std::vector<Eigen::Vector3d> simulate(const Model& m, const Eigen::Vector3d& u0, DynamicResult* out = nullptr) {
  State st = m.make_state();
  for (int a = 0; a < 3; ++a) st.u[9 + a] = u0[a];
  std::vector<Eigen::Vector3d> x{u0};
  const DynamicResult r = solve_dynamic(m, st, [&](int, int, const State& s) { x.emplace_back(s.u[9], s.u[10], s.u[11]); });
  if (out) *out = r;
  return x;
}

// SOFA's scheme on M a = -K x - (rM M + rK K) v written out on the 3x3 system: A dv = h (f + (h + rK)(-K) v - rM M v)
// with A = (1 + h rM) M + h (h + rK) K, v += dv, x += h v.
TEST(Dynamic, SingleNodeFollowsTheSchemesRecursion) {
  const double h = 0.01, rm = 0.5, rk = 0.003, mass = 1;
  auto m = build_model(single_node_scene(h, 200, rm, rk), one_tet());
  ASSERT_EQ(m->n_free, 3);
  ASSERT_DOUBLE_EQ(m->node_mass[3], mass);
  const Eigen::Matrix3d k = free_node_stiffness(*m);
  const Eigen::Vector3d u0(0.01, -0.02, 0.015);
  const std::vector<Eigen::Vector3d> x = simulate(*m, u0);
  ASSERT_EQ(x.size(), 201u);
  const Eigen::Matrix3d mm = mass * Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d a = (1 + h * rm) * mm + h * (h + rk) * k;
  const Eigen::PartialPivLU<Eigen::Matrix3d> lu(a);
  Eigen::Vector3d xr = u0, vr = Eigen::Vector3d::Zero();
  double worst = 0;
  for (int n = 1; n <= 200; ++n) {
    const Eigen::Vector3d dv = lu.solve(h * (-k * xr - (h + rk) * k * vr - rm * mm * vr));
    vr += dv;
    xr += h * vr;
    worst = std::max(worst, (x[n] - xr).norm());
  }
  EXPECT_LT(worst, 1e-13 * u0.norm()) << worst;
  EXPECT_LT(xr.norm(), 0.5 * u0.norm());  // the damping did act
}

// Undamped, each mode of the 3x3 system is the scheme's test equation x'' = -w^2 x: per step its
// amplitude sqrt(x^2 + (v/w)^2) shrinks by 1 / sqrt(1 + (h w)^2) and its phase advances atan(h w),
// so the numerical period is 2 pi h / atan(h w) (closed form of backward Euler).
TEST(Dynamic, SingleNodePeriodAndDecayAreBackwardEulers) {
  const double h = 0.02;
  auto m = build_model(single_node_scene(h, 400, 0, 0), one_tet());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(free_node_stiffness(*m));  // mass 1
  for (int mode = 0; mode < 3; ++mode) {
    const double w = std::sqrt(eig.eigenvalues()[mode]);
    const Eigen::Vector3d phi = eig.eigenvectors().col(mode);
    const std::vector<Eigen::Vector3d> x = simulate(*m, 0.01 * phi);
    double phase = 0, log_decay = 0;
    double amp_prev = 0.01, angle_prev = 0;
    for (std::size_t n = 1; n < x.size(); ++n) {
      const double q = phi.dot(x[n]), v = phi.dot(x[n] - x[n - 1]) / h;
      EXPECT_LT((x[n] - q * phi).norm(), 1e-12) << "mode " << mode << " step " << n;  // stays in its mode
      const double amp = std::hypot(q, v / w), angle = std::atan2(-v / w, q);
      double d = angle - angle_prev;
      if (d < -std::numbers::pi) d += 2 * std::numbers::pi;
      phase += d;
      log_decay += std::log(amp / amp_prev);
      amp_prev = amp;
      angle_prev = angle;
    }
    const int steps = int(x.size()) - 1;
    EXPECT_NEAR(phase / steps, std::atan(h * w), 1e-10 * std::atan(h * w)) << "mode " << mode;
    EXPECT_NEAR(log_decay / steps, -0.5 * std::log1p(h * h * w * w), 1e-10) << "mode " << mode;
    const double period = 2 * std::numbers::pi * steps * h / phase;
    EXPECT_NEAR(period, 2 * std::numbers::pi * h / std::atan(h * w), 1e-9 * period);
  }
}

// Backward Euler dissipates: undamped, the total energy 1/2 v^T M v + 1/2 x^T K x never grows.
TEST(Dynamic, UndampedEnergyNeverGrows) {
  auto m = build_model(single_node_scene(0.02, 100, 0, 0), one_tet());
  DynamicResult r;
  simulate(*m, {0.01, 0.02, -0.01}, &r);
  ASSERT_EQ(r.samples.size(), 100u);
  double previous = INFINITY;
  for (const ConstraintSample& s : r.samples) {
    const double e = s.kinetic_energy + s.elastic_energy;
    EXPECT_LE(e, previous * (1 + 1e-12));
    previous = e;
  }
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.steps_taken, 100);
}

// A cantilever released from its first discrete mode shape oscillates at that mode's frequency
// (the generalized eigenproblem K phi = w^2 M phi of the same mesh), as backward Euler renders it.
TEST(Dynamic, CantileverFirstModeFrequency) {
  const double l = 10, hs = 1, young = 1000, rho = 1;
  SceneDef s = test::cantilever_scene(l, hs, young, 0.3);
  s.material.mass_density = rho;
  s.formulation = Formulation::Linear;
  s.task = TaskKind::Dynamic;
  const TetMesh mesh = box_mesh({l, hs, hs}, {20, 2, 2});
  auto m0 = build_model(s, mesh);
  // the first mode of the discrete beam
  State probe = m0->make_state();
  step::rotations(*m0, probe);
  step::internal_forces(*m0, probe, true, step::Balance::Static);
  const Eigen::MatrixXd k = test::dense_from_csc(*m0, probe.values);
  Eigen::VectorXd mdiag(m0->n_free);
  for (int32_t i = 0; i < m0->n_free; ++i) mdiag[i] = m0->node_mass[m0->free_dofs[i] / 3];
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(k, Eigen::MatrixXd(mdiag.asDiagonal()));
  const double w1 = std::sqrt(eig.eigenvalues()[0]);
  const Eigen::VectorXd phi = eig.eigenvectors().col(0);
  // Euler-Bernoulli: w1 = 1.8751^2 sqrt(E I / (rho A l^4)); coarse linear tets are stiffer in bending
  const double w_eb = 1.8751 * 1.8751 * std::sqrt(young * std::pow(hs, 4) / 12 / (rho * hs * hs * std::pow(l, 4)));
  EXPECT_GT(w1, w_eb);
  EXPECT_LT(w1, 1.6 * w_eb) << w1 / w_eb;

  const double t1 = 2 * std::numbers::pi / w1, h = t1 / 200;
  s.dynamic.dt = h;
  s.dynamic.steps = 600;  // three periods
  auto m = build_model(s, mesh);
  State st = m->make_state();
  const double scale = 1e-3 * l / phi.cwiseAbs().maxCoeff();
  for (int32_t i = 0; i < m->n_free; ++i) st.u[m->free_dofs[i]] = scale * phi[i];
  // the tip's vertical motion: the free DOF of largest |phi| (a tip node, axis z or y)
  int32_t tip = 0;
  phi.cwiseAbs().maxCoeff(&tip);
  std::vector<double> z{st.u[m->free_dofs[tip]]};
  const DynamicResult r = solve_dynamic(*m, st, [&](int, int, const State& x) { z.push_back(x.u[m->free_dofs[tip]]); });
  ASSERT_TRUE(r.completed);
  // upward zero crossings, interpolated linearly
  std::vector<double> crossings;
  for (std::size_t n = 1; n < z.size(); ++n)
    if (z[n - 1] < 0 && z[n] >= 0) crossings.push_back(h * (double(n - 1) + z[n - 1] / (z[n - 1] - z[n])));
  ASSERT_GE(crossings.size(), 2u);
  const double period = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  const double expected = 2 * std::numbers::pi * h / std::atan(h * w1);
  EXPECT_NEAR(period, expected, 1e-4 * expected) << "period " << period << " against " << expected;
  EXPECT_NEAR(period, t1, 1e-3 * t1);
}

// SOFA's Finger load case (cable pulled 10 mm, gravity, dt 0.01, Rayleigh 0.1 / 0.1, UniformMass
// 0.075) held for 1000 steps settles on the forward task's static answer.
TEST(Dynamic, FingerSettlesOnTheStaticAnswer) {
  const SceneDef dyn = load_scene(test::source_path("scenes/finger/finger-dynamic.yaml"));
  auto m = build_model(dyn);
  State st = m->make_state();
  const DynamicResult r = solve_dynamic(*m, st);
  ASSERT_TRUE(r.completed) << r.status;
  EXPECT_FALSE(r.diverged);
  EXPECT_TRUE(r.converged) << r.status;  // the final state is a static equilibrium
  EXPECT_EQ(r.steps_taken, 1000);

  SceneDef stat = load_scene(test::source_path("scenes/finger/finger.yaml"));
  auto ms = build_model(stat);
  State ss = ms->make_state();
  const ConstrainedResult rs = solve_constrained(*ms, ss, stat.task_spec());
  ASSERT_TRUE(rs.converged);
  double worst = 0;
  for (std::size_t i = 0; i < st.u.size(); ++i) worst = std::max(worst, std::abs(st.u[i] - ss.u[i]));
  EXPECT_LT(worst, 1e-8 * m->length_scale) << worst;
  EXPECT_NEAR(r.samples.back().lambda[0], rs.samples.back().lambda[0], 1e-7 * rs.samples.back().lambda[0]);
  EXPECT_NEAR(r.samples.back().delta[0], 10, 1e-9);
  // the time column and the energies
  EXPECT_NEAR(r.samples.back().time, 10, 1e-12);
  EXPECT_LT(r.samples.back().kinetic_energy, 1e-12 * r.samples.back().elastic_energy);
}

// The Finger's transient against SOFA v25.06 (../shared/reference/sofa-runs, finger_d*.scn: the
// cable pulled by d at once, dt 0.01, Rayleigh 0.1 / 0.1, UniformMass 0.075, method large, 1000
// steps): the tip at step 100 (t = 1 s), still 0.003-0.01 mm short of its settled place, and the
// cable force there (SOFA's impulse over dt). SOFA linearizes the constraint rows at x
// (step::RowsAt::Current); taken at x_free the tip is 0.006 mm off at d = 10.
TEST(Dynamic, FingerTransientMatchesSofa) {
  struct Case {
    double d;
    std::array<double, 3> tip;
    double force;
  };
  const Case cases[] = {
      {5, {-100.825755368235, 3.463497520055, 7.119524425044}, 821.2811235790},
      {10, {-98.457424780472, 14.580636559363, 6.961533757924}, 1078.3294624149},
      {15, {-94.053377919248, 25.156045447498, 7.066202566927}, 1301.1704318558},
      {20, {-87.741158027189, 34.809660145427, 7.467359828568}, 1493.1873599097},
  };
  for (const Case& c : cases) {
    SceneDef s = load_scene(test::source_path("scenes/finger/finger-dynamic.yaml"));
    s.dynamic.steps = 100;
    s.actuators[0].value = c.d;
    auto m = build_model(s);
    State st = m->make_state();
    const DynamicResult r = solve_dynamic(*m, st);
    ASSERT_TRUE(r.completed) << r.status;
    const ConstraintSample& x = r.samples.back();
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(x.effector[0][a], c.tip[a], 1e-6) << "d " << c.d << " axis " << a;
    EXPECT_NEAR(x.lambda[0], c.force, 1e-7 * c.force) << "d " << c.d;
    EXPECT_NEAR(x.time, 1.0, 1e-12);
  }
}

// The PneuNet inflated to 100 kPa at once (SOFA v25.06 run pneunet_p1p0: dt 0.01, Rayleigh
// 0.1 / 0.1, UniformMass 0.04): node 30 along the way. The settled states differ by 0.07 mm
// (test_consistent_tangent: the cavity's point mapping), so the transient is held to 0.01 mm in
// the bending plane and 0.1 mm across it, for a motion of 44 mm.
TEST(Dynamic, PneuNetTransientFollowsSofa) {
  SceneDef s = load_scene(test::source_path("scenes/pneunet/pneunet-dynamic.yaml"));
  s.dynamic.steps = 100;
  auto m = build_model(s);
  State st = m->make_state();
  const DynamicResult r = solve_dynamic(*m, st);
  ASSERT_TRUE(r.completed) << r.status;
  ASSERT_EQ(r.samples.size(), 100u);
  const std::pair<int, std::array<double, 3>> sofa[] = {
      {10, {-112.5155054841665, 49.2846142361756, 0.06908071536458392}},
      {20, {-110.09464759160777, 57.09308243538867, -0.1275481563062908}},
      {50, {-105.46824231633205, 66.8609357141249, -0.6787740375090268}},
      {100, {-102.274041670889, 71.92137411409634, -1.1019999103125273}},
  };
  for (const auto& [step, p] : sofa) {
    const auto& x = r.samples[step - 1].effector[0];
    EXPECT_NEAR(x[0], p[0], 0.01) << "step " << step;
    EXPECT_NEAR(x[1], p[1], 0.01) << "step " << step;
    EXPECT_NEAR(x[2], p[2], 0.1) << "step " << step;
  }
  // a quarter of the way the tip is still far from rest and from its end: the comparison is a transient
  EXPECT_GT(r.samples[9].effector[0][1] - 30, 15);
  EXPECT_LT(r.samples[9].effector[0][1], 73.5 - 20);
}

// Backward Euler iterated to convergence: every step converges, and it settles on the same
// answer; on a linear body without constraints it is the semi-implicit step itself.
TEST(Dynamic, BackwardEulerConvergesEachStepAndSettles) {
  SceneDef s = load_scene(test::source_path("scenes/finger/finger-dynamic.yaml"));
  s.dynamic.scheme = DynamicScheme::BackwardEuler;
  s.dynamic.steps = 400;
  s.dynamic.dt = 0.025;
  auto m = build_model(s);
  State st = m->make_state();
  const DynamicResult r = solve_dynamic(*m, st);
  ASSERT_TRUE(r.completed) << r.status;
  ASSERT_FALSE(r.diverged) << r.divergence;
  for (const ConstraintSample& x : r.samples) EXPECT_TRUE(x.converged) << "step " << x.index;
  EXPECT_TRUE(r.converged) << r.status;

  auto lin = [](DynamicScheme scheme) {
    SceneDef a = single_node_scene(0.01, 50, 0.2, 0.01);
    a.dynamic.scheme = scheme;
    return build_model(a, one_tet());
  };
  const Eigen::Vector3d u0(0.01, 0.0, -0.01);
  const auto xs = simulate(*lin(DynamicScheme::SemiImplicit), u0);
  const auto xb = simulate(*lin(DynamicScheme::BackwardEuler), u0);
  for (std::size_t n = 0; n < xs.size(); ++n) EXPECT_LT((xs[n] - xb[n]).norm(), 1e-14) << n;
}

// firstOrder (M v = f, SOFA's option): a gradient flow with no overshoot that settles on the static
// answer; settleTolerance stops it early.
TEST(Dynamic, FirstOrderSettlesWithoutOvershoot) {
  SceneDef s = test::cantilever_scene(10, 1, 1000, 0.3);
  s.material.mass_density = 1e-3;
  s.gravity = {0, 0, -9.81};
  s.task = TaskKind::Dynamic;
  s.dynamic.dt = 0.05;
  s.dynamic.steps = 5000;
  s.dynamic.first_order = true;
  s.dynamic.settle_tolerance = 1e-12;
  const TetMesh mesh = box_mesh({10, 1, 1}, {10, 2, 2});
  auto m = build_model(s, mesh);
  State st = m->make_state();
  double previous_tip = 0;
  bool monotone = true;
  const int32_t tip_dof = 3 * int32_t(mesh.n_nodes() - 1) + 2;
  const DynamicResult r = solve_dynamic(*m, st, [&](int, int, const State& x) {
    monotone &= x.u[tip_dof] <= previous_tip + 1e-15;
    previous_tip = x.u[tip_dof];
  });
  ASSERT_TRUE(r.settled) << r.status;
  EXPECT_LT(r.steps_taken, 5000);
  EXPECT_TRUE(monotone);
  EXPECT_TRUE(r.converged) << r.status;

  SceneDef st_def = s;
  st_def.task = TaskKind::Static;
  auto ms = build_model(st_def, mesh);
  State ss = ms->make_state();
  ASSERT_TRUE(solve_static(*ms, ss, st_def.mode).converged);
  EXPECT_NEAR(st.u[tip_dof], ss.u[tip_dof], 1e-8 * std::abs(ss.u[tip_dof]));
}

// The quasi-static tasks' pseudo-transient fallback: the Finger's forward job with Newton capped at 4
// iterations, so that its load increments fail even at 1/1024 of the stroke; the fallback settles
// it with SOFA's dynamic scheme (dt 0.01, Rayleigh 0.1 / 0.1, the scene's mass) and Newton
// converges from there, on the same answer as the uncapped run.
TEST(Dynamic, PseudoTransientFallbackSettlesAForwardGoal) {
  SceneDef s = load_scene(test::source_path("scenes/finger/finger.yaml"));
  s.solver.max_iterations = 4;
  const test::TaskRun capped = test::run_task(s);
  ASSERT_TRUE(capped.result.converged) << capped.result.status;
  EXPECT_EQ(capped.result.pseudo_transient_goals, 1);
  EXPECT_GT(capped.result.pseudo_transient_steps, 10);
  EXPECT_GT(capped.result.load_increments, 0);
  EXPECT_NE(capped.result.status.find("settled by the pseudo-transient fallback"), std::string::npos)
      << capped.result.status;
  s.solver.max_iterations = 100;
  const test::TaskRun full = test::run_task(s);
  ASSERT_TRUE(full.result.converged);
  EXPECT_EQ(full.result.pseudo_transient_goals, 0);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(capped.result.samples.back().effector[0][a], full.result.samples.back().effector[0][a], 1e-7);
  // without mass there is nothing to settle with: the run stops flagged, as before
  s.solver.max_iterations = 4;
  s.material.total_mass.reset();
  s.gravity = {0, 0, 0};
  const test::TaskRun massless = test::run_task(s);
  EXPECT_TRUE(massless.result.diverged);
  EXPECT_EQ(massless.result.pseudo_transient_steps, 0);
}

// Bad dynamic input: an error naming the field.
TEST(Dynamic, SceneErrorsNameTheField) {
  const auto dir = test::temp_dir("dynamic-errors");
  test::write_text(dir / "box.msh", "");
  auto error = [&](const std::string& text) {
    const std::string path = test::write_text(dir / "scene.yaml", text);
    try {
      load_scene(path);
    } catch (const InputError& e) {
      return std::string(e.what()).substr(path.size());
    }
    return std::string();
  };
  const std::string head = "mesh: box.msh\nmaterial: {youngModulus: 1, poissonRatio: 0.3, massDensity: 1}\n"
                           "fixed: [{box: [0, 0, 0, 1, 1, 1]}]\ntask: dynamic\n";
  EXPECT_EQ(error(head), ":4: task: a dynamic task needs a dynamic: {dt: ..., steps: ...} block");
  EXPECT_EQ(error(head + "dynamic: {dt: 0, steps: 10}\n"), ":5: dynamic.dt: must be positive (the time step)");
  EXPECT_EQ(error(head + "dynamic: {dt: -0.1, steps: 10}\n"), ":5: dynamic.dt: must be positive (the time step)");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1}\n"), ":5: dynamic: a dynamic task needs steps (how many time steps to run)");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 0}\n"), ":5: dynamic.steps: must be at least 1");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 5, rayleighMass: -1}\n"),
            ":5: dynamic.rayleighMass: must not be negative (Rayleigh damping coefficients are >= 0)");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 5, rayleighStiffness: -0.1}\n"),
            ":5: dynamic.rayleighStiffness: must not be negative (Rayleigh damping coefficients are >= 0)");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 5, scheme: rk4}\n").rfind(":5: dynamic.scheme:", 0), 0u);
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 5, damping: 1}\n"),
            ":5: dynamic.damping: unknown key (see docs/scene-format.md)");
  EXPECT_EQ(error("mesh: box.msh\nmaterial: {youngModulus: 1, poissonRatio: 0.3}\ntask: dynamic\n"
                  "dynamic: {dt: 0.1, steps: 5}\n"),
            ":2: material: a dynamic task needs mass: give material.massDensity or material.totalMass");
  EXPECT_EQ(error(head + "dynamic: {dt: 0.1, steps: 5}\nmode: steps\n"),
            ":6: mode: a dynamic task has its own stepping (dynamic.steps): leave mode out");
  EXPECT_EQ(error("mesh: box.msh\nmaterial: {youngModulus: 1, poissonRatio: 0.3}\ndynamic: {dt: 0.1, steps: 5}\n"),
            ":3: dynamic: only a dynamic task (task: dynamic) takes a dynamic block");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tendril
