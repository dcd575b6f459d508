// Frictionless contact with rigid obstacles (issue 13, docs/contact.md). References:
//  - a second method on the same mesh: the contact nodes held by a prescribed z = 0 (fixed axes)
//    instead of the obstacle; the reaction there must equal the contact force (the same discrete
//    problem when every touching node pushes);
//  - Euler-Bernoulli beam theory: a propped cantilever under its weight carries 3/8 of it at the
//    prop; a cantilever pushed at its tip has stiffness 3 E I / L^3;
//  - the forward contact answer, which the inverse task must reproduce from its goal;
//  - invariants: no surface node inside an obstacle beyond the tolerance, forces along the normal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <fstream>
#include <sstream>

#include "engine/batch/sweep.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/error.hpp"
#include "engine/run.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "support/finger_text.hpp"
#include "support/scene_fixture.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

using Solved = test::Solved<ConstrainedResult>;

Solved solve(const std::string& tag, const std::string& text) { return test::solve_constrained_text(tag, text); }

// The beam of scenes/beam (100 x 10 x 10 mm, 40 x 4 x 4 cells, SI), clamped at x = 0, stiff enough
// (E 50 MPa) for small deflections, under gravity -z; `extra` adds keys.
std::string beam(const std::string& extra, const char* gravity = "[0, 0, -9.81]") {
  return "units: SI\nmesh: " + test::source_path("scenes/beam/beam.msh") +
         "\nmaterial: {youngModulus: 5.0e7, poissonRatio: 0.3, massDensity: 1100}\n"
         "gravity: " + gravity + "\nfixed:\n  - box: [-0.001, -0.001, -0.001, 0.0001, 0.011, 0.011]\n" + extra +
         "solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 50}\n";
}

// A box under the tip end whose top face z = 0 reaches the nodes at x = 0.1 only (the next ones
// are 2.5 mm inboard).
const char* kProp = "obstacles:\n  - {name: prop, type: box, center: [0.105, 0.005, -0.005], size: [0.011, 0.03, 0.01]}\n";

double weight() { return 1100 * 9.81 * 0.1 * 0.01 * 0.01; }

// The reaction R = F(x) - F_ext along z at the nodes whose z is fixed at x = 0.1.
double tip_reaction(const Model& m, const State& st) {
  double r = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    if (std::abs(m.rest[3 * n] - 0.1) < 1e-9 && std::abs(m.rest[3 * n + 2]) < 1e-9 && m.free_index[3 * n + 2] < 0)
      r += st.force[3 * n + 2] - m.f_ext[3 * n + 2];
  return r;
}

// A block over the Finger's tip, 3 mm above its top face (y = 15): the curling tip presses on it.
const char* kBlock = "obstacles:\n  - {name: block, type: box, center: [-95, 23, 7.5], size: [30, 10, 40]}\n";

}  // namespace

