#include "engine/tasks/constrained_task.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/constraints/constraints.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

namespace {

int n_goals(const ConstraintSet& c) {
  std::size_t n = 1;
  for (const auto& e : c.effectors) n = std::max(n, e.def.trajectory.size());
  for (const auto& a : c.actuators) n = std::max(n, a.def.trajectory.size());
  for (const auto& s : c.sensors) n = std::max(n, s.def.trajectory.size());
  return int(n);
}

// Goals and imposed values of goal g (a trajectory shorter than others holds its last entry).
void set_goal(const Model& m, State& st, int g) {
  const ConstraintSet& c = m.constraints;
  for (std::size_t e = 0; e < c.effectors.size(); ++e) {
    const auto& t = c.effectors[e].def.trajectory;
    st.goals[e] = t.empty() ? c.effectors[e].def.goal : t[std::min<std::size_t>(g, t.size() - 1)];
    if (e < st.goal_override.size() && !std::isnan(st.goal_override[e][0])) st.goals[e] = st.goal_override[e];
  }
  for (int i = 0; i < c.n_actuators(); ++i) {
    const auto& t = c.actuators[i].def.trajectory;
    st.imposed[i] = t.empty() ? c.actuators[i].def.value : t[std::min<std::size_t>(g, t.size() - 1)];
    if (!std::isnan(st.imposed_override[i])) st.imposed[i] = st.imposed_override[i];
  }
  for (std::size_t i = 0; i < c.sensors.size(); ++i) {
    const SensorDef& d = c.sensors[i].def;
    st.sensor_targets[i] = !d.trajectory.empty() ? d.trajectory[std::min<std::size_t>(g, d.trajectory.size() - 1)]
                           : d.target            ? *d.target
                                                 : NAN;
  }
}

struct Iterate {
  step::ResidualNorms norms;
  double relative = 0;
  bool qp_feasible = true;
};

// The force balance at the current x with all multipliers (and the free-motion right-hand side),
// with the tangent unless `tangent` is false.
Iterate evaluate(const Model& m, State& st, bool keep_unknown, bool tangent = true) {
  step::rotations(m, st);
  Iterate it;
  it.norms = step::internal_forces(m, st, tangent);
  const step::ConstraintForceNorms cn = step::add_known_constraint_forces(m, st, keep_unknown);
  it.norms.residual = cn.residual_all;
  it.norms.h_lambda = cn.h_lambda;
  it.relative = it.norms.relative();
  return it;
}

// As evaluate, reusing the forces and tangent already assembled at this x (a new goal).
Iterate refresh(const Model& m, State& st, bool keep_unknown) {
  Iterate it;
  it.norms = step::residual_from_forces(m, st);
  const step::ConstraintForceNorms cn = step::add_known_constraint_forces(m, st, keep_unknown);
  it.norms.residual = cn.residual_all;
  it.norms.h_lambda = cn.h_lambda;
  it.relative = it.norms.relative();
  return it;
}

// One linearized step from an evaluated x: factorize, free motion, constraints, compliance, QP, correction.
step::QpOutcome linearized_step(const Model& m, State& st, bool steps) {
  step::cable_curvature(m, st);
  step::factorize(m, st);
  step::free_motion(m, st);
  step::constraints(m, st);
  step::compliance(m, st);
  const step::QpOutcome q = step::qp(m, st, steps);
  step::correction(m, st);
  return q;
}

void effector_positions(const Model& m, const State& st, std::vector<std::array<double, 3>>& out) {
  out.resize(m.constraints.effectors.size());
  for (std::size_t e = 0; e < out.size(); ++e) out[e] = mapped_position(m, m.constraints.effectors[e].point, st.u.data());
}

double max_change(const std::vector<std::array<double, 3>>& a, const std::vector<std::array<double, 3>>& b) {
  double d = 0;
  for (std::size_t e = 0; e < a.size(); ++e)
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(a[e][k] - b[e][k]));
  return d;
}

