// Static equilibrium against analytic and extrapolated references.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/error.hpp"
#include "engine/tasks/static_task.hpp"
#include "engine_fixtures.hpp"

using namespace tendril;

namespace {

using test::prescribe_affine;

double tip_deflection(const Model& m, const State& st, double l) {
  // mean z-displacement of the nodes on the free end face
  double sum = 0;
  int count = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    if (std::abs(m.rest[3 * n] - l) < 1e-9 * l) {
      sum += st.displacement(n, 2);
      ++count;
    }
  return sum / count;
}

struct CantileverRun {
  double tip;
  StaticResult result;
};

CantileverRun run_cantilever(int n, Formulation f, double q, SolverOptions solver = {},
                             kernels::RotationMethod method = kernels::RotationMethod::Polar, double l = 10, double h = 1) {
  SceneDef s = test::cantilever_scene(l, h, 1000, 0.3);
  test::add_body_load(s, q);
  s.formulation = f;
  s.method = method;
  s.solver = solver;
  auto m = build_model(s, box_mesh({l, h, h}, {n * int(l / h), n, n}));
  State st = m->make_state();
  StaticResult r = solve_static(*m, st, s.mode);
  return {tip_deflection(*m, st, l), r};
}

}  // namespace

// Reference: the patch test. An affine displacement imposed on the boundary nodes is
// reproduced exactly at every interior node (to rounding, 1e-10 of the displacement), for
// the linear and the corotational formulations (a uniform stress is in equilibrium).
TEST(Static, PatchTestReproducesAffineField) {
  const TetMesh mesh = box_mesh({1, 1, 1}, {4, 4, 4});
  std::vector<int> boundary, interior;
  for (std::size_t n = 0; n < mesh.n_nodes(); ++n) {
    bool on = false;
    for (int a = 0; a < 3; ++a) on |= mesh.nodes[3 * n + a] < 1e-12 || mesh.nodes[3 * n + a] > 1 - 1e-12;
    (on ? boundary : interior).push_back(int(n));
  }
  Eigen::Matrix3d a;
  a << 0.010, 0.004, -0.002, 0.003, -0.006, 0.005, -0.001, 0.002, 0.008;
  const Eigen::Vector3d b(0.01, -0.02, 0.03);
  for (Formulation f : {Formulation::Linear, Formulation::Corotational}) {
    SceneDef s = test::cantilever_scene(1, 1, 1000, 0.3);
    s.formulation = f;
    prescribe_affine(s, mesh, boundary, a, b);
    auto m = build_model(s, mesh);
    State st = m->make_state();
    const StaticResult r = solve_static(*m, st, s.mode);
    ASSERT_TRUE(r.converged) << r.status;
    for (int n : interior) {
      const Eigen::Vector3d x(mesh.nodes[3 * n], mesh.nodes[3 * n + 1], mesh.nodes[3 * n + 2]);
      const Eigen::Vector3d u = a * x + b;
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(st.displacement(n, c), u[c], 1e-10 * u.norm()) << "node " << n;
    }
  }
}

// Invariant: a rigid rotation imposed on the boundary leaves the interior rigidly rotated and
// unstressed with the corotational formulation (the linear one would stretch it).
TEST(Static, PrescribedRigidRotationIsStressFree) {
  const TetMesh mesh = box_mesh({1, 1, 1}, {3, 3, 3});
  SceneDef s = test::cantilever_scene(1, 1, 1000, 0.3);
  s.fixed.clear();
  FixedDef f;
  f.select.kind = Selector::Kind::Box;
  f.select.box = {-1, -1, -1, 2, 2, 1e-9};  // the bottom face
  f.select.where = "bottom";
  f.has_rotation = true;
  f.rotation_center = {0.5, 0.5, 0};
  f.rotation_axis = {0, 1, 0};
  f.rotation_angle_deg = 60;
  s.fixed.push_back(f);
  s.solver.load_increments = 3;
  auto m = build_model(s, mesh);
  State st = m->make_state();
  const StaticResult r = solve_static(*m, st, s.mode);
  ASSERT_TRUE(r.converged) << r.status;
  const Eigen::Matrix3d q = Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d c(0.5, 0.5, 0);
  for (int32_t n = 0; n < m->n_nodes; ++n) {
    const Eigen::Vector3d x0 = Eigen::Map<const Eigen::Vector3d>(&m->rest[3 * n]);
    const Eigen::Vector3d expect = c + q * (x0 - c);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(st.position(n, a), expect[a], 1e-8);
  }
  EXPECT_LT(r.energy, 1e-12);
}

