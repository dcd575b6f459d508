#include "engine/tasks/dynamic_task.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/constraints/constraints.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/constrained_steps.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

using namespace constrained_steps;

namespace {

// The stiffness damping rayleighStiffness K as a scale of the assembled tangent: the semi-implicit
// step on the elastic tangent (SOFA's: the tangent is the positive semi-definite R K0 R^T that
// SOFA damps with). Otherwise D is assembled from the elastic tangent on its own: the consistent
// tangent may be indefinite, and damping with it pumps energy in (measured: the Trunk with L0 at
// 20 mm never settled, its kinetic energy stuck near 2e-3 for 25 s).
bool scaled_damping(const Model& m, const DynamicOptions& d) {
  return d.scheme == DynamicScheme::SemiImplicit && !m.tangent.consistent;
}

// The Inertia coefficients of the scene's scheme for a step of length h (State::Inertia).
void set_coefficients(const Model& m, const DynamicOptions& d, State& st, double h) {
  State::Inertia& in = st.inertia;
  in.stiffness_scale = 1;
  if (d.first_order) {
    in.mass_coef = 1 / h;
    in.inertia_coef = 0;
  } else {
    in.mass_coef = (1 + h * d.rayleigh_mass) / (h * h);
    in.inertia_coef = 1 / h;
    if (scaled_damping(m, d)) in.stiffness_scale = 1 + d.rayleigh_stiffness / h;
  }
}

// Backward Euler's stiffness damping D = rayleighStiffness / h K_el(x_t) for a step of length h
// from the current x (State::Inertia::damping; left empty without it).
void assemble_damping(const Model& m, const DynamicOptions& d, State& st, double h) {
  State::Inertia& in = st.inertia;
  if (d.first_order || scaled_damping(m, d) || d.rayleigh_stiffness == 0) {
    in.damping.clear();
    return;
  }
  in.damping.resize(m.pattern.nnz());
  kernels::TangentSpec spec = m.tangent;
  spec.consistent = false;
  spec.project = true;
  kernels::assemble_forces_tangent(m.elements(), m.coloring, kernels::ScatterMap{m.scatter.data()}, st.u.data(),
                                   m.options.linear() ? nullptr : st.rot.data(), m.n_nodes,
                                   nullptr, in.damping.data(), int64_t(in.damping.size()), spec);
  const double c = d.rayleigh_stiffness / h;
  for (double& v : in.damping) v *= c;
}

void set_inertia(const Model& m, const DynamicOptions& d, State& st) {
  set_coefficients(m, d, st, d.dt);
  State::Inertia& in = st.inertia;
  const std::size_t n = std::size_t(3) * m.n_nodes;
  in.u_start.assign(n, 0.0);
  in.v_start.assign(n, 0.0);
  in.damping.clear();
  in.scratch_a.assign(m.n_free, 0.0);
  in.scratch_b.assign(m.n_free, 0.0);
}

// A step of length h starts at the current x (where the last evaluation was made) with velocity v.
void begin_step(const Model& m, const DynamicOptions& d, State& st, const std::vector<double>& v, double h) {
  State::Inertia& in = st.inertia;
  in.u_start = st.u;
  in.v_start = v;
  assemble_damping(m, d, st, h);
}

// v = (u - u_start) / h at the end of a step of length h.
void end_step(const State& st, double h, std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = (st.u[i] - st.inertia.u_start[i]) / h;
}

// The largest node motion from u0 to the current u.
double largest_motion(const Model& m, const State& st, const std::vector<double>& u0) {
  double motion = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n) {
    double s = 0;
    for (int a = 0; a < 3; ++a) s += std::pow(st.u[3 * n + a] - u0[3 * n + a], 2);
    motion = std::max(motion, std::sqrt(s));
  }
  return motion;
}

// A backward Euler step that does not converge is retried from its start in 2, 4, ... substeps,
// up to this many.
constexpr int kMostSubsteps = 64;

void add_energies(const Model& m, const State& st, const std::vector<double>& v, double time, ConstraintSample& s) {
  double kinetic = 0, load = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    for (int a = 0; a < 3; ++a) {
      kinetic += 0.5 * m.node_mass[n] * v[3 * n + a] * v[3 * n + a];
      load -= st.load_scale * m.f_ext[3 * n + a] * st.u[3 * n + a];
    }
  s.time = time;
  s.kinetic_energy = kinetic;
  s.load_potential = load;
  s.elastic_energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                             m.options.linear() ? nullptr : st.rot.data());
}

}  // namespace

