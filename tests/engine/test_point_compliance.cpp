// point_compliance (the tip stiffness of design sweeps) against finite differences of full
// solves: a small force spread over the tip nodes, the change of their mean displacement.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/point_compliance.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

constexpr double kTipX = -95;  // mm: the Finger's nodes beyond this are the probed tip

// The Finger of the workspace sweep without gravity (at rest the tangent is the exact Jacobian),
// the cable displacement-controlled at 0 (held) or force-controlled at 0 (free).
SceneDef finger(bool cable_held) {
  SceneDef s = load_scene(test::source_path("scenes/finger/workspace.yaml"));
  s.sweep = {};
  s.gravity = {0, 0, 0};
  s.actuators[0].value_type = cable_held ? ValueType::Displacement : ValueType::Force;
  s.actuators[0].value = 0;
  return s;
}

std::vector<int32_t> tip_nodes(const Model& m) {
  std::vector<int32_t> n;
  for (int32_t i = 0; i < m.n_nodes; ++i)
    if (m.rest[3 * i] < kTipX) n.push_back(i);
  return n;
}

// Mean tip displacement along y under a total force f_y spread over the tip nodes.
double tip_y(SceneDef s, double f_y) {
  LoadDef l;
  l.select.kind = Selector::Kind::Box;
  l.select.box = {-1e3, -1e3, -1e3, kTipX, 1e3, 1e3};
  l.force = {0, f_y, 0};
  s.loads.push_back(l);
  auto m = build_model(s);
  State st = m->make_state();
  const ConstrainedResult r = solve_constrained(*m, st, s.task_spec());
  EXPECT_TRUE(r.converged) << r.status << ": " << r.divergence;
  const std::vector<int32_t> nodes = tip_nodes(*m);
  double y = 0;
  for (int32_t n : nodes) y += st.u[3 * n + 1];
  return y / double(nodes.size());
}

}  // namespace

// C_yy at rest against (u(2f) - u(f)) / f with f = -0.1 N (downwards: the top cable is
// stretched, so a held cable pulls back; an unloaded solve has no scale for its residual), to
// 1e-4 relative; holding the cable makes the tip stiffer; C is
// symmetric positive definite.
TEST(PointCompliance, MatchesFiniteDifferencesWithTheCableHeldOrFree) {
  double c_yy[2];
  for (int held = 0; held < 2; ++held) {
    const SceneDef s = finger(held == 1);
    auto m = build_model(s);
    State st = m->make_state();
    const std::vector<int32_t> nodes = tip_nodes(*m);
    ASSERT_GT(nodes.size(), 3u);
    const std::array<double, 9> c = point_compliance(*m, st, s.task_spec(), nodes);
    c_yy[held] = c[4];
    const double f = -0.1;
    const double fd = (tip_y(s, 2 * f) - tip_y(s, f)) / f;
    EXPECT_NEAR(c[4], fd, 1e-4 * std::abs(fd)) << (held ? "cable held" : "cable free");
    for (int i = 0; i < 3; ++i) {
      EXPECT_GT(c[4 * i], 0);
      for (int j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(c[3 * i + j], c[3 * j + i]);
    }
    RecordProperty(held ? "c_yy_held" : "c_yy_free", std::to_string(c[4]));
  }
  EXPECT_LT(c_yy[1], 0.9 * c_yy[0]);
}

// No probed nodes: zero compliance, nothing solved.
TEST(PointCompliance, EmptyGroupIsZero) {
  auto m = build_model(finger(true));
  State st = m->make_state();
  for (double v : point_compliance(*m, st, TaskSpec{TaskKind::Forward}, {})) EXPECT_EQ(v, 0);
}