double norm(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

// Reads the rows that the evaluation at the current x (which always precedes it) computed.
ConstraintSample sample(const Model& m, const State& st, int index, int iterations, double residual, bool converged,
                        const step::QpOutcome& q) {
  const bool feasible = q.solved;
  const ConstraintSet& c = m.constraints;
  ConstraintSample s;
  s.index = index;
  s.goals = st.goals;
  effector_positions(m, st, s.effector);
  s.lambda = st.lambda;
  for (int i = 0; i < c.n_actuators(); ++i) {
    s.delta.push_back(st.delta[c.actuator_row(i)]);
    s.measure.push_back(st.measure[c.actuator_row(i)]);
  }
  for (std::size_t i = 0; i < c.sensors.size(); ++i) s.sensor.push_back(st.measure[c.sensor_row(int(i))]);
  s.iterations = iterations;
  s.residual = residual;
  s.converged = converged;
  s.qp_feasible = feasible;
  s.limits_active = q.limits_active;
  return s;
}

// A goal counts as reached when every used coordinate is within 1e-6 of the body size, or when
// the only thing between it and the goal is the epsilon energy term (no limit active and more
// actuators than used coordinates). Unreached: a limit is active or the goal is overdetermined.
bool goal_reached(const Model& m, const ConstraintSample& s) {
  const double tol = 1e-6 * m.length_scale;
  bool within = true;
  int used = 0;
  for (std::size_t e = 0; e < s.goals.size(); ++e)
    for (int k = 0; k < 3; ++k)
      if (m.constraints.effectors[e].def.use[k]) {
        ++used;
        within &= std::abs(s.effector[e][k] - s.goals[e][k]) <= tol;
      }
  if (within) return true;
  int unknown = 0;
  for (int i = 0; i < m.constraints.n_actuators(); ++i) unknown += step::actuator_is_unknown(m, i);
  return !s.limits_active && m.scene.epsilon > 0 && unknown >= used;
}

// The targets of one goal moved from where the run stands (fraction 0: the forces applied, the
// cable deltas, effector positions and sensor lengths of the last good state) to the goal's own
// (fraction 1): the load increments of a cut-back goal.
struct GoalRamp {
  std::vector<std::array<double, 3>> goal_from, goal_to;
  std::vector<double> imposed_from, imposed_to, sensor_from, sensor_to;

  // st holds the goal's targets (set_goal) and the last good state, with `applied` its
  // force-controlled multipliers.
  void capture(const Model& m, State& st, const std::vector<double>& applied) {
    const ConstraintSet& c = m.constraints;
    goal_to = st.goals;
    imposed_to = st.imposed;
    sensor_to = st.sensor_targets;
    evaluate_constraints(m, st.u.data(), st.delta.data(), st.measure.data(), st.ht.data());
    effector_positions(m, st, goal_from);
    imposed_from = imposed_to;
    for (int i = 0; i < c.n_actuators(); ++i) {
      const ValueType v = c.actuators[i].def.value_type;
      if (v == ValueType::Force) imposed_from[i] = applied[i];
      if (v == ValueType::Displacement) imposed_from[i] = st.delta[c.actuator_row(i)];
    }
    sensor_from = sensor_to;
    for (std::size_t i = 0; i < c.sensors.size(); ++i)
      if (!std::isnan(sensor_to[i])) sensor_from[i] = st.measure[c.sensor_row(int(i))];
  }

  void apply(State& st, double t) const {
    auto lerp = [t](double a, double b) { return t >= 1 ? b : a + t * (b - a); };
    for (std::size_t e = 0; e < goal_to.size(); ++e)
      for (int k = 0; k < 3; ++k) st.goals[e][k] = lerp(goal_from[e][k], goal_to[e][k]);
    for (std::size_t i = 0; i < imposed_to.size(); ++i) st.imposed[i] = lerp(imposed_from[i], imposed_to[i]);
    for (std::size_t i = 0; i < sensor_to.size(); ++i) st.sensor_targets[i] = lerp(sensor_from[i], sensor_to[i]);
  }
};

// The smallest load increment tried before a goal is declared out of reach (fraction of the goal).
constexpr double kSmallestIncrement = 1.0 / 1024;

// Where the converged iterations of one goal (or one load increment of it) ended.
struct Attempt {
  bool ok = false;
  int iterations = 0;
  Iterate it;
  step::QpOutcome q;
  double d_lambda = INFINITY, d_effector = INFINITY;
  std::string failure;  ///< why not ok
};

// Converged mode: linearized steps at the current targets until the force residual, the change
// of lambda and the effector motion settle. A failed solve (SolveError: a non-finite state, a
// singular tangent) or no convergence within solver.maxIterations is returned as !ok.
Attempt converge(const Model& m, State& st, int g, ConstrainedResult& r, std::vector<std::array<double, 3>>& before,
                 std::vector<std::array<double, 3>>& after) {
  const SolverDef& sol = m.scene.solver;
  // modified Newton: a factor is kept while the iterations on it contract enough (across goals
  // too); the tangent is assembled only for the iterations that refactor
  const bool modified = sol.modified_newton;
  struct Release {  // whatever runs after this goal factorizes again
    State& st;
    ~Release() { st.hold_factor = false; }
  } release{st};
  // a new goal starts on the factor of the last one when its last iteration contracted enough
  st.hold_factor = modified && st.factor_valid && st.factor_contraction <= kModifiedNewtonContraction;
  double previous = INFINITY;
  Attempt a;
  try {
    for (int k = 0; k <= sol.max_iterations; ++k) {
      const bool with_tangent = !modified || (k == 0 && !st.hold_factor);
      a.it = evaluate(m, st, true, with_tangent);
      if (modified && k > 0) {
        st.factor_contraction = a.it.relative / std::max(previous, 1e-300);
        st.hold_factor = st.factor_contraction <= kModifiedNewtonContraction;
      }
      previous = a.it.relative;
      r.iteration_history.push_back({g, k, a.it.relative, a.d_lambda, a.d_effector});
      const double lambda_scale = std::max(norm(st.lambda), 1e-300);
      if (k > 0 && a.it.relative <= sol.tolerance && a.d_lambda <= m.scene.lambda_tolerance * lambda_scale &&
          a.d_effector <= m.scene.effector_tolerance * m.length_scale) {
        a.ok = true;
        return a;
      }
      if (k == sol.max_iterations) break;
      effector_positions(m, st, before);
      st.lambda_prev = st.lambda;
      if (!st.hold_factor && !with_tangent) step::tangent(m, st);  // to refactor, at the forces' x
      a.q = linearized_step(m, st, false);
      effector_positions(m, st, after);
      double dl = 0;
      for (std::size_t i = 0; i < st.lambda.size(); ++i) dl += std::pow(st.lambda[i] - st.lambda_prev[i], 2);
      a.d_lambda = std::sqrt(dl);
      a.d_effector = max_change(before, after);
      ++a.iterations;
      ++r.iterations;
    }
    char why[200];
    std::snprintf(why, sizeof why,
                  "did not converge in %d iterations (relative residual %.3g, lambda change %.3g, effector change "
                  "%.3g)", sol.max_iterations, a.it.relative, a.d_lambda, a.d_effector);
    a.failure = why;
  } catch (const SolveError& e) {
    a.failure = e.what();
  }
  st.factor_contraction = INFINITY;  // a failed attempt: whatever follows starts on a fresh factor
  return a;
}

// Steps mode has no convergence test: one linearization per step leaves residuals of order 1
// after a goal's first steps, which later steps of the goal reduce. A goal whose last step still
// has a residual of kLostBalance or more never found its balance (the trajectory oscillates or
// runs away): throws SolveError, so the run ends flagged.
constexpr double kLostBalance = 0.5;
void check_goal_held(const Iterate& it, int goal) {
  if (it.relative < kLostBalance) return;
  char why[200];
  std::snprintf(why, sizeof why,
                "the force balance was lost: relative residual %.3g at the last step of goal %d (try "
                "freeMotionActuation: previous, per-step variation limits or more stepsPerGoal)",
                it.relative, goal);
  throw SolveError(why);
}

// A copy of the state a failed attempt returns to.
struct GoodState {
  std::vector<double> u, lambda;
  void save(const State& st) {
    u = st.u;
    lambda = st.lambda;
  }
  void restore(State& st) const {
    st.u = u;
    st.lambda = lambda;
    st.qp_warm = false;
  }
};

}  // namespace