DynamicResult solve_dynamic(const Model& m, State& st, const StepObserver& observer, const SampleObserver& on_sample,
                            std::vector<double>* velocity) {
  st.check_compatible(m);
  TENDRIL_CHECK(st.factor, "the dynamic task needs the Cholesky factor");
  const DynamicOptions& d = m.options.dynamic;
  if (!(d.dt > 0) || d.steps < 1 || !(m.total_mass > 0))
    throw InputError(m.options.source + ": dynamic: the dynamic task needs dynamic.dt > 0, dynamic.steps >= 1 and a "
                     "mass (material.massDensity or totalMass)");
  const ConstraintSet& c = m.constraints;
  const SolverOptions& sol = m.options.solver;
  DynamicResult r;
  // the free actuators are unknowns only in inverse dynamics (dynamic.inverse: each step's QP
  // tracks the effector goals, as SOFA's QPInverseProblemSolver in its implicit Euler loop); the
  // mode stays the default, since a dynamic scene has no mode key (its steps are dynamic.steps)
  TaskSpec spec{TaskKind::Dynamic, StaticMode::Converged};
  spec.dynamic_inverse = d.inverse;
  spec.time_step = true;  // the stages solve each time step's equation (State::inertia)
  r.spec = spec;
  st.residual_reference = 0;
  st.qp_warm = false;
  const int64_t pcg_failures_before = st.pcg_refinement_failures;
  step::apply_prescribed(m, st, 1.0);
  set_inertia(m, d, st);
  const bool keep = m.options.free_motion_keeps_actuation;
  const bool iterate = d.scheme == DynamicScheme::BackwardEuler;
  std::vector<double> v(std::size_t(3) * m.n_nodes, 0.0);
  if (velocity && velocity->size() == v.size()) v = *velocity;
  std::vector<std::array<double, 3>> before, after;
  GoodState good;
  r.completed = true;
  int n_goals = 1;  // trajectory entries: goal g holds for steps [g, g + 1) * stepsPerGoal, the last one after
  for (const EffectorModel& e : c.effectors) n_goals = std::max(n_goals, int(e.trajectory.size()));
  try {
    set_goal(m, st, 0);
    evaluate(m, st, spec, keep);  // F(x_0) for the first step
  } catch (const SolveError& e) {
    r.diverged = true;
    r.diverged_goal = 0;
    r.load_fraction = 0;
    r.divergence = e.what();
  }
  // the imposed values (cable displacements and forces, pressures, volume growths) before the
  // step: the substeps of a backward Euler step ramp them to the step's own
  std::vector<double> imposed_before(c.n_actuators(), 0.0);
  for (int i = 0; i < c.n_actuators() && !r.diverged; ++i)
    if (c.actuators[i].value_type == ValueType::Displacement) imposed_before[i] = st.delta[c.actuator_row(i)];
  for (int k = 0; k < d.steps && !r.diverged; ++k) {
    if (k > 0) imposed_before = st.imposed;
    set_goal(m, st, k / m.options.steps_per_goal);
    contact::anchor(m, st);  // friction: a step's slip is its own motion (SOFA: velocity times dt)
    const std::vector<double> imposed_step = st.imposed;
    good.save(st);
    const std::vector<double> v_good = v;
    try {
      step::QpOutcome q;
      int iterations = 0;
      if (iterate) {
        // the step in `parts` substeps of dt / parts, halved until each converges
        for (int parts = 1;; parts *= 2) {
          Attempt a;
          for (int p = 0; p < parts; ++p) {
            const double t = double(p + 1) / parts;
            for (int i = 0; i < c.n_actuators(); ++i)
              st.imposed[i] = p + 1 == parts ? imposed_step[i] : imposed_before[i] + t * (imposed_step[i] - imposed_before[i]);
            set_coefficients(m, d, st, d.dt / parts);
            begin_step(m, d, st, v, d.dt / parts);
            if (p > 0) contact::anchor(m, st);  // friction: each substep's slip is its own
            a = converge(m, st, spec, k, r, before, after);
            iterations += a.iterations;
            if (!a.ok) break;
            end_step(st, d.dt / parts, v);
          }
          if (a.ok) {
            q = a.q;
            r.substeps += parts - 1;
            break;
          }
          if (2 * parts > kMostSubsteps)
            throw SolveError("backward Euler step " + std::to_string(k + 1) + " did not converge even in " +
                             std::to_string(parts) + " substeps: " + a.failure);
          good.restore(st);
          v = v_good;
          evaluate(m, st, spec, keep);  // the forces at the step's start again
        }
      } else {
        begin_step(m, d, st, v, d.dt);
        refresh(m, st, spec, keep);
        for (int i = 0; i < c.n_actuators(); ++i) st.delta_prev[i] = st.delta[c.actuator_row(i)];
        st.lambda_prev = st.lambda;
        q = linearized_step(m, st, spec, true, step::RowsAt::Current);
        ++r.iterations;
        iterations = 1;
        end_step(st, d.dt, v);
      }
      r.last_motion = largest_motion(m, st, good.u) / m.length_scale;
      // the step's own equation at x_(t+h) (zero for backward Euler; the semi-implicit step's
      // linearization error otherwise), and the forces the next step starts from
      const Iterate at_end = evaluate(m, st, spec, keep);
      // converged: backward Euler, the step's equation holds to solver.tolerance (converge saw to
      // it); semi-implicit, whether the one linearization happened to satisfy it (a linear or
      // settled run)
      ConstraintSample s =
          sample(m, st, k, iterations, at_end.relative, iterate || at_end.relative <= sol.tolerance, q);
      judge_goal(m, spec, s);
      add_energies(m, st, v, (k + 1) * d.dt, s);
      // inverse dynamics: a goal is judged at its last step (the steps before it bring the body
      // there); every step's goal_error and reached stay in trajectory.csv
      if (!spec.inverse() || k + 1 == d.steps ||
          std::min((k + 1) / m.options.steps_per_goal, n_goals - 1) != std::min(k / m.options.steps_per_goal, n_goals - 1))
        account_goal(spec, s, r);
      r.samples.push_back(std::move(s));
      if (on_sample) on_sample(r.samples.back());
      r.steps_taken = k + 1;
      r.time = (k + 1) * d.dt;
    } catch (const SolveError& e) {
      good.restore(st);
      v = v_good;
      r.diverged = true;
      r.diverged_goal = k;
      r.divergence = e.what();
      break;
    }
    if (observer) observer(k + 1, d.steps, st);
    if (d.settle_tolerance > 0 && r.last_motion <= d.settle_tolerance) {
      r.settled = true;
      break;
    }
  }
  r.load_fraction = double(r.steps_taken) / d.steps;
  if (velocity) *velocity = v;
  // the static balance of the final state (no inertia)
  TaskSpec statics = spec;
  statics.time_step = false;
  const Iterate fin = evaluate(m, st, statics, false);
  r.norms = fin.norms;
  r.residual = fin.relative;
  r.converged = !r.diverged && r.residual <= sol.tolerance;
  r.pcg_refinement_failures = st.pcg_refinement_failures - pcg_failures_before;
  r.w = st.w;
  r.closed = closed_segments(m, st.u.data());
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.options.linear() ? nullptr : st.rot.data());
  char buf[256];
  if (r.diverged) {
    std::snprintf(buf, sizeof buf, "diverged at time step %d of %d (t = %.6g)", r.diverged_goal + 1, d.steps,
                  r.diverged_goal * d.dt);
  } else {
    std::snprintf(buf, sizeof buf, "%s %d time step%s to t = %.6g; %s (static relative residual %.3g)",
                  r.settled ? "settled after" : "steps completed:", r.steps_taken, r.steps_taken == 1 ? "" : "s",
                  r.time, r.converged ? "at equilibrium" : "not at a static equilibrium",
                  r.residual);
  }
  r.status = buf;
  if (r.substeps > 0) r.status += "; " + std::to_string(r.substeps) + " backward Euler substeps added where a step did not converge whole";
  r.status += describe_outcome(m, r);
  return r;
}

SettleOutcome settle(const Model& m, State& st, const TaskSpec& t, const DynamicOptions& d, int max_steps,
                     double motion_tolerance) {
  SettleOutcome out;
  set_inertia(m, d, st);
  TaskSpec steps = t;  // the task's rows and multipliers, each settle step's equation
  steps.time_step = true;
  std::vector<double> v(std::size_t(3) * m.n_nodes, 0.0);
  try {
    evaluate(m, st, steps, true);
    for (int k = 0; k < max_steps; ++k) {
      const std::vector<double> u0 = st.u;
      begin_step(m, d, st, v, d.dt);
      refresh(m, st, steps, true);
      linearized_step(m, st, steps, false, step::RowsAt::Current);
      end_step(st, d.dt, v);
      evaluate(m, st, steps, true);
      ++out.steps;
      out.last_motion = largest_motion(m, st, u0) / m.length_scale;
      if (out.last_motion <= motion_tolerance) {
        out.settled = true;
        break;
      }
    }
  } catch (const SolveError& e) {
    out.failure = e.what();
  }
  return out;
}

}  // namespace tendril