// Reference: Richardson extrapolation of the tip deflection over uniform refinements of a
// cantilever (L/h = 10, linear formulation, uniform body load), meshes (20,1,2) x 2^k cells.
// Linear tetrahedra converge at second order in this quantity asymptotically, but they lock
// in bending: over the refinements a test can afford (up to 61k tetrahedra) the observed
// order is still rising towards 2 (about 0.96, then 1.36 here). The test asserts that rise,
// an order in [1.2, 2.5] on the finest triple, and Timoshenko beam theory as a sanity check
// within 3% of the extrapolated value (it is not the reference: the clamp and the 3D
// Poisson effect differ from beam theory).
TEST(Static, CantileverConvergesUnderRefinement) {
  const double q = 1e-3, l = 10, h = 1, e = 1000, nu = 0.3;
  std::vector<double> w;
  for (int k : {1, 2, 4, 8}) {
    SceneDef s = test::cantilever_scene(l, h, e, nu);
    test::add_body_load(s, q);
    s.formulation = Formulation::Linear;
    auto m = build_model(s, box_mesh({l, h, h}, {20 * k, k, 2 * k}));
    State st = m->make_state();
    ASSERT_TRUE(solve_static(*m, st, s.mode).converged);
    w.push_back(tip_deflection(*m, st, l));
  }
  const double coarse_order = std::log2((w[1] - w[0]) / (w[2] - w[1]));
  const double ratio = (w[2] - w[1]) / (w[3] - w[2]);
  const double order = std::log2(ratio);
  const double extrapolated = w[3] + (w[3] - w[2]) / (ratio - 1);
  const double area = h * h, inertia = h * h * h * h / 12, g = e / (2 * (1 + nu));
  const double kappa = 10 * (1 + nu) / (12 + 11 * nu);
  const double load = q * area;  // per unit length
  const double timoshenko = -(load * std::pow(l, 4) / (8 * e * inertia) + load * l * l / (2 * kappa * g * area));
  std::printf("cantilever tip: %.6g %.6g %.6g %.6g; orders %.3f then %.3f; extrapolated %.6g; Timoshenko %.6g\n",
              w[0], w[1], w[2], w[3], coarse_order, order, extrapolated, timoshenko);
  EXPECT_GT(order, coarse_order);
  EXPECT_GT(order, 1.2);
  EXPECT_LT(order, 2.5);
  EXPECT_NEAR(extrapolated / timoshenko, 1.0, 0.03);
}

// Second method: under a load small enough for linear theory the corotational and the
// linear solutions agree (to 1e-3 relative); under a large load they differ, the corotational
// beam sagging less because it does not stretch.
TEST(Static, CorotationalMatchesLinearAtSmallLoad) {
  const double small_lin = run_cantilever(1, Formulation::Linear, 1e-5).tip;
  const double small_cr = run_cantilever(1, Formulation::Corotational, 1e-5).tip;
  EXPECT_NEAR(small_cr / small_lin, 1.0, 1e-3);
  const CantileverRun big_lin = run_cantilever(1, Formulation::Linear, 1.0);
  const CantileverRun big_cr = run_cantilever(1, Formulation::Corotational, 1.0);
  ASSERT_TRUE(big_cr.result.converged) << big_cr.result.status;
  EXPECT_GT(big_cr.result.iterations, 2);
  EXPECT_LT(std::abs(big_cr.tip), 0.95 * std::abs(big_lin.tip));
}