// The propped cantilever: the prop carries 3/8 of the weight (beam theory; measured 0.07% off on
// this mesh), the clamp the rest (the whole beam's balance, 1e-8), exactly what the same beam with its tip nodes held at z = 0 carries there (the
// second method: 1e-7), no node enters the prop, and the force is along its top face's normal.
TEST(Contact, ProppedCantileverMatchesTheHeldTipAndBeamTheory) {
  Solved c = solve("contact-prop", beam(std::string(kProp) + "task: static\n"));
  ASSERT_TRUE(c.r.converged) << c.r.status;
  const ConstraintSample& s = c.r.samples.back();
  ASSERT_EQ(s.contact_force.size(), 1u);
  EXPECT_EQ(s.contact_touching[0], 5);  // the five bottom nodes at the tip
  EXPECT_NEAR(s.contact_force[0][0], 0, 1e-12);
  EXPECT_NEAR(s.contact_force[0][1], 0, 1e-12);
  EXPECT_GE(s.contact_gap, -c.m->constraints.contact.tolerance);
  EXPECT_FALSE(s.contact_penetrates);
  EXPECT_NEAR(s.contact_force[0][2], 3.0 / 8 * weight(), 0.005 * 3.0 / 8 * weight());
  // the balance of the whole beam: the clamp's reaction and the prop's force carry the weight
  double clamp = 0;
  for (int32_t n = 0; n < c.m->n_nodes; ++n)
    if (c.m->free_index[3 * n + 2] < 0) clamp += c.st.force[3 * n + 2] - c.m->f_ext[3 * n + 2];
  EXPECT_NEAR(clamp + s.contact_force[0][2], weight(), 1e-8 * weight());

  Solved held = solve("contact-prop-held", beam("  - {box: [0.0999, -0.001, -0.0001, 0.1001, 0.011, 0.0001], axes: [z]}\n"
                                             "task: static\n"));
  ASSERT_TRUE(held.r.converged) << held.r.status;
  const double r = tip_reaction(*held.m, held.st);
  EXPECT_NEAR(s.contact_force[0][2], r, 1e-7 * r);
  // the same deformed shape
  double diff = 0, size = 0;
  for (std::size_t i = 0; i < c.st.u.size(); ++i)
    diff = std::max(diff, std::abs(c.st.u[i] - held.st.u[i])), size = std::max(size, std::abs(held.st.u[i]));
  EXPECT_LT(diff, 1e-7 * size);
}

// The prop moved up under the tip of a weightless cantilever in two goals (1 and 2 mm lift): the
// tip follows it (gap 0); at 1 mm the force is the reaction of the same beam with its tip nodes
// moved up 1 mm by a prescribed displacement (the second method, 1e-7); it is linear in the lift
// (small deflection, 1%), and the cantilever's tip stiffness 3 E I / L^3 of beam theory is met
// within 30% (linear tetrahedra, four across, are stiff in bending: measured 25% here).
TEST(Contact, MovingPropLiftsTheTipAsAPrescribedDisplacementDoes) {
  Solved c = solve("contact-lift", beam("obstacles:\n  - {name: prop, type: box, center: [0.105, 0.005, -0.0051], size: [0.011, "
                                        "0.03, 0.01], trajectory: [[0, 0, 0.0011], [0, 0, 0.0021]]}\ntask: static\n",
                                        "[0, 0, 0]"));
  ASSERT_TRUE(c.r.converged) << c.r.status;
  ASSERT_EQ(c.r.samples.size(), 2u);
  const double f1 = c.r.samples[0].contact_force[0][2], f2 = c.r.samples[1].contact_force[0][2];
  for (const ConstraintSample& s : c.r.samples) {
    EXPECT_GE(s.contact_gap, -c.m->constraints.contact.tolerance);
    EXPECT_LE(s.contact_gap, 1e-12);  // touching
    EXPECT_EQ(s.contact_touching[0], 5);
    EXPECT_NEAR(s.contact_force[0][0], 0, 1e-12);
  }
  EXPECT_NEAR(f2 / f1, 2.0, 0.01);
  const double ei = 5.0e7 * std::pow(0.01, 4) / 12, k = 3 * ei / std::pow(0.1, 3);
  EXPECT_NEAR(f1, k * 0.001, 0.3 * k * 0.001);

  Solved held = solve("contact-lift-held", beam("  - {box: [0.0999, -0.001, -0.0001, 0.1001, 0.011, 0.0001], axes: [z], "
                                                "displacement: [0, 0, 0.001]}\ntask: static\n",
                                                "[0, 0, 0]"));
  ASSERT_TRUE(held.r.converged) << held.r.status;
  EXPECT_NEAR(f1, tip_reaction(*held.m, held.st), 1e-7 * f1);
}