ConstrainedResult solve_constrained(const Model& m, State& st, const StepObserver& observer) {
  st.check_compatible(m);
  TENDRIL_CHECK(st.factor, "constrained tasks need the Cholesky factor");
  const ConstraintSet& c = m.constraints;
  const SolverDef& sol = m.scene.solver;
  ConstrainedResult r;
  st.residual_reference = 0;
  st.pcg_absolute_target = 0;
  st.qp_warm = false;
  step::apply_prescribed(m, st, 1.0);
  const int goals = n_goals(c);
  std::vector<std::array<double, 3>> before, after;

  if (m.scene.mode == StaticMode::Steps) {
    const int n_steps = goals * m.scene.steps_per_goal;
    // freeMotionActuation: zero (the thesis and SOFA: lambda_a = 0 in the free motion) or
    // previous (the last step's multipliers stay applied and the QP solves for their change)
    const bool keep = m.scene.free_motion_keeps_actuation;
    Iterate it;
    GoodState good;
    for (int k = 0; k < n_steps; ++k) {
      set_goal(m, st, k / m.scene.steps_per_goal);
      good.save(st);
      try {
        // the evaluation that closed the previous step assembled this x already
        it = k == 0 ? evaluate(m, st, keep) : refresh(m, st, keep);
        for (int i = 0; i < c.n_actuators(); ++i) st.delta_prev[i] = st.delta[c.actuator_row(i)];
        st.lambda_prev = st.lambda;
        const step::QpOutcome q = linearized_step(m, st, true);
        r.qp_feasible &= q.solved;
        ++r.iterations;
        const Iterate after_step = evaluate(m, st, keep);
        if ((k + 1) % m.scene.steps_per_goal == 0) check_goal_held(after_step, k / m.scene.steps_per_goal);
        ConstraintSample s = sample(m, st, k, 1, after_step.relative, after_step.relative <= sol.tolerance, q);
        r.goals_reached &= m.scene.task != TaskKind::Inverse || goal_reached(m, s);
        r.samples.push_back(std::move(s));
      } catch (const SolveError& e) {
        // the step diverged: stop at the last step that held (with the forces it applied), flagged
        good.restore(st);
        for (int i = 0; i < c.n_actuators(); ++i)
          if (c.actuators[i].def.value_type == ValueType::Force) st.imposed[i] = good.lambda[i];
        const Iterate held = evaluate(m, st, false);
        if (r.samples.empty()) r.samples.push_back(sample(m, st, k, 0, held.relative, false, {}));
        r.diverged = true;
        r.diverged_goal = k;
        r.load_fraction = double(k) / n_steps;
        r.divergence = e.what();
        break;
      }
      if (observer) observer(k + 1, n_steps, st);
    }
    it = refresh(m, st, false);
    r.norms = it.norms;
    r.residual = it.relative;
    r.converged = !r.diverged && r.residual <= sol.tolerance;
    r.completed = true;
  } else {
    r.converged = r.completed = true;
    GoodState good;
    GoalRamp ramp;
    for (int g = 0; g < goals; ++g) {
      set_goal(m, st, g);
      good.save(st);
      Attempt a = converge(m, st, g, r, before, after);
      int iters = a.iterations;
      if (!a.ok) {
        // Cut back: follow the goal in load increments from the last good state, halving the
        // increment after a failure and doubling it after a success, down to kSmallestIncrement.
        good.restore(st);
        ramp.capture(m, st, good.lambda);
        double reached = 0, inc = 0.5;
        while (reached < 1) {
          ramp.apply(st, reached + inc);
          a = converge(m, st, g, r, before, after);
          iters += a.iterations;
          ++r.load_increments;
          if (a.ok) {
            reached += inc;
            good.save(st);
            inc = std::min(2 * inc, 1 - reached);
            continue;
          }
          good.restore(st);
          inc /= 2;
          if (inc < kSmallestIncrement) break;
        }
        if (reached < 1) {
          // out of reach: the last good state, at the targets it holds, is the answer
          ramp.apply(st, reached);
          a.it = evaluate(m, st, true);
          r.diverged = true;
          r.diverged_goal = g;
          r.load_fraction = reached;
          r.divergence = a.failure;
        }
      }
      r.qp_feasible &= a.q.solved;
      ConstraintSample s = sample(m, st, g, iters, a.it.relative, a.ok, a.q);
      if (r.diverged) {
        s.goals = ramp.goal_to;
        s.converged = a.it.relative <= sol.tolerance;
      }
      r.goals_reached &= m.scene.task != TaskKind::Inverse || goal_reached(m, s);
      r.samples.push_back(std::move(s));
      r.norms = a.it.norms;
      r.residual = a.it.relative;
      if (r.diverged) {
        r.converged = false;
        break;
      }
    }
  }
  r.w = st.w;
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.scene.formulation == Formulation::Linear ? nullptr : st.rot.data());
  if (r.diverged) {
    r.status = "diverged";
  } else if (r.status.empty()) {
    r.status = m.scene.mode == StaticMode::Steps ? "steps completed" : "converged";
    if (!r.qp_feasible) r.status += "; a QP was infeasible: least-violation answer";
    if (!r.goals_reached) r.status += "; goal not reached: closest point within the actuator limits";
  }
  return r;
}

std::vector<double> kinematic_jacobian(const Model& m, const State& st) {
  const ConstraintSet& c = m.constraints;
  const int k = c.n_rows(), ne = c.n_effector_rows(), na = c.n_actuators();
  Eigen::Map<const Eigen::MatrixXd> w(st.w.data(), k, k);
  const Eigen::MatrixXd wea = w.block(0, ne, ne, na), waa = w.block(ne, ne, na, na);
  const Eigen::MatrixXd j = waa.completeOrthogonalDecomposition().solve(wea.transpose()).transpose();
  return std::vector<double>(j.data(), j.data() + j.size());
}

}  // namespace tendril
