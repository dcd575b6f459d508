// Coulomb friction with rigid obstacles (issue 13, docs/contact.md "Friction"). References:
//  - the closed form of the scheme: a free block pushed across a floor by T > mu W slides with
//    acceleration a = (T - mu W) / m, and the implicit Euler recursion v += a dt, x += v dt gives
//    x_n = a dt^2 n (n + 1) / 2; below mu W it holds;
//  - a second method on the same mesh: a floor that sticks everywhere acts as the floor nodes
//    pinned (fixed axes) where every one of them is pressed;
//  - invariants: Coulomb's cone at every touching node, the friction force against the motion.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/run.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "support/scene_fixture.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

constexpr double kMass = 0.008, kG = 9810, kMu = 0.5, kDt = 0.005;
constexpr int kSteps = 40;

// scenes/cube-floor/cube-slide.yaml with the push T (mN) along x and friction mu.
std::string sliding_cube(double push, double mu, const std::string& facets = "") {
  return test::edited_source("scenes/cube-floor/cube-slide.yaml",
                             {{"mesh: cube.msh", "mesh: " + test::source_path("scenes/cube-floor/cube.msh")},
                              {"force: [58.86, 0, 0]", "force: [" + std::to_string(push) + ", 0, 0]"},
                              {"friction: 0.5}", "friction: " + std::to_string(mu) + "}" + facets}});
}

using DynamicRun = test::Solved<DynamicResult>;

DynamicRun run_dynamic(const std::string& tag, const std::string& text) {
  return test::solve_fixture<DynamicResult>(tag, text, [](test::SceneFixture& f) { return solve_dynamic(*f.m, f.st); });
}

double mean_ux(const Model& m, const State& st) {
  double s = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n) s += st.u[3 * n];
  return s / m.n_nodes;
}

// Per touching node: |lambda_t| <= mu lambda_n / cos(pi / facets) (the polygon's corner), and the
// largest ratio |lambda_t| / (mu lambda_n) found.
double worst_cone_ratio(const Model& m, const State& st, double mu) {
  const int rps = m.constraints.contact.rows_per_slot;
  double worst = 0;
  for (int j = 0; j < st.contact.n_assigned; ++j) {
    const double ln = st.contact.lambda[rps * j];
    if (!(ln > 0)) continue;
    const double lt = std::hypot(st.contact.lambda[rps * j + 1], st.contact.lambda[rps * j + 2]);
    worst = std::max(worst, lt / (mu * ln));
  }
  return worst;
}

// scenes/finger-obstacle with the block's friction (the key left out for 0) and more edits.
std::string finger_on_block(double mu, std::initializer_list<std::pair<std::string, std::string>> more = {}) {
  std::string text = test::edited_source(
      "scenes/finger-obstacle/finger-obstacle.yaml",
      {{"mesh: ../finger/finger.vtk", "mesh: " + test::source_path("scenes/finger/finger.vtk")},
       {"size: [30, 10, 40]}", "size: [30, 10, 40]" + (mu > 0 ? ", friction: " + std::to_string(mu) : std::string()) + "}"}});
  for (const auto& [from, to] : more) text.replace(text.find(from), from.size(), to);
  return text;
}

}  // namespace