// The Finger curling into a block: it stops at the block (no node inside it), the block pushes
// down (-y, its bottom face's normal), and the cable needs more tension for the same 10 mm than
// in free air; 30 iterations at most from rest.
TEST(Contact, FingerStopsAtTheBlock) {
  const std::string disp = "    valueType: displacement\n    value: 10\n";
  const std::string fwd = "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n";
  Solved in_air = solve("contact-finger-free", test::finger_text(disp, fwd));
  Solved c = solve("contact-finger", test::finger_text(disp, fwd + kBlock));
  ASSERT_TRUE(in_air.r.converged && c.r.converged) << c.r.status;
  const ConstraintSample& s = c.r.samples.back();
  EXPECT_GE(s.contact_gap, -c.m->constraints.contact.tolerance);
  EXPECT_GT(s.contact_touching[0], 0);
  EXPECT_LT(s.contact_force[0][1], -1.0);  // mN
  EXPECT_NEAR(s.contact_force[0][0], 0, 1e-9 * std::abs(s.contact_force[0][1]));
  EXPECT_GT(s.lambda[0], in_air.r.samples.back().lambda[0] + 10);
  EXPECT_LT(s.effector[0][1], in_air.r.samples.back().effector[0][1] - 0.5);  // held down
  // in free air the tip rises above the block's underside; with it no node does
  double highest = -INFINITY;
  for (int32_t n = 0; n < c.m->n_nodes; ++n)
    if (c.m->rest[3 * n] < -80) highest = std::max(highest, c.st.position(n, 1));
  EXPECT_LE(highest, 18 + c.m->constraints.contact.tolerance);
  EXPECT_LE(c.r.iterations, 30);
}

// The inverse task with the block: a goal for the tip's x and y that one cable reaches only with
// the block's help (the forward answer above). With the block, the inverse task reaches it and
// finds the forward answer's tension and contact force (1e-8); without the block, the same goal
// is out of reach (one cable, two coordinates off the free curl).
TEST(Contact, InverseReachesAGoalThatNeedsTheContact) {
  Solved fwd = solve("contact-finger-fwd", test::finger_text("    valueType: displacement\n    value: 10\n",
                                               "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n" +
                                                   std::string(kBlock)));
  ASSERT_TRUE(fwd.r.converged);
  const ConstraintSample& f = fwd.r.samples.back();
  const std::string goal = test::inverse_tip_goal(f.effector[0][0], f.effector[0][1]);
  Solved inv = solve("contact-finger-inv", test::finger_text("", goal + std::string(kBlock)));
  ASSERT_TRUE(inv.r.converged) << inv.r.status;
  EXPECT_TRUE(inv.r.goals_reached) << inv.r.status;
  const ConstraintSample& s = inv.r.samples.back();
  EXPECT_NEAR(s.lambda[0], f.lambda[0], 1e-8 * f.lambda[0]);
  EXPECT_NEAR(s.contact_force[0][1], f.contact_force[0][1], 1e-8 * std::abs(f.contact_force[0][1]));
  EXPECT_GE(s.contact_gap, -inv.m->constraints.contact.tolerance);
  EXPECT_NE(inv.r.status.find("in contact with block"), std::string::npos) << inv.r.status;

  Solved none = solve("contact-finger-inv-free", test::finger_text("", goal));
  EXPECT_FALSE(none.r.goals_reached) << none.r.status;
  EXPECT_GT(none.r.worst_goal_error, 0.1);
}

// Dynamics (SOFA's semi-implicit step, one linearization per step): the cable pulled 10 mm at
// once throws the tip against the block. No step lets a node into it: a step whose answer runs a
// node without a row into the block is solved again with that pair in view. Held for 10 s, the
// motion settles on the static forward answer with the block (tension, block force and tip, 1e-7).
TEST(Contact, DynamicFingerHitsTheBlockAndSettlesOnTheStaticAnswer) {
  const std::string disp = "    valueType: displacement\n    value: 10\n";
  Solved stat = solve("contact-finger-static",
                      test::finger_text(disp, "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n" + std::string(kBlock)));
  ASSERT_TRUE(stat.r.converged);
  const auto dir = test::temp_dir("contact-finger-dyn");
  const SceneDef s = load_scene(test::write_text(
      dir / "s.yaml", test::finger_text(disp, "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: dynamic\n"
                                   "dynamic: {dt: 0.01, steps: 1000, rayleighStiffness: 0.1, rayleighMass: 0.1}\n" +
                                       std::string(kBlock))));
  auto m = build_model(s);
  State st = m->make_state();
  const DynamicResult r = solve_dynamic(*m, st);
  ASSERT_FALSE(r.diverged) << r.status;
  ASSERT_EQ(r.samples.size(), 1000u);
  double deepest = 0, hardest = 0;
  for (const ConstraintSample& k : r.samples) {
    deepest = std::min(deepest, k.contact_gap);
    hardest = std::max(hardest, -k.contact_force[0][1]);
  }
  EXPECT_GE(deepest, -m->constraints.contact.tolerance);
  EXPECT_GT(hardest, 10 * 28.0);  // the impact: far more than the static force
  const ConstraintSample& f = stat.r.samples.back();
  const ConstraintSample& d = r.samples.back();
  EXPECT_NEAR(d.lambda[0], f.lambda[0], 1e-7 * f.lambda[0]);
  EXPECT_NEAR(d.contact_force[0][1], f.contact_force[0][1], 1e-7 * std::abs(f.contact_force[0][1]));
  EXPECT_NEAR(d.effector[0][1], f.effector[0][1], 1e-7 * m->length_scale);
}