// Quantifies method large (SOFA) against polar on a bent beam: tip deflection differs by
// less than 2% at a sag of about 30% of the length; the figure is recorded.
TEST(Static, LargeAgainstPolarOnBentBeam) {
  const CantileverRun polar = run_cantilever(2, Formulation::Corotational, 0.5, {}, kernels::RotationMethod::Polar);
  const CantileverRun large = run_cantilever(2, Formulation::Corotational, 0.5, {}, kernels::RotationMethod::Large);
  ASSERT_TRUE(polar.result.converged && large.result.converged);
  const double rel = std::abs(large.tip - polar.tip) / std::abs(polar.tip);
  RecordProperty("tip_polar", std::to_string(polar.tip));
  RecordProperty("tip_large", std::to_string(large.tip));
  RecordProperty("relative_difference", std::to_string(rel));
  std::printf("bent beam tip: polar %.6g, large %.6g, relative difference %.3g (sag/length %.2f)\n", polar.tip,
              large.tip, rel, std::abs(polar.tip) / 10);
  EXPECT_GT(std::abs(polar.tip), 2.0);
  EXPECT_LT(rel, 0.02);
  EXPECT_GT(rel, 0.0);
}

// Second method: CHOLMOD, PCG with Jacobi and PCG with a stale Cholesky factor give the
// same converged equilibrium (to 1e-7 of the tip deflection).
TEST(Static, LinearSolversAgree) {
  SolverOptions direct;
  SolverOptions jacobi;
  jacobi.linear = LinearSolverKind::Pcg;
  SolverOptions stale = jacobi;
  stale.preconditioner = PcgPreconditionerKind::StaleCholesky;
  const CantileverRun a = run_cantilever(1, Formulation::Corotational, 5e-3, direct);
  const CantileverRun b = run_cantilever(1, Formulation::Corotational, 5e-3, jacobi);
  const CantileverRun c = run_cantilever(1, Formulation::Corotational, 5e-3, stale);
  for (const CantileverRun* r : {&a, &b, &c}) ASSERT_TRUE(r->result.converged) << r->result.status;
  EXPECT_NEAR(b.tip, a.tip, 1e-7 * std::abs(a.tip));
  EXPECT_NEAR(c.tip, a.tip, 1e-7 * std::abs(a.tip));
}

// The real-time scheme (steps mode): one linearization per step; with enough steps on a
// moderately bent beam it lands close to the converged equilibrium (within 2%).
TEST(Static, StepsModeApproachesConverged) {
  SceneDef s = test::cantilever_scene(10, 1, 1000, 0.3);
  test::add_body_load(s, 5e-3);
  const TetMesh mesh = box_mesh({10, 1, 1}, {10, 1, 1});
  auto conv = build_model(s, mesh);
  State a = conv->make_state();
  ASSERT_TRUE(solve_static(*conv, a, s.mode).converged);
  s.mode = StaticMode::Steps;
  s.steps = 20;
  auto steps = build_model(s, mesh);
  State b = steps->make_state();
  const StaticResult r = solve_static(*steps, b, s.mode);
  EXPECT_EQ(r.iterations, 20);
  const double ta = tip_deflection(*conv, a, 10), tb = tip_deflection(*steps, b, 10);
  EXPECT_NEAR(tb / ta, 1.0, 0.02);
}

