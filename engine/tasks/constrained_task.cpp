#include "engine/tasks/constrained_task.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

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

// The force balance at the current x with all multipliers (and the free-motion right-hand side).
Iterate evaluate(const Model& m, State& st, bool keep_unknown) {
  step::rotations(m, st);
  Iterate it;
  it.norms = step::internal_forces(m, st, true);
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
    Iterate it;
    for (int k = 0; k < n_steps; ++k) {
      set_goal(m, st, k / m.scene.steps_per_goal);
      // the evaluation that closed the previous step assembled this x already
      it = k == 0 ? evaluate(m, st, false) : refresh(m, st, false);
      for (int i = 0; i < c.n_actuators(); ++i) st.delta_prev[i] = st.delta[c.actuator_row(i)];
      st.lambda_prev = st.lambda;
      const step::QpOutcome q = linearized_step(m, st, true);
      r.qp_feasible &= q.solved;
      ++r.iterations;
      const Iterate after_step = evaluate(m, st, false);
      ConstraintSample s = sample(m, st, k, 1, after_step.relative, after_step.relative <= sol.tolerance, q);
      r.goals_reached &= m.scene.task != TaskKind::Inverse || goal_reached(m, s);
      r.samples.push_back(std::move(s));
      if (observer) observer(k + 1, n_steps, st);
    }
    it = refresh(m, st, false);
    r.norms = it.norms;
    r.residual = it.relative;
    r.converged = r.residual <= sol.tolerance;
    r.completed = true;
  } else {
    r.converged = r.completed = true;
    for (int g = 0; g < goals; ++g) {
      set_goal(m, st, g);
      bool done = false;
      step::QpOutcome q;
      double d_lambda = INFINITY, d_effector = INFINITY;
      int iters = 0;
      Iterate it;
      for (int k = 0; k <= sol.max_iterations; ++k) {
        it = evaluate(m, st, true);
        r.iteration_history.push_back({g, k, it.relative, d_lambda, d_effector});
        const double lambda_scale = std::max(norm(st.lambda), 1e-300);
        if (k > 0 && it.relative <= sol.tolerance && d_lambda <= m.scene.lambda_tolerance * lambda_scale &&
            d_effector <= m.scene.effector_tolerance * m.length_scale) {
          done = true;
          break;
        }
        if (k == sol.max_iterations) break;
        effector_positions(m, st, before);
        st.lambda_prev = st.lambda;
        q = linearized_step(m, st, false);
        effector_positions(m, st, after);
        double dl = 0;
        for (std::size_t i = 0; i < st.lambda.size(); ++i) dl += std::pow(st.lambda[i] - st.lambda_prev[i], 2);
        d_lambda = std::sqrt(dl);
        d_effector = max_change(before, after);
        ++iters;
        ++r.iterations;
      }
      r.qp_feasible &= q.solved;
      ConstraintSample s = sample(m, st, g, iters, it.relative, done, q);
      r.goals_reached &= m.scene.task != TaskKind::Inverse || goal_reached(m, s);
      r.samples.push_back(std::move(s));
      r.norms = it.norms;
      r.residual = it.relative;
      if (!done) {
        r.converged = r.completed = false;
        r.status = "did not converge in " + std::to_string(sol.max_iterations) + " iterations for goal " +
                   std::to_string(g) + " (relative residual " + std::to_string(it.relative) + ", lambda change " +
                   std::to_string(d_lambda) + ", effector change " + std::to_string(d_effector) + ")";
        break;
      }
    }
  }
  r.w = st.w;
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.scene.formulation == Formulation::Linear ? nullptr : st.rot.data());
  if (r.status.empty()) {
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