// Steps mode (one linearization per step, 20 steps per goal of the cable trajectory): no step ends
// with a node inside the block, and the block pushes once the tip reaches it.
TEST(Contact, StepsModeNeverEntersTheBlock) {
  Solved c = solve("contact-finger-steps",
                   test::finger_text("    valueType: displacement\n    trajectory: [6, 12, 14]\n",
                          "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\nmode: steps\n"
                          "stepsPerGoal: 20\n" + std::string(kBlock)));
  ASSERT_TRUE(c.r.completed) << c.r.status;
  ASSERT_EQ(c.r.samples.size(), 60u);
  for (const ConstraintSample& k : c.r.samples) EXPECT_GE(k.contact_gap, -c.m->constraints.contact.tolerance) << k.index;
  EXPECT_LT(c.r.samples.back().contact_force[0][1], -1.0);
}

// Too few contact rows: the answer is flagged (a node inside the prop, with the pairs that found
// no row counted), not iterated on until the run diverges.
TEST(Contact, TooFewRowsIsFlagged) {
  Solved c = solve("contact-few", beam(std::string(kProp) + "contact: {maxContacts: 2, distance: 0.0001}\ntask: static\n"));
  ASSERT_TRUE(c.r.completed);
  const ConstraintSample& s = c.r.samples.back();
  EXPECT_TRUE(s.contact_penetrates);
  EXPECT_GT(s.contact_overflow, 0);
  EXPECT_NE(c.r.status.find("raise contact.maxContacts"), std::string::npos) << c.r.status;
}