// T = 1.5 mu W: the block slides with a = (T - mu W) / m. Every step's friction is mu times the
// normal force (the push is along t1, a side's normal of the polygon: the exact coefficient), and
// the mean displacement follows the scheme's recursion to 1e-4 (the body's own elastic motion is
// what differs). Measured: 50.2768 against 50.2762 mm.
TEST(Friction, BlockPushedPastMuTimesItsWeightSlidesAtTheClosedFormAcceleration) {
  const double w = kMass * kG, push = 1.5 * kMu * w;
  DynamicRun a = run_dynamic("friction-slide", sliding_cube(push, kMu));
  ASSERT_FALSE(a.r.diverged) << a.r.divergence;
  const double acc = (push - kMu * w) / kMass;
  const double expected = acc * kDt * kDt * kSteps * (kSteps + 1) / 2;
  EXPECT_NEAR(mean_ux(*a.m, a.st), expected, 1e-4 * expected);
  ASSERT_FALSE(a.r.samples.empty());
  const auto& last = a.r.samples.back();
  ASSERT_EQ(last.contact_force.size(), 1u);
  const auto& f = last.contact_force[0];
  EXPECT_NEAR(f[2], w, 1e-6 * w);                 // the floor carries the weight
  EXPECT_NEAR(f[0], -kMu * f[2], 1e-6 * w);        // and resists with mu times it
  EXPECT_GT(last.contact_sliding[0], 0);
  // node by node the force lies in the octagon: mu up to its corner, mu / cos(pi / 8)
  EXPECT_LE(worst_cone_ratio(*a.m, a.st, kMu), 1 / std::cos(3.14159265358979 / 8) + 1e-9);
  EXPECT_EQ(a.st.contact.friction_unsettled, 0);
  // without friction the same push accelerates it by T / m
  DynamicRun free = run_dynamic("friction-slide-free", sliding_cube(push, 0));
  ASSERT_FALSE(free.r.diverged);
  const double free_expected = push / kMass * kDt * kDt * kSteps * (kSteps + 1) / 2;
  EXPECT_NEAR(mean_ux(*free.m, free.st), free_expected, 1e-4 * free_expected);
}

// T = 0.8 mu W: friction holds the block. Each step's slip is measured from where the step starts,
// so a sticking floor lets no drift build up: after 40 steps the block has moved by its elastic
// shear and the micro-slip of its lightly pressed edge nodes only (under 1% of what T = 1.5 mu W
// slides), and the floor's friction has settled against the push, below mu times its normal force.
TEST(Friction, BlockPushedBelowMuTimesItsWeightHolds) {
  const double w = kMass * kG, push = 0.8 * kMu * w;
  DynamicRun a = run_dynamic("friction-hold", sliding_cube(push, kMu));
  ASSERT_FALSE(a.r.diverged) << a.r.divergence;
  const double slide = (1.5 * kMu * w - kMu * w) / kMass * kDt * kDt * kSteps * (kSteps + 1) / 2;
  EXPECT_LT(std::abs(mean_ux(*a.m, a.st)), 0.01 * slide);
  const auto& last = a.r.samples.back();
  EXPECT_NEAR(last.contact_force[0][0], -push, 0.05 * push);
  EXPECT_LT(std::hypot(last.contact_force[0][0], last.contact_force[0][1]), 0.9 * kMu * last.contact_force[0][2]);
  EXPECT_LT(last.contact_sliding[0], last.contact_touching[0]);
}

// A floor that sticks (mu 100) under a block clamped at x = 0, pressed down by 20 W and pushed
// sideways: the same answer as the floor nodes pinned in every axis (1e-7 of the largest
// displacement), since every floor node is pressed and none may slip. The floor's force balances
// the pinned nodes' reactions there.
TEST(Friction, StickingFloorActsAsPinnedFloorNodes) {
  const std::string head = "units: mm-kg-s\nmesh: " + test::source_path("scenes/cube-floor/cube.msh") +
                           "\nmaterial: {youngModulus: 1000, poissonRatio: 0.3, totalMass: 0.008}\n"
                           "gravity: [0, 0, -9810]\n"
                           "loads:\n  - {box: [-1, -1, 19, 21, 21, 21], force: [0, 30, -1570]}\n";
  const std::string tail = "task: forward\nsolver: {linear: cholmod, tolerance: 1.0e-11, maxIterations: 100}\n";
  const auto dir = test::temp_dir("friction-stick");
  const SceneDef sc = load_scene(test::write_text(
      dir / "c.yaml", head + "fixed:\n  - box: [-1, -1, -1, 0.1, 21, 21]\n" +
                          "obstacles:\n  - {name: floor, type: plane, point: [0, 0, 0], normal: [0, 0, 1], friction: 100}\n" + tail));
  const SceneDef sp = load_scene(test::write_text(
      dir / "p.yaml", head + "fixed:\n  - box: [-1, -1, -1, 0.1, 21, 21]\n  - box: [-1, -1, -0.1, 21, 21, 0.1]\n" + tail));
  auto mc = build_model(sc), mp = build_model(sp);
  State a = mc->make_state(), b = mp->make_state();
  const ConstrainedResult ra = solve_constrained(*mc, a, sc.task_spec());
  const ConstrainedResult rb = solve_constrained(*mp, b, sp.task_spec());
  ASSERT_TRUE(ra.converged) << ra.divergence;
  ASSERT_TRUE(rb.converged) << rb.divergence;
  double big = 0, diff = 0;
  for (std::size_t i = 0; i < a.u.size(); ++i) big = std::max(big, std::abs(b.u[i])), diff = std::max(diff, std::abs(a.u[i] - b.u[i]));
  EXPECT_GT(big, 0.05);
  EXPECT_LT(diff, 1e-7 * big);
  const auto& s = ra.samples.back();
  EXPECT_EQ(s.contact_touching[0], 20);  // the 25 floor nodes less the 5 clamped ones
  EXPECT_EQ(s.contact_sliding[0], 0);
  // the pinned floor's reaction there equals the contact force
  std::array<double, 3> reaction{0, 0, 0};
  for (int32_t n = 0; n < mp->n_nodes; ++n)
    if (std::abs(mp->rest[3 * n + 2]) < 1e-9 && mp->rest[3 * n] > 0.1)
      for (int k = 0; k < 3; ++k) reaction[k] += b.force[3 * n + k] - mp->f_ext[3 * n + k];
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.contact_force[0][k], reaction[k], 1e-6 * std::abs(reaction[2])) << k;
}

