// What an inverse run says about its answer: reached goals judged on the effector error against
// goalTolerance, the active limits named from the QP's working set, QP outcomes, the
// least-norm multipliers whatever the path, modified Newton's answer equal to full Newton's,
// and the converged answer of a 4-cable Diamond checked against the KKT point of the thesis's QP
// (3.22-3.27) found independently by enumerating active sets.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/engine_fixtures.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

using test::TaskRun;
TaskRun run(const SceneDef& s) { return test::run_task(s); }

SceneDef finger_inverse() { return load_scene(test::source_path("scenes/finger/inverse-test.yaml")); }

// The Finger with a second cable: on the same route (dy = 0) or shifted in y.
SceneDef finger_two_cables(double dy) {
  SceneDef s = finger_inverse();
  ActuatorDef b = s.actuators[0];
  b.name = "cable2";
  for (auto& p : b.points) p[1] += dy;
  b.pull_point[1] += dy;
  s.actuators.push_back(b);
  return s;
}

}  // namespace

// The bias of the energy term on a reachable goal is nonzero: reached under the default
// tolerance (1e-4 of the body size), not reached under an absolute tolerance below the bias.
// A flag that did not look at the error would give the same answer both times.
TEST(GoalStatus, ReachedIsJudgedOnTheError) {
  SceneDef s = finger_inverse();
  s.epsilon = 1e-3;
  s.effectors[0].trajectory = {{-110, 12, 7.5}};
  const TaskRun a = run(s);
  ASSERT_TRUE(a.result.converged) << a.result.status;
  const ConstraintSample& g = a.result.samples.back();
  const double bias = std::abs(g.effector[0][1] - 12);
  EXPECT_GT(bias, 1e-7);
  EXPECT_DOUBLE_EQ(g.goal_error, bias);
  EXPECT_LT(bias, goal_tolerance(*a.model));
  EXPECT_TRUE(g.reached);
  EXPECT_TRUE(a.result.goals_reached);
  EXPECT_NE(a.result.status.find("goal reached within"), std::string::npos) << a.result.status;

  s.goal_tolerance = 0.5 * bias;
  s.goal_tolerance_relative = false;
  const TaskRun b = run(s);
  EXPECT_FALSE(b.result.samples.back().reached);
  EXPECT_FALSE(b.result.goals_reached);
  EXPECT_EQ(b.result.goals_missed, 1);
  EXPECT_NE(b.result.status.find("goal not reached"), std::string::npos) << b.result.status;
}

// The stroke limit and a slack cable are named in the status line and in the sample, from the
// QP's working set; a goal held back by a limit is not reached.
TEST(GoalStatus, ActiveLimitsAreNamed) {
  SceneDef s = finger_inverse();
  s.effectors[0].trajectory = {{-110, 60, 7.5}};
  const TaskRun far = run(s);
  const ConstraintSample& f = far.result.samples.back();
  ASSERT_EQ(f.limit.size(), 1u);
  EXPECT_EQ(f.limit[0], step::ActiveLimit::MaxDelta);
  EXPECT_NEAR(f.delta[0], 15.0, 1e-8);
  EXPECT_FALSE(f.reached);
  EXPECT_NE(far.result.status.find("cable at maxPositiveDisp 15"), std::string::npos) << far.result.status;

  s.effectors[0].trajectory = {{-110, -20, 7.5}};
  const TaskRun push = run(s);
  const ConstraintSample& p = push.result.samples.back();
  EXPECT_EQ(p.limit[0], step::ActiveLimit::MinForce);
  EXPECT_EQ(p.lambda[0], 0.0);
  EXPECT_FALSE(p.reached);
  EXPECT_NE(push.result.status.find("cable slack"), std::string::npos) << push.result.status;

  s.effectors[0].trajectory = {{-110, 12, 7.5}};
  const TaskRun free = run(s);
  EXPECT_EQ(free.result.samples.back().limit[0], step::ActiveLimit::None);
  EXPECT_TRUE(free.result.goals_reached) << free.result.status;
  EXPECT_EQ(free.result.status.find("slack"), std::string::npos) << free.result.status;
}

// Steps mode judges every step: on the soft Diamond (E 180 kPa, sagging under its weight) the
// real-time scheme's first step from rest lands 3.8 mm off the goal (one linearization of the
// whole sag and lift; tolerance 0.032 mm), the later steps settle within 0.005 mm; the run's flag is that of the
// last step of each goal.
TEST(GoalStatus, StepsModeJudgesEveryStep) {
  SceneDef s = load_scene(test::source_path("scenes/diamond/diamond.yaml"));
  s.mode = StaticMode::Steps;
  s.steps_per_goal = 15;
  const TaskRun r = run(s);
  ASSERT_EQ(r.result.samples.size(), 30u);
  int missed = 0;
  for (const ConstraintSample& g : r.result.samples) missed += !g.reached;
  for (int g = 0; g < 2; ++g)
    EXPECT_TRUE(r.result.samples[15 * g + 14].reached) << "goal " << g << " error " << r.result.samples[15 * g + 14].goal_error;
  EXPECT_FALSE(r.result.samples[0].reached) << r.result.samples[0].goal_error;
  EXPECT_GT(r.result.samples[0].goal_error, 10 * goal_tolerance(*r.model));
  EXPECT_GE(missed, 1);
  EXPECT_LT(missed, 30);
  EXPECT_EQ(r.result.goals_total, 2);
  EXPECT_TRUE(r.result.goals_reached) << r.result.status;
}