// An unfixed body, and a body held on one axis only (3 rigid motions left: y, z translations and
// the rotation about x), are rejected when the model is built, naming `fixed`; the roller
// supports of roller_bar below (x, y, z each on one face) hold all 6 and pass.
TEST(Static, UnderConstrainedBodiesFailClearly) {
  SceneDef s = test::cantilever_scene(1, 1, 1000, 0.3);
  const TetMesh mesh = box_mesh({1, 1, 1}, {2, 2, 2});
  SceneDef unfixed = s;
  unfixed.fixed.clear();
  EXPECT_THROW(build_model(unfixed, mesh), InputError);
  SceneDef one_axis = s;
  one_axis.fixed[0].axes = {true, false, false};
  try {
    build_model(one_axis, mesh);
    FAIL() << "a body free to move was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fixed: the body"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("leave 3 of its 6 rigid motions free"), std::string::npos) << e.what();
  }
}

namespace {

// A bar along x on rollers: x held on the x = 0 face, y on the y = 0 face, z on the z = 0
// face (symmetry planes), so the stress is exactly uniaxial and linear elements reproduce
// the affine solution.
SceneDef roller_bar(double young, double poisson) {
  SceneDef s;
  s.path = "roller bar (test)";
  s.material.young = young;
  s.material.poisson = poisson;
  for (int a = 0; a < 3; ++a) {
    FixedDef f;
    f.select.kind = Selector::Kind::Box;
    f.select.box = {-1, -1, -1, 10, 10, 10};
    f.select.box[3 + a] = 1e-9;
    f.select.where = "roller";
    f.axes = {a == 0, a == 1, a == 2};
    s.fixed.push_back(f);
  }
  return s;
}

}  // namespace

// Sum of the support reactions in x over the nodes of the x = 0 face.
double reaction_x(const Model& m, const State& st) {
  double r = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    if (m.rest[3 * n] < 1e-9) r += st.force[3 * n];
  return r;
}

// Reference: uniaxial tension by a prescribed end displacement d on a roller bar: strain
// d / L everywhere, lateral strain -nu d / L, axial force E A d / L. The affine solution is
// exact for linear tetrahedra (tolerance 1e-9 relative), linear and corotational.
TEST(Static, UniaxialBarUnderEndDisplacement) {
  const double l = 4, w = 1, e = 200, nu = 0.25, d = 0.01;
  const TetMesh mesh = box_mesh({l, w, w}, {8, 2, 2});
  for (Formulation f : {Formulation::Linear, Formulation::Corotational}) {
    SceneDef s = roller_bar(e, nu);
    s.formulation = f;
    FixedDef pull;
    pull.select.kind = Selector::Kind::Box;
    pull.select.box = {l - 1e-9, -1, -1, l + 1, 2, 2};
    pull.select.where = "end";
    pull.axes = {true, false, false};
    pull.displacement = {d, 0, 0};
    s.fixed.push_back(pull);
    auto m = build_model(s, mesh);
    State st = m->make_state();
    ASSERT_TRUE(solve_static(*m, st, s.mode).converged);
    const double strain = d / l;
    for (int32_t n = 0; n < m->n_nodes; ++n) {
      EXPECT_NEAR(st.displacement(n, 0), strain * m->rest[3 * n], 1e-9 * d);
      EXPECT_NEAR(st.displacement(n, 1), -nu * strain * m->rest[3 * n + 1], 1e-9 * d);
      EXPECT_NEAR(st.displacement(n, 2), -nu * strain * m->rest[3 * n + 2], 1e-9 * d);
    }
    EXPECT_NEAR(reaction_x(*m, st), -e * w * w * strain, 1e-9 * e * strain);
  }
}

