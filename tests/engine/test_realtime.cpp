// The real-time mode (solver.refactorDrift): steps mode that refactors the tangent only after
// the element rotations drifted, against the exact steps mode (refactor every step) as the
// reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/engine_fixtures.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

test::Solved run(SceneDef s, double drift, double pcg_tolerance = 0) {
  s.mode = StaticMode::Steps;
  s.solver.refactor_drift = drift;
  s.solver.refactor_pcg_tolerance = pcg_tolerance;
  return test::solve_scene(s);
}

// Largest effector distance between two trajectories, and the reference's travel from its
// first step.
std::pair<double, double> effector_error(const ConstrainedResult& a, const ConstrainedResult& ref) {
  double error = 0, travel = 0;
  for (std::size_t k = 0; k < std::min(a.samples.size(), ref.samples.size()); ++k)
    for (std::size_t e = 0; e < ref.samples[k].effector.size(); ++e) {
      double d = 0, t = 0;
      for (int c = 0; c < 3; ++c) {
        d += std::pow(a.samples[k].effector[e][c] - ref.samples[k].effector[e][c], 2);
        t += std::pow(ref.samples[k].effector[e][c] - ref.samples.front().effector[e][c], 2);
      }
      error = std::max(error, std::sqrt(d));
      travel = std::max(travel, std::sqrt(t));
    }
  return {error, travel};
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The tip's distance from the equilibrium under a run's final actuator forces (its last sample's
// multipliers imposed as force control), converged by full Newton.
double distance_to_equilibrium(SceneDef s, const ConstrainedResult& run) {
  const ConstraintSample& last = run.samples.back();
  s.task = TaskKind::Forward;
  s.mode = StaticMode::Converged;
  s.steps_per_goal = 1;
  for (std::size_t i = 0; i < s.actuators.size(); ++i) {
    s.actuators[i].value_type = ValueType::Force;
    s.actuators[i].value = last.lambda[i];
    s.actuators[i].trajectory.clear();
  }
  for (EffectorDef& e : s.effectors) e.trajectory.clear();
  const test::Solved eq = test::solve_scene(s);
  EXPECT_TRUE(eq.result.converged) << eq.result.status;
  double d = 0;
  for (int c = 0; c < 3; ++c) d += std::pow(eq.result.samples.back().effector[0][c] - last.effector[0][c], 2);
  return std::sqrt(d);
}

SceneDef diamond() {
  SceneDef s = load_scene(test::source_path("scenes/diamond/diamond.yaml"));
  s.steps_per_goal = 40;
  return s;
}

}  // namespace

// A drift bound below any rotation change refactors whenever anything moved: the trajectory is
// the exact mode's (to round-off), with the same number of steps.
TEST(RealTime, TinyDriftIsTheExactMode) {
  SceneDef s = load_scene(test::source_path("scenes/finger/inverse-test.yaml"));
  s.steps_per_goal = 20;
  const test::Solved exact = run(s, 0), rt = run(s, 1e-14);
  ASSERT_TRUE(exact.result.completed && rt.result.completed);
  ASSERT_EQ(exact.result.samples.size(), rt.result.samples.size());
  EXPECT_LT(effector_error(rt.result, exact.result).first, 1e-9);  // mm, on a ~100 mm finger
  EXPECT_EQ(exact.factorizations, int64_t(exact.result.samples.size()));
}

// Reference: the exact steps mode. On the Diamond trajectory (two goals, 40 steps each) a
// 0.05 rad drift bound refactors in under a quarter of the steps and the tip stays within 1e-3
// of its travel of the exact tip at every step (measured: 3e-4 at 0.1 rad, bench_inverse_step),
// also when the stale free motion is refined by PCG (the correction still uses the stale factor).
TEST(RealTime, StaleFactorTracksTheExactMode) {
  const SceneDef s = diamond();
  const test::Solved exact = run(s, 0), rt = run(s, 0.05), refined = run(s, 0.05, 1e-8);
  ASSERT_TRUE(exact.result.completed && rt.result.completed && refined.result.completed);
  const int steps = int(exact.result.samples.size());
  ASSERT_EQ(steps, 80);
  EXPECT_LT(rt.factorizations, steps / 4);
  const auto [error, travel] = effector_error(rt.result, exact.result);
  EXPECT_GT(travel, 1.0);  // mm: the tip does move
  EXPECT_LT(error, 1e-3 * travel);
  EXPECT_LT(effector_error(refined.result, exact.result).first, 1e-3 * travel);
  RecordProperty("error_of_travel", std::to_string(error / travel));
  RecordProperty("refactorizations", std::to_string(rt.factorizations));
  RecordProperty("residual_stale", std::to_string(rt.result.residual));
}

// Where a held goal settles. Reference: the equilibrium under the run's own final cable
// tensions, converged by full Newton (task forward, force control). With
// freeMotionActuation: previous the free motion carries the tensions, the rows are built at an
// x_free that tends to x, and both the exact and the stale-factor steps settle on that
// equilibrium (measured 6e-11 mm, relative residual 1e-13; the tensions are the converged
// mode's to 6 digits). With the default zero (SOFA's scheme: lambda_a = 0 in the free motion,
// the rows at x_free) the rows are always built at the unactuated x_free, so the fixed point is
// not an equilibrium: measured 0.31 mm from it on this Diamond (5.7% of the travel), relative
// residual 1.8e-3 in both modes; the stale factor changes neither.
TEST(RealTime, HeldGoalSettlesOnTheEquilibriumWithPreviousActuation) {
  SceneDef s = diamond();
  s.free_motion_keeps_actuation = true;
  const test::Solved exact = run(s, 0), rt = run(s, 0.05);
  ASSERT_TRUE(exact.result.completed && rt.result.completed);
  const double travel = effector_error(exact.result, exact.result).second;
  for (const test::Solved* r : {&exact, &rt}) {
    EXPECT_LT(distance_to_equilibrium(s, r->result), 1e-8 * travel);
    EXPECT_LT(r->result.residual, 1e-10);
  }
  SceneDef zero = diamond();
  const test::Solved exact0 = run(zero, 0), rt0 = run(zero, 0.05);
  const double off_exact = distance_to_equilibrium(zero, exact0.result), off_rt = distance_to_equilibrium(zero, rt0.result);
  EXPECT_GT(off_exact, 0.01 * travel);  // the scheme's fixed point, not round-off
  EXPECT_NEAR(off_rt, off_exact, 0.01 * off_exact);
  EXPECT_NEAR(rt0.result.residual, exact0.result.residual, 0.01 * exact0.result.residual);
  RecordProperty("zero_actuation_offset_mm", std::to_string(off_exact));
}

// A PCG refinement capped below what it needs (one iteration to a 1e-14 residual) fails at
// every stale step that moves: each failure is counted and reported, and that step refactors and solves
// directly, so the trajectory is the exact mode's (1e-9 of the travel), where passing the
// unconverged refinement on would not be.
TEST(RealTime, FailedPcgRefinementIsReportedAndRefactors) {
  SceneDef s = diamond();
  s.solver.pcg_max_iterations = 1;
  const test::Solved exact = run(s, 0), rt = run(s, 0.05, 1e-14);
  ASSERT_TRUE(rt.result.completed) << rt.result.status;
  EXPECT_GT(rt.result.pcg_refinement_failures, 0);
  EXPECT_NE(rt.result.status.find("PCG refinement"), std::string::npos) << rt.result.status;
  const auto [error, travel] = effector_error(rt.result, exact.result);
  EXPECT_LT(error, 1e-9 * travel);
  // each failure refactored (measured: 19 failures, 23 factorizations; the other stale steps
  // sit at a settled goal, where the stale factor is exact and one PCG iteration converges)
  EXPECT_GE(rt.factorizations, rt.result.pcg_refinement_failures + 1);
}

// refactorDrift needs mode steps and the direct solver, and is an angle in [0, pi).
TEST(RealTime, BadDriftSettingsAreClearErrors) {
  const std::string base = read_text(test::source_path("scenes/diamond/diamond.yaml"));
  const std::string dir = test::temp_dir("realtime-bad").string();
  std::filesystem::copy_file(test::source_path("scenes/diamond/diamond.vtk"), dir + "/diamond.vtk",
                             std::filesystem::copy_options::overwrite_existing);
  auto scene_with = [&](const std::string& solver, const std::string& mode) {
    std::string text = base;
    const auto at = text.find("solver: {");
    text = text.substr(0, at) + "solver: " + solver + "\n" + text.substr(text.find('\n', at) + 1);
    const auto m = text.find("mode: converged");
    text.replace(m, std::string("mode: converged").size(), "mode: " + mode);
    return test::write_text(dir + "/scene.yaml", text);
  };
  EXPECT_THROW(
      {
        try {
          load_scene(scene_with("{linear: cholmod, refactorDrift: 0.05}", "converged"));
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("refactorDrift"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  EXPECT_THROW(load_scene(scene_with("{linear: cholmod, refactorDrift: -1}", "steps")), InputError);
  EXPECT_THROW(load_scene(scene_with("{linear: cholmod, refactorDrift: 4}", "steps")), InputError);
  EXPECT_NO_THROW(load_scene(scene_with("{linear: cholmod, refactorDrift: 0.05}", "steps")));
}