// Two cables on one route are interchangeable (identical H rows): with epsilon = 0 every split
// of the tension is a minimizer, and the least-norm one is the even split. Reached directly
// from rest, or after a farther goal where the first cable sat at its maxForce (an uneven
// start), the answer is the same even split: least norm of the multipliers themselves, not
// of their change.
TEST(GoalStatus, LeastNormMultipliersDoNotDependOnThePath) {
  SceneDef one = finger_inverse();
  one.effectors[0].trajectory = {{-110, 10, 7.5}, {-110, 15, 7.5}};
  const TaskRun single = run(one);
  const double t_near = single.result.samples[0].lambda[0], t_far = single.result.samples[1].lambda[0];
  ASSERT_GT(t_far, t_near);
  SceneDef two = finger_two_cables(0);
  two.actuators[0].max_force = 0.25 * (t_near + t_far);  // above t_near / 2, below t_far / 2
  two.effectors[0].trajectory = {{-110, 10, 7.5}};
  const TaskRun direct = run(two);
  two.effectors[0].trajectory = {{-110, 15, 7.5}, {-110, 10, 7.5}};
  const TaskRun via_far = run(two);
  ASSERT_TRUE(direct.result.converged && via_far.result.converged);
  EXPECT_EQ(via_far.result.samples[0].limit[0], step::ActiveLimit::MaxForce);
  for (const TaskRun* r : {&direct, &via_far}) {
    const ConstraintSample& s = r->result.samples.back();
    EXPECT_NEAR(s.lambda[0], 0.5 * t_near, 1e-6 * t_near);
    EXPECT_NEAR(s.lambda[1], 0.5 * t_near, 1e-6 * t_near);
  }
}

// Modified Newton (the sweep default) ends each inverse goal with a QP on the tangent at the
// converged x, so its answer equals full Newton's on a redundant robot with epsilon > 0, where
// the answer depends on W itself.
TEST(GoalStatus, ModifiedNewtonAnswersLikeFullNewton) {
  SceneDef s = finger_two_cables(-3);
  s.epsilon = 1e-3;
  s.effectors[0].trajectory = {{-110, 8, 7.5}, {-110, 11, 7.5}, {-110, 13, 7.5}, {-110, 14, 7.5}};
  s.solver.newton = NewtonKind::Full;
  const TaskRun full = run(s);
  s.solver.newton = NewtonKind::Modified;
  const TaskRun mod = run(s);
  ASSERT_TRUE(full.result.converged && mod.result.converged);
  for (std::size_t g = 0; g < full.result.samples.size(); ++g)
    for (int i = 0; i < 2; ++i) {
      const double ref = full.result.samples[g].lambda[i];
      EXPECT_NEAR(mod.result.samples[g].lambda[i], ref, 1e-7 * std::max(1.0, std::abs(ref))) << g << " " << i;
    }
}

