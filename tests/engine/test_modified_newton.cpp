// Modified Newton in converged mode (solver.newton: modified): the factor of a goal's first
// iteration is kept while the iterations on it contract the residual. The reference is full
// Newton (a factorization per iteration) on the same goals: same equilibria within the
// convergence tolerances, fewer factorizations.
#include <gtest/gtest.h>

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

using test::Solved;

Solved solve(SceneDef s, bool modified) {
  s.solver.newton = modified ? NewtonKind::Modified : NewtonKind::Full;
  return test::solve_scene(s);
}

// The Finger of the workspace sweep (389 tets), forward, a cable stroke walked in small goals as
// a sweep chain walks it (each goal starts from the last equilibrium).
SceneDef finger_stroke() {
  SceneDef s = load_scene(test::source_path("scenes/finger/workspace.yaml"));
  s.sweep = {};
  for (int k = 1; k <= 20; ++k) s.actuators[0].trajectory.push_back(0.5 * k);
  return s;
}

}  // namespace

// Every goal converges in both; the tip agrees within 1e-6 mm (tolerances: residual 1e-8,
// effector change 1e-9 of the ~100 mm body), the cable tension within 1e-6 relative, and
// modified Newton factorizes at most a third as often (measured: 21 against 143).
TEST(ModifiedNewton, SameEquilibriaAsFullNewtonWithFewerFactorizations) {
  const SceneDef s = finger_stroke();
  const Solved full = solve(s, false), mod = solve(s, true);
  ASSERT_TRUE(full.result.converged) << full.result.status;
  ASSERT_TRUE(mod.result.converged) << mod.result.status;
  ASSERT_EQ(full.result.samples.size(), 20u);
  ASSERT_EQ(mod.result.samples.size(), 20u);
  for (std::size_t g = 0; g < 20; ++g) {
    const auto &a = full.result.samples[g], &b = mod.result.samples[g];
    EXPECT_TRUE(b.converged);
    EXPECT_LE(b.residual, 1e-8);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.effector[0][c], b.effector[0][c], 1e-6) << "goal " << g;
    EXPECT_NEAR(a.lambda[0], b.lambda[0], 1e-6 * std::abs(a.lambda[0])) << "goal " << g;
  }
  EXPECT_GT(std::abs(mod.result.samples.back().effector[0][1] - mod.result.samples.front().effector[0][1]), 1.0);
  EXPECT_LE(3 * mod.factorizations, full.factorizations);
  RecordProperty("factorizations_full", std::to_string(full.factorizations));
  RecordProperty("factorizations_modified", std::to_string(mod.factorizations));
}

// A goal far from the start (the whole stroke at once, from rest): the kept factor contracts
// poorly there, so modified Newton refactors and still converges to full Newton's answer.
TEST(ModifiedNewton, FarGoalRefactorsAndConverges) {
  SceneDef s = load_scene(test::source_path("scenes/finger/workspace.yaml"));
  s.sweep = {};
  s.actuators[0].value = 15;
  const Solved full = solve(s, false), mod = solve(s, true);
  ASSERT_TRUE(full.result.converged && mod.result.converged);
  EXPECT_GT(mod.factorizations, 1);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(full.result.samples[0].effector[0][c], mod.result.samples[0].effector[0][c], 1e-6);
}

// newton: modified is for converged, constrained tasks with the direct solver (else an error
// naming solver.newton); a sweep uses it unless told otherwise, a single run does not.
TEST(ModifiedNewton, SettingsAndDefaults) {
  const std::string dir = test::temp_dir("modified-newton").string();
  std::filesystem::copy_file(test::source_path("scenes/finger/finger.vtk"), dir + "/finger.vtk",
                             std::filesystem::copy_options::overwrite_existing);
  std::ifstream in(test::source_path("scenes/finger/workspace.yaml"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string base = ss.str();
  auto scene = [&](std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return test::write_text(dir + "/scene.yaml", text);
  };
  const std::string no_sweep = base.substr(0, base.find("\nsweep:") + 1);
  EXPECT_EQ(load_scene(scene(base, "solver: {", "solver: {")).solver.newton, NewtonKind::Modified);
  EXPECT_EQ(load_scene(scene(base, "solver: {", "solver: {newton: full, ")).solver.newton, NewtonKind::Full);
  EXPECT_EQ(load_scene(scene(no_sweep, "solver: {", "solver: {")).solver.newton, NewtonKind::Full);
  EXPECT_EQ(load_scene(scene(no_sweep, "solver: {", "solver: {newton: modified, ")).solver.newton, NewtonKind::Modified);
  EXPECT_EQ(load_scene(scene(base, "mode: converged", "mode: steps")).solver.newton, NewtonKind::Full);
  // modified Newton in steps mode, and a value that is no choice
  std::string steps = base;
  steps.replace(steps.find("solver: {"), 9, "solver: {newton: modified, ");
  steps.replace(steps.find("mode: converged"), 15, "mode: steps");
  for (const std::string& path : {test::write_text(dir + "/steps.yaml", steps),
                                  scene(base, "solver: {", "solver: {newton: sometimes, ")}) {
    try {
      load_scene(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("newton"), std::string::npos) << e.what();
    }
  }
}