// The Finger curling against the block of scenes/finger-obstacle: friction resists the tip's
// slide along the block face, so the cable needs more tension for the same 14 mm pull as mu
// grows (measured 1637.4, 1684.6, 1728.3, 1782.0 mN at mu 0, 0.3, 0.6, 1), converged, with
// Coulomb's cone (within the octagon's corner, 1 / cos(pi / 8)) at every touching node.
TEST(Friction, FingerOnTheBlockNeedsMoreTensionAsMuGrows) {
  double last = 0;
  for (double mu : {0.0, 0.3, 0.6, 1.0}) {
    test::SceneFixture f = test::load_fixture("friction-finger", finger_on_block(mu));
    const auto& m = f.m;
    State& st = f.st;
    const ConstrainedResult r = solve_constrained(*m, st, f.scene.task_spec());
    ASSERT_TRUE(r.converged) << mu << ": " << r.divergence;
    const double tension = st.lambda[0];
    EXPECT_GT(tension, last + 30) << mu;
    last = tension;
    if (mu > 0) {
      EXPECT_LE(worst_cone_ratio(*m, st, mu), 1 / std::cos(3.14159265358979 / 8) + 1e-9) << mu;
      EXPECT_GE(worst_cone_ratio(*m, st, mu), 1 - 1e-9) << mu;  // the tip slides along the face
      // the friction on the body opposes the tip's slide (+x, towards the free end) along the face
      EXPECT_LT(r.samples.back().contact_tangential[0][0], 0) << mu;
    }
  }
}