// Reference: a total force on a box is split equally over its nodes and balanced by the
// supports: the reactions sum to minus the applied force (1e-9 relative), also for
// forcePerNode (force times the node count). Reactions are F(x) - F_ext at the held DOFs.
TEST(Static, BoxLoadsAreBalancedBySupports) {
  const double l = 4, w = 1;
  const TetMesh mesh = box_mesh({l, w, w}, {8, 2, 2});
  for (bool per_node : {false, true}) {
    SceneDef s = roller_bar(200, 0.25);
    LoadDef load;
    load.select.kind = Selector::Kind::Box;
    load.select.box = {l - 1e-9, -1, -1, l + 1, 2, 2};
    load.select.where = "end";
    load.per_node = per_node;
    load.force = {0.5, 0, 0};
    s.loads.push_back(load);
    auto m = build_model(s, mesh);
    State st = m->make_state();
    ASSERT_TRUE(solve_static(*m, st, s.mode).converged);
    const double total = per_node ? 0.5 * 9 : 0.5;  // 3 x 3 end-face nodes
    EXPECT_NEAR(reaction_x(*m, st), -total, 1e-9 * total);  // the support pulls back
  }
}

// Reference: two materials in series on a roller bar pulled by a prescribed displacement d
// (nu = 0, interface on an element face): the axial force is d / (L1 / E1 + L2 / E2) per unit
// area, for the replacing override (`materials`) and the stacked one (`add`: E + (E2 - E)).
TEST(Static, MaterialRegionsInSeries) {
  const double l = 4, w = 1, e = 100, e2 = 300, nu = 0.0, d = 0.02;
  const TetMesh mesh = box_mesh({l, w, w}, {8, 2, 2});
  for (bool add : {false, true}) {
    SceneDef s = roller_bar(e, nu);
    s.formulation = Formulation::Linear;
    MaterialRegionDef r;
    r.select.kind = Selector::Kind::Box;
    r.select.box = {l / 2, -1, -1, l + 1, 2, 2};  // the far half, by element centroid
    r.select.where = "materials[0]";
    r.young = add ? e2 - e : e2;
    r.poisson = nu;
    r.add = add;
    s.materials.push_back(r);
    FixedDef pull;
    pull.select.kind = Selector::Kind::Box;
    pull.select.box = {l - 1e-9, -1, -1, l + 1, 2, 2};
    pull.select.where = "end";
    pull.axes = {true, false, false};
    pull.displacement = {d, 0, 0};
    s.fixed.push_back(pull);
    auto m = build_model(s, mesh);
    State st = m->make_state();
    ASSERT_TRUE(solve_static(*m, st, s.mode).converged);
    const double stress = d / (l / 2 / e + l / 2 / e2);
    EXPECT_NEAR(reaction_x(*m, st), -stress * w * w, 1e-9 * stress);
    for (int32_t n = 0; n < m->n_nodes; ++n)
      if (std::abs(m->rest[3 * n] - l / 2) < 1e-9) {
        EXPECT_NEAR(st.displacement(n, 0), stress / e * l / 2, 1e-9 * d);
      }
  }
}

// Invariant: the support reactions balance the weight, for both mass models (totalMass
// spread per node, massDensity lumped per element), to 1e-9 relative.
TEST(Static, ReactionsBalanceWeight) {
  const TetMesh mesh = box_mesh({2, 1, 1}, {4, 2, 2});
  for (bool total : {true, false}) {
    SceneDef s = test::cantilever_scene(2, 1, 1000, 0.3);
    if (total)
      s.material.total_mass = 0.75;
    else
      s.material.mass_density = 0.375;  // volume 2: the same mass
    s.gravity = {0, -2, -9.81};
    auto m = build_model(s, mesh);
    EXPECT_NEAR(m->total_mass, 0.75, 1e-12);
    State st = m->make_state();
    ASSERT_TRUE(solve_static(*m, st, s.mode).converged);
    double reaction[3] = {0, 0, 0};
    for (int32_t n = 0; n < m->n_nodes; ++n)
      for (int a = 0; a < 3; ++a)
        if (m->free_index[3 * n + a] < 0) reaction[a] += st.force[3 * n + a] - m->f_ext[3 * n + a];
    EXPECT_NEAR(reaction[1], -0.75 * -2, 1e-9 * 7.4);  // the supports carry the weight
    EXPECT_NEAR(reaction[2], -0.75 * -9.81, 1e-9 * 7.4);
  }
}