namespace {

// The inverse QP at a converged answer (x_free = x): over the total multipliers mu,
//   min 1/2 |W_ea (mu - lambda) + (p - goal)|^2 + eps'/2 mu^T W_aa mu
//   s.t. minForce <= mu <= maxForce, minDelta <= delta + W_aa (mu - lambda) <= maxDelta,
// eps' = epsilon |Q|inf / |W_aa|inf (SOFA's scaling). Solved by enumerating, per actuator,
// {free, at a force bound, at a displacement bound}: the minimizer on each face's affine hull
// (a KKT linear system), kept when feasible; the least objective among them is the optimum
// (strictly convex).
Eigen::VectorXd enumerate_qp(const Eigen::MatrixXd& q, const Eigen::VectorXd& c, const Eigen::MatrixXd& waa,
                             const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const Eigen::VectorXd& rlo,
                             const Eigen::VectorXd& rhi) {
  const int n = int(c.size());
  double best = INFINITY;
  Eigen::VectorXd best_x;
  int combos = 1;
  for (int i = 0; i < n; ++i) combos *= 5;
  for (int code = 0; code < combos; ++code) {
    std::vector<int> kind(n);
    for (int i = 0, k = code; i < n; ++i, k /= 5) kind[i] = k % 5;  // 0 free, 1/2 bound lo/hi, 3/4 row lo/hi
    std::vector<Eigen::VectorXd> rows;
    std::vector<double> rhs;
    bool usable = true;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
      double v = 0;
      if (kind[i] == 1 || kind[i] == 2) {
        e(i) = 1;
        v = kind[i] == 1 ? lo(i) : hi(i);
      } else if (kind[i] == 3 || kind[i] == 4) {
        e = waa.row(i).transpose();
        v = kind[i] == 3 ? rlo(i) : rhi(i);
      } else {
        continue;
      }
      if (!std::isfinite(v)) usable = false;
      rows.push_back(e);
      rhs.push_back(v);
    }
    if (!usable) continue;
    const int k = int(rows.size());
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + k, n + k);
    Eigen::VectorXd b(n + k);
    kkt.topLeftCorner(n, n) = q;
    b.head(n) = -c;
    for (int j = 0; j < k; ++j) {
      kkt.block(0, n + j, n, 1) = rows[j];
      kkt.block(n + j, 0, 1, n) = rows[j].transpose();
      b(n + j) = rhs[j];
    }
    Eigen::FullPivLU<Eigen::MatrixXd> lu(kkt);
    if (lu.rank() < n + k) continue;
    const Eigen::VectorXd x = lu.solve(b).head(n);
    const Eigen::VectorXd r = waa * x;
    bool feasible = true;
    for (int i = 0; i < n; ++i)
      feasible &= x(i) >= lo(i) - 1e-9 * (1 + std::abs(x(i))) && x(i) <= hi(i) + 1e-9 * (1 + std::abs(x(i))) &&
                  r(i) >= rlo(i) - 1e-9 && r(i) <= rhi(i) + 1e-9;
    if (!feasible) continue;
    const double f = 0.5 * x.dot(q * x) + c.dot(x);
    if (f < best) best = f, best_x = x;
  }
  return best_x;
}

}  // namespace

// The README's main job, the Diamond's first goal: 4 cables, 3 controlled directions,
// epsilon 1e-3. The multipliers found equal the independent KKT point above (1e-6 of the
// largest tension).
TEST(GoalStatus, DiamondInverseMatchesAnIndependentKktPoint) {
  SceneDef s = load_scene(test::source_path("scenes/diamond/diamond.yaml"));
  s.effectors[0].trajectory = {{0, 0, 98}};
  const TaskRun r = run(s);
  ASSERT_TRUE(r.result.converged) << r.result.status;
  const ConstraintSample& g = r.result.samples.back();
  const int k = r.model->constraints.n_rows(), na = 4;
  Eigen::Map<const Eigen::MatrixXd> w(r.result.w.data(), k, k);
  const Eigen::MatrixXd wea = w.block(0, 3, 3, na), waa = w.block(3, 3, na, na);
  Eigen::VectorXd lambda(na), delta(na), off(3);
  for (int i = 0; i < na; ++i) lambda(i) = g.lambda[i], delta(i) = g.delta[i];
  for (int a = 0; a < 3; ++a) off(a) = g.effector[0][a] - g.goals[0][a];
  Eigen::MatrixXd q = wea.transpose() * wea;
  const double scale = q.cwiseAbs().rowwise().sum().maxCoeff() / waa.cwiseAbs().rowwise().sum().maxCoeff();
  const Eigen::VectorXd c = wea.transpose() * (off - wea * lambda);
  q += s.epsilon * scale * waa;
  Eigen::VectorXd lo(na), hi(na), rlo(na), rhi(na);
  for (int i = 0; i < na; ++i) {
    const ActuatorDef& d = s.actuators[i];
    lo(i) = d.min_force;
    hi(i) = d.max_force;
    // delta + W_aa (mu - lambda) in [min_delta, max_delta]  <=>  W_aa mu in [.. - delta + W_aa lambda]
    const double shift = (waa * lambda)(i) - delta(i);
    rlo(i) = d.min_delta + shift;
    rhi(i) = d.max_delta + shift;
  }
  const Eigen::VectorXd mu = enumerate_qp(q, c, waa, lo, hi, rlo, rhi);
  ASSERT_EQ(mu.size(), na);
  const double scale_l = lambda.cwiseAbs().maxCoeff();
  for (int i = 0; i < na; ++i) EXPECT_NEAR(lambda(i), mu(i), 1e-6 * scale_l) << s.actuators[i].name;
  int slack = 0;
  for (int i = 0; i < na; ++i) slack += mu(i) == 0;
  std::printf("Diamond first goal: lambda %.6g %.6g %.6g %.6g, KKT %.6g %.6g %.6g %.6g (%d at 0); %s\n", lambda(0),
              lambda(1), lambda(2), lambda(3), mu(0), mu(1), mu(2), mu(3), slack, r.result.status.c_str());
}