// Bad input: the coefficient, the polygon and the tasks that do not take friction, each named in
// the message (the temporary file's name says nothing of friction).
TEST(Friction, BadInputNamesTheField) {
  const std::string base = sliding_cube(10, kMu);
  auto error_of = [&](const std::string& text) {
    const auto dir = test::temp_dir("coulomb-bad");
    try {
      load_scene(test::write_text(dir / "s.yaml", text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  const std::string negative = error_of(replaced("friction: 0.500000}", "friction: -0.2}"));
  EXPECT_NE(negative.find("obstacles[0].friction: must be a finite number >= 0 (the Coulomb coefficient)"), std::string::npos)
      << negative;
  const std::string facets = error_of(replaced("friction: 0.500000}", "friction: 0.5}\ncontact: {frictionFacets: 6}"));
  EXPECT_NE(facets.find("contact.frictionFacets: must be 4, 8 or 16"), std::string::npos) << facets;
  const std::string dynamic_block = "\ntask: dynamic\ndynamic: {dt: 0.005, steps: 40, rayleighStiffness: 0.01, rayleighMass: 0}";
  const std::string inverse = error_of(replaced(dynamic_block, "\nfixed:\n  - box: [-1, -1, -1, 0.1, 21, 21]\neffectors:\n"
                                                               "  - {name: tip, point: [20, 10, 10], effectorGoal: [20, 12, 10]}\n"
                                                               "task: inverse"));
  EXPECT_NE(inverse.find("obstacles[0].friction: friction is not yet available in the inverse"), std::string::npos) << inverse;
  const std::string inverse_dynamics = error_of(replaced(
      dynamic_block, "\nactuators:\n  - {name: c, type: cable, pullPoint: [30, 10, 10], points: [[20, 10, 10]]}\n"
                     "effectors:\n  - {name: tip, point: [20, 10, 10]}\ntask: dynamic\n"
                     "dynamic: {dt: 0.005, steps: 4, inverse: true}"));
  EXPECT_NE(inverse_dynamics.find("nor in inverse dynamics"), std::string::npos) << inverse_dynamics;
}

// Steps mode (one linearization per step, the slip of each step its own): the Finger pulled to
// 6, 12 and 14 mm in 20 steps each into the block with mu 0.5 never lets a node into the block,
// and ends with more tension than frictionless (the tip's slide along the face is resisted).
TEST(Friction, StepsModeKeepsTheBodyOutAndResistsTheSlide) {
  double tension[2] = {0, 0};
  for (int with : {0, 1}) {
    test::SceneFixture f = test::load_fixture(
        "coulomb-steps", finger_on_block(with ? 0.5 : 0, {{"mode: converged", "mode: steps\nstepsPerGoal: 20"},
                                                          {"trajectory: [2, 4, 6, 8, 10, 12, 14]", "trajectory: [6, 12, 14]"}}));
    const auto& m = f.m;
    State& st = f.st;
    const ConstrainedResult r = solve_constrained(*m, st, f.scene.task_spec());
    ASSERT_TRUE(r.completed) << r.status;
    ASSERT_EQ(r.samples.size(), 60u);
    for (const auto& smp : r.samples) EXPECT_GE(smp.contact_gap, -m->constraints.contact.tolerance) << smp.index;
    tension[with] = st.lambda[0];
  }
  EXPECT_GT(tension[1], tension[0] + 20);
}

// Friction that does not settle is said: the Finger (polar method, consistent tangent) pulled
// to 11.99 and then 12 mm into the block with mu 20 (and back to 2 mm, off the block) ends with its last QP's friction passes at
// their cap (docs/contact.md, "Friction that does not settle"), and the status says so; at mu 5
// the passes settle (since their half steps: before them they cycled there too) and the status is
// silent.
TEST(Friction, UnsettledFrictionIsFlaggedInTheStatus) {
  auto run = [](double mu) {
    SceneDef s = load_scene(test::source_path("scenes/finger-obstacle/finger-obstacle.yaml"));
    s.actuators[0].trajectory = {11.99, 12, 2};
    s.obstacles[0].friction = mu;
    s.method = kernels::RotationMethod::Polar;
    s.solver.consistent_tangent = true;
    const auto m = build_model(s);
    State st = m->make_state();
    return solve_constrained(*m, st, s.task_spec());
  };
  const ConstrainedResult bad = run(20), good = run(5);
  ASSERT_EQ(bad.samples.size(), 3u);
  EXPECT_FALSE(bad.samples[0].friction_settled);
  EXPECT_FALSE(bad.samples[1].friction_settled);
  // back at 2 mm the tip has left the block: no frictional contact, nothing unsettled (the flag is
  // that goal's, not the one before)
  EXPECT_EQ(bad.samples[2].contact_touching[0], 0);
  EXPECT_TRUE(bad.samples[2].friction_settled);
  EXPECT_NE(bad.status.find("friction not settled at 2 goals"), std::string::npos) << bad.status;
  ASSERT_TRUE(good.converged) << good.status;
  EXPECT_TRUE(good.samples.back().friction_settled);
  EXPECT_EQ(good.status.find("friction not settled"), std::string::npos) << good.status;
}
