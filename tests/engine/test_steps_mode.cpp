// Steps mode (one linearization per step) with freeMotionActuation: previous on the pneumatic
// CBHA, against the converged mode of the same inverse scene as the reference.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/engine_fixtures.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

ConstrainedResult run(const SceneDef& s) { return test::solve_scene(s).result; }

}  // namespace

// With lambda_a = 0 in the free motion (the thesis's scheme) each step deflates and re-inflates
// the soft bays by one large linear step, and the CBHA trajectory diverges (relative residual
// ~1, with or without a per-step pressure limit). Keeping the previous step's pressures applied
// and limiting their change to 5 kPa a step (maxPressureVariation), each step solves for the
// change: after 25 steps per goal the last goal's pressures are those of the converged mode to
// 1 kPa (of a 0-100 kPa range; measured 0.1), the tip within 0.5 mm, the residual below 1e-4.
TEST(StepsMode, PreviousActuationTracksThePneumaticTrunk) {
  SceneDef s = load_scene(test::source_path("scenes/cbha/cbha.yaml"));
  const ConstrainedResult converged = run(s);
  ASSERT_TRUE(converged.converged) << converged.status;
  s.mode = StaticMode::Steps;
  s.steps_per_goal = 25;
  s.free_motion_keeps_actuation = true;
  for (auto& a : s.actuators) a.max_force_variation = 5;  // kPa per step
  const ConstrainedResult steps = run(s);
  ASSERT_TRUE(steps.completed) << steps.status;
  EXPECT_FALSE(steps.diverged);
  EXPECT_LT(steps.residual, 1e-4);
  const ConstraintSample& a = steps.samples.back();
  const ConstraintSample& b = converged.samples.back();
  ASSERT_EQ(a.lambda.size(), b.lambda.size());
  for (std::size_t i = 0; i < a.lambda.size(); ++i) EXPECT_NEAR(a.lambda[i], b.lambda[i], 1.0) << "chamber " << i;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.effector[0][k], b.effector[0][k], 0.5);
}

// Without the previous multipliers in the free motion (the thesis's lambda_a = 0) the trunk's
// steps never balance (relative residual ~1 at every step, measured): the run ends flagged
// diverged at the first goal's last step, with a reason, instead of "steps completed".
TEST(StepsMode, LostBalanceIsFlaggedDiverged) {
  SceneDef s = load_scene(test::source_path("scenes/cbha/cbha.yaml"));
  s.mode = StaticMode::Steps;
  s.steps_per_goal = 10;
  s.free_motion_keeps_actuation = false;
  const ConstrainedResult r = run(s);
  EXPECT_TRUE(r.completed);
  EXPECT_TRUE(r.diverged);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.status.rfind("diverged", 0), 0u) << r.status;
  EXPECT_EQ(r.diverged_goal, 9);
  EXPECT_NE(r.divergence.find("force balance was lost"), std::string::npos) << r.divergence;
}