TEST(Contact, BadInputNamesTheObstacle) {
  auto err = [](const std::string& text) {
    try {
      const auto dir = test::temp_dir("contact-bad");
      build_model(load_scene(test::write_text(dir / "s.yaml", text)));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // the rest shape enters the obstacle
  const std::string inside =
      err(beam("obstacles:\n  - {name: wall, type: sphere, center: [0.1, 0.005, 0.005], radius: 0.004}\ntask: static\n"));
  EXPECT_NE(inside.find("obstacle 'wall'"), std::string::npos) << inside;
  EXPECT_NE(inside.find("rest shape enters the obstacle"), std::string::npos) << inside;
  EXPECT_NE(err(beam("obstacles:\n  - {type: sphere, center: [1, 0, 0]}\ntask: static\n")).find("radius is required"),
            std::string::npos);
  EXPECT_NE(err(beam("obstacles:\n  - {type: plane, point: [1, 0, 0], normal: [0, 0, 0]}\ntask: static\n"))
                .find("obstacles[0].normal: must not be the zero vector"),
            std::string::npos);
  EXPECT_NE(err(beam("obstacles:\n  - {type: box, center: [1, 0, 0], size: [1, 1, 1], radius: 2}\ntask: static\n"))
                .find("obstacles[0].radius: not a key of a box obstacle"),
            std::string::npos);
  EXPECT_NE(err(beam("obstacles:\n  - {type: cone, center: [1, 0, 0]}\ntask: static\n")).find("'cone' is not one of"),
            std::string::npos);
  EXPECT_NE(err(beam("contact: {maxContacts: 3}\ntask: static\n")).find("contact options need obstacles"), std::string::npos);
  EXPECT_NE(err(beam("obstacles:\n  - {type: plane, point: [0, 0, -1], normal: [0, 0, 1]}\ncontact: {maxContacts: 0}\n"
                     "task: static\n"))
                .find("contact.maxContacts: must lie in 1..1024"),
            std::string::npos);
  // a moving obstacle outside converged mode would jump a goal's translation in one step
  EXPECT_NE(err(beam("obstacles:\n  - {type: plane, point: [0, 0, -1], normal: [0, 0, 1], trajectory: [[0, 0, 0.1]]}\n"
                     "task: static\nmode: steps\n"))
                .find("obstacles[0].trajectory: a moving obstacle needs mode: converged"),
            std::string::npos);
}

// The bundled scene through `tendril run`'s path: result.json's contact block and trajectory.csv's
// contact columns say what the contact does, per step.
TEST(Contact, FingerObstacleSceneWritesTheContactForces) {
  const auto dir = test::temp_dir("contact-scene");
  const RunOutcome o = run_scene(test::source_path("scenes/finger-obstacle/finger-obstacle.yaml"), dir.string());
  ASSERT_TRUE(o.converged) << o.status;
  std::ifstream in(dir / "result.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("contact"));
  const auto& block = j["contact"]["obstacles"][0];
  EXPECT_EQ(block["name"], "block");
  EXPECT_LT(block["force"][1].get<double>(), -100.0);  // mN, pushing down at 14 mm
  EXPECT_GT(block["touching_nodes"].get<int>(), 0);
  EXPECT_FALSE(j["contact"]["penetrates"].get<bool>());
  EXPECT_EQ(j["contact"]["pairs_without_row"].get<int>(), 0);
  std::ifstream csv(dir / "trajectory.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_NE(header.find(",block.force.x,block.force.y,block.force.z,block.touching,contact.smallest_gap"), std::string::npos)
      << header;
  int rows = 0, pressing = 0;
  while (std::getline(csv, row)) {
    ++rows;
    // the fields by the header's names
    std::vector<std::string> h, v;
    std::stringstream hs(header), vs(row);
    for (std::string f; std::getline(hs, f, ',');) h.push_back(f);
    for (std::string f; std::getline(vs, f, ',');) v.push_back(f);
    ASSERT_EQ(h.size(), v.size());
    for (std::size_t i = 0; i < h.size(); ++i) {
      if (h[i] == "block.force.y" && std::stod(v[i]) < -1.0) ++pressing;
      if (h[i] == "contact.smallest_gap") {
        EXPECT_GE(std::stod(v[i]), -1e-6 * 110) << row;
      }
    }
  }
  EXPECT_EQ(rows, 7);
  EXPECT_EQ(pressing, 3);  // 10, 12 and 14 mm
}

// A workspace sweep of the Finger into the block (cable 0..14 mm, 8 samples of one warm-started
// chain) solves each sample with the contact rows: at 10, 12 and 14 mm its tension and block force
// are the forward task's goals' (1e-7 of the tension, 1e-6 of the force), and results.csv carries
// the contact columns. (With the chain predictor's extrapolated start, 12 -> 14 mm failed in 410
// iterations: contact scenes start each sample from the one before.) Friction in a sweep is
// refused.
TEST(Contact, WorkspaceSweepMatchesTheForwardGoals) {
  const std::string mesh = "mesh: " + test::source_path("scenes/finger/finger.vtk");
  Solved f = solve("contact-sweep-forward",
                   test::edited_source("scenes/finger-obstacle/finger-obstacle.yaml",
                                       {{"mesh: ../finger/finger.vtk", mesh},
                                        {"trajectory: [2, 4, 6, 8, 10, 12, 14]", "trajectory: [10, 12, 14]"}}));
  ASSERT_TRUE(f.r.converged) << f.r.status;
  const std::string sweep_text = test::edited_source(
      "scenes/finger-obstacle/finger-obstacle.yaml",
      {{"mesh: ../finger/finger.vtk", mesh}, {"    trajectory: [2, 4, 6, 8, 10, 12, 14]", "    value: 0"}}) +
      "sweep:\n  type: workspace\n  sampling: grid\n  chainLength: 100\n  inputs:\n"
      "    - {actuator: cable, range: [0, 14], count: 8}\n";
  const auto dir = test::temp_dir("contact-sweep");
  const std::string scene = test::write_text(dir / "s.yaml", sweep_text);
  run_sweep(scene, (dir / "out").string(), false);
  std::ifstream in(dir / "out" / "results.csv");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  {
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) head.push_back(c);
  }
  auto col = [&](const std::string& name) { return int(std::find(head.begin(), head.end(), name) - head.begin()); };
  ASSERT_LT(col("block.force.y"), int(head.size()));
  ASSERT_LT(col("contact.smallest_gap"), int(head.size()));
  int matched = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) v.push_back(std::atof(c.c_str()));
    const double pull = v[col("cable.input")];
    EXPECT_EQ(v[col("converged")], 1) << pull;
    for (std::size_t g = 0; g < f.r.samples.size(); ++g) {
      const double goal = 10 + 2 * double(g);
      if (std::abs(pull - goal) > 1e-9) continue;
      const auto& smp = f.r.samples[g];
      EXPECT_NEAR(v[col("cable.lambda")], smp.lambda[0], 1e-7 * smp.lambda[0]) << goal;
      EXPECT_NEAR(v[col("block.force.y")], smp.contact_force[0][1], 1e-6 * std::abs(smp.contact_force[0][1])) << goal;
      EXPECT_EQ(int(v[col("block.touching")]), smp.contact_touching[0]) << goal;
      ++matched;
    }
  }
  EXPECT_EQ(matched, 3);  // 10, 12 and 14 are samples of the grid 0, 2, ..., 14
  // refusals
  auto error_of = [&](const std::string& text) {
    try {
      load_scene(test::write_text(test::temp_dir("contact-sweep-bad") / "s.yaml", text));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string fric = sweep_text;
  fric.replace(fric.find("size: [30, 10, 40]}"), 19, "size: [30, 10, 40], friction: 0.3}");
  EXPECT_NE(error_of(fric).find("friction is not available in sweeps"), std::string::npos) << error_of(fric);
  std::string design = sweep_text.substr(0, sweep_text.find("sweep:\n")) +
                       "sweep:\n  kind: design\n  inputs:\n    - {parameter: material.youngModulus, values: [500, 600]}\n"
                       "  load: {actuator: cable, values: [0, 5]}\n";
  EXPECT_NE(error_of(design).find("contact is not yet available in design sweeps"), std::string::npos) << error_of(design);
}

namespace {

// The kinematic Jacobian at the Finger's 12 mm pull into the block (kBlock with friction mu; polar
// method, consistent tangent) against central differences (+-1e-3 mm) of the forward model's tip
// in the cable's displacement, each solved from rest: the largest |J - FD|, the largest miss of
// the contact-free formula W_ea W_aa^-1 from the same W, and the largest |FD|.
struct JacobianCheck {
  double err = INFINITY, miss = 0, scale = 0;
  int touching = 0, sliding = 0;
  int64_t unsettled = 0;  ///< the 12 mm solve's friction passes that hit their cap
};
JacobianCheck jacobian_against_differences(double mu, double from = 0) {
  auto scene = [mu, from](double pull) {
    char act[160];
    if (from > 0)  // two goals: from, then pull (the slip is measured from the first's answer)
      std::snprintf(act, sizeof act, "    valueType: displacement\n    trajectory: [%.17g, %.17g]\n", from, pull);
    else
      std::snprintf(act, sizeof act, "    valueType: displacement\n    value: %.17g\n", pull);
    SceneDef s = load_scene(test::write_text(
        test::temp_dir("contact-jacobian") / "s.yaml",
        test::finger_text(act, "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n" + std::string(kBlock))));
    s.method = kernels::RotationMethod::Polar;
    s.solver.consistent_tangent = true;
    s.obstacles[0].friction = mu;
    return s;
  };
  JacobianCheck out;
  const SceneDef s = scene(12);
  const auto m = build_model(s);
  State st = m->make_state();
  const ConstrainedResult r = solve_constrained(*m, st, s.task_spec());
  if (!r.converged) return out;
  out.touching = r.samples.back().contact_touching[0];
  for (int j = 0; j < st.contact.n_assigned; ++j) out.sliding += contact::on_friction_bound(*m, st, j);
  out.unsettled = st.contact.friction_unsettled;
  const std::vector<double> jac = kinematic_jacobian(*m, st);  // 3 x 1
  const int k = m->constraints.n_rows();
  const double waa = st.w[std::size_t(3) * k + 3];
  const double h = 1e-3;
  std::array<double, 3> tip[2];
  for (int side = 0; side < 2; ++side) {
    const SceneDef g = scene(12 + (side == 0 ? h : -h));
    const auto gm = build_model(g);
    State gs = gm->make_state();
    const ConstrainedResult gr = solve_constrained(*gm, gs, g.task_spec());
    if (!gr.converged || gr.samples.back().contact_touching[0] != out.touching) return out;  // one smooth branch
    tip[side] = gr.samples.back().effector[0];
  }
  out.err = 0;
  for (int e = 0; e < 3; ++e) {
    const double fd = (tip[0][e] - tip[1][e]) / (2 * h);
    out.err = std::max(out.err, std::abs(jac[std::size_t(e)] - fd));
    out.miss = std::max(out.miss, std::abs(st.w[std::size_t(3) * k + std::size_t(e)] / waa - fd));
    out.scale = std::max(out.scale, std::abs(fd));
  }
  return out;
}

}  // namespace

// The kinematic Jacobian with contact (kinematic_jacobian, result.json): with the tip pressing on
// the block, the touching node's gap stays closed as the cable moves, so the sensitivity is the
// Schur complement over its row, not W_ea W_aa^-1. Against central differences of the forward
// model (jacobian_against_differences; one node touching the block's flat underside, where W is
// exact): they agree to 1e-7 of the largest entry (measured 7e-11), and the contact-free formula
// misses them by more than the entries themselves (measured 3x).
TEST(Contact, KinematicJacobianHoldsTheTouchingNodes) {
  const JacobianCheck c = jacobian_against_differences(0);
  ASSERT_GT(c.touching, 0);
  EXPECT_LT(c.err, 1e-7 * c.scale) << "largest |J - FD| " << c.err << " of " << c.scale;
  EXPECT_GT(c.miss, c.scale) << "the contact-free formula misses by " << c.miss;
}

// With friction: mu 0.5 and 5 from rest, and mu 2 with the slip measured from an 11.9 mm answer
// (two goals). Two nodes slide along the block as the finger curls, each on one side of the friction
// polygon: its force there is mu lambda_n on the side's normal plus a free part along the side,
// whose slip holds (holding lambda_t / lambda_n fixed instead missed by 0.27 of 0.59). The
// Jacobian matches the differences of the forward model to 1e-7 (measured 1e-11, 4e-10 and
// 9e-11), with settled friction passes.
TEST(Contact, KinematicJacobianWithSlidingNodes) {
  for (const auto& [mu, from] : {std::pair{0.5, 0.0}, std::pair{2.0, 11.9}, std::pair{5.0, 0.0}}) {
    const JacobianCheck c = jacobian_against_differences(mu, from);
    ASSERT_GT(c.touching, 0) << "mu " << mu;
    EXPECT_EQ(c.unsettled, 0) << "mu " << mu;
    EXPECT_EQ(c.sliding, c.touching) << "mu " << mu;
    EXPECT_LT(c.err, 1e-7 * c.scale) << "mu " << mu << ": largest |J - FD| " << c.err << " of " << c.scale;
    EXPECT_GT(c.miss, c.scale) << "mu " << mu;
  }
}
