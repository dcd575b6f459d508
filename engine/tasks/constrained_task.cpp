#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/constrained_steps.hpp"
#include "engine/tasks/dynamic_task.hpp"

#include <spdlog/spdlog.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/constraints/constraints.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

namespace constrained_steps {

int n_goals(const ConstraintSet& c) {
  std::size_t n = 1;
  for (const auto& e : c.effectors) n = std::max(n, e.trajectory.size());
  for (const auto& a : c.actuators) n = std::max(n, a.trajectory.size());
  for (const auto& s : c.sensors) n = std::max(n, s.trajectory.size());
  for (const auto& o : c.contact.obstacles) n = std::max(n, o.trajectory.size());
  return int(n);
}

// Goals and imposed values of goal g (a trajectory shorter than others holds its last entry).
void set_goal(const Model& m, State& st, int g) {
  const ConstraintSet& c = m.constraints;
  for (std::size_t e = 0; e < c.effectors.size(); ++e) {
    const auto& t = c.effectors[e].trajectory;
    st.goals[e] = t.empty() ? c.effectors[e].goal : t[std::min<std::size_t>(g, t.size() - 1)];
    if (e < st.goal_override.size() && !std::isnan(st.goal_override[e][0])) st.goals[e] = st.goal_override[e];
  }
  for (int i = 0; i < c.n_actuators(); ++i) {
    const auto& t = c.actuators[i].trajectory;
    st.imposed[i] = t.empty() ? c.actuators[i].value : t[std::min<std::size_t>(g, t.size() - 1)];
    if (!std::isnan(st.imposed_override[i])) st.imposed[i] = st.imposed_override[i];
  }
  for (std::size_t i = 0; i < c.sensors.size(); ++i) {
    const SensorModel& d = c.sensors[i];
    st.sensor_targets[i] = !d.trajectory.empty() ? d.trajectory[std::min<std::size_t>(g, d.trajectory.size() - 1)]
                           : d.target            ? *d.target
                                                 : NAN;
    if (i < st.sensor_override.size() && !std::isnan(st.sensor_override[i])) st.sensor_targets[i] = st.sensor_override[i];
  }
  contact::set_pose(m, st, g);
}


// The force balance at the current x with all multipliers (and the free-motion right-hand side),
// with the tangent unless `tangent` is false.
Iterate evaluate(const Model& m, State& st, const TaskSpec& t, bool keep_unknown, bool tangent) {
  step::rotations(m, st);
  Iterate it;
  it.norms = step::internal_forces(m, st, tangent, balance(t));
  const step::ConstraintForceNorms cn = step::add_known_constraint_forces(m, st, t, keep_unknown);
  it.norms.residual = cn.residual_all;
  it.norms.h_lambda = cn.h_lambda;
  it.relative = it.norms.relative();
  if (!std::isfinite(it.relative))
    throw SolveError("the constrained force balance is not finite (NaN or inf multipliers): the step diverged");
  return it;
}

// As evaluate, reusing the forces and tangent already assembled at this x (a new goal).
Iterate refresh(const Model& m, State& st, const TaskSpec& t, bool keep_unknown) {
  Iterate it;
  it.norms = step::residual_from_forces(m, st, balance(t));
  const step::ConstraintForceNorms cn = step::add_known_constraint_forces(m, st, t, keep_unknown);
  it.norms.residual = cn.residual_all;
  it.norms.h_lambda = cn.h_lambda;
  it.relative = it.norms.relative();
  return it;
}

// One linearized step from an evaluated x: factorize, free motion, constraints, compliance, QP, correction.
// How many times one linearized step is solved again for contacts its answer ran into.
constexpr int kContactPasses = 4;

step::QpOutcome linearized_step(const Model& m, State& st, const TaskSpec& t, bool step_limits, step::RowsAt rows,
                                step::FactorReuse reuse, step::Jacobian jac, double exact_tolerance) {
  step::factorize_tangent(m, st, balance(t), reuse);
  step::free_motion(m, st, balance(t));
  if (jac == step::Jacobian::Exact) {
    step::exact_jacobian(m, st);
    step::exact_free_motion(m, st, exact_tolerance);
  }
  step::constraints(m, st, rows);
  step::compliance(m, st);
  if (jac == step::Jacobian::Exact) step::exact_compliance(m, st, t, exact_tolerance);
  step::QpOutcome q = step::qp(m, st, t, step_limits, jac);
  if (!m.constraints.contact.any()) {
    step::correction(m, st, t, jac);
    return q;
  }
  // With contacts: the step's answer (free motion and constraint response) may carry nodes that
  // had no row into an obstacle, which the free motion alone did not show (the cable's pull comes
  // in the response). Then the pairs are chosen again with that answer in view and the same
  // linearization is solved again, a few times at most: one linearization per step (steps mode,
  // the semi-implicit dynamic step) must not let the body pass into an obstacle.
  auto& ct = st.contact;
  std::copy(st.u.begin(), st.u.end(), ct.u_before.begin());
  for (int pass = 0;; ++pass) {
    step::correction(m, st, t, jac);
    if (pass == kContactPasses) break;
    const contact::Gap unheld = contact::smallest_unheld_gap(m, st, st.u.data());
    if (!(unheld.gap < -m.constraints.contact.tolerance)) break;
    std::copy(st.u.begin(), st.u.end(), ct.predicted.begin());
    ct.use_predicted = true;
    std::copy(ct.u_before.begin(), ct.u_before.end(), st.u.begin());
    // the contact forces start again from those in the free motion (the assignment keeps a pair
    // by its force); the QP solves the actuators' from their base anyway
    std::copy_n(ct.lambda_base.begin(), m.constraints.n_contact_rows(ct.n_assigned), ct.lambda.begin());
    step::constraints(m, st, rows);
    ct.use_predicted = false;
    if (!ct.changed) {  // no new pair: the answer stands (solving again would repeat it)
      step::qp(m, st, t, step_limits, jac);
      step::correction(m, st, t, jac);
      break;
    }
    step::compliance(m, st);
    q = step::qp(m, st, t, step_limits, jac);
  }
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
  const bool feasible = !(q.ran && q.status == solvers::QpStatus::Infeasible);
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
  s.qp = q;
  s.qp_feasible = feasible;
  s.limits_active = q.limits_active;
  s.limit.resize(c.n_actuators());
  for (int i = 0; i < c.n_actuators(); ++i)
    s.limit[i] = q.ran ? step::ActiveLimit(st.active_limit[i]) : step::ActiveLimit::None;
  if (c.contact.any()) {
    const contact::Summary cs = contact::summarize(m, st, st.u.data());
    s.contact_force = cs.force;
    s.contact_touching = cs.touching;
    s.contact_tangential = cs.tangential;
    s.contact_sliding = cs.sliding;
    s.contact_body_force = cs.body_force;
    s.contact_body_touching = cs.body_touching;
    s.contact_gap = cs.smallest.gap;
    s.contact_gap_node = cs.smallest.node;
    s.friction_settled = st.contact.friction_settled;
    s.contact_overflow = cs.overflow;
    s.contact_penetrates = cs.smallest.gap < -c.contact.tolerance;
  }
  return s;
}

// An inverse goal is reached when every controlled direction of every effector is within the
// goal tolerance; whether a limit is active is reported beside it, never instead of it.
void judge_goal(const Model& m, const TaskSpec& t, ConstraintSample& s) {
  if (!t.inverse()) return;
  double err = 0;
  for (std::size_t e = 0; e < s.goals.size(); ++e)
    for (int k = 0; k < 3; ++k)
      if (m.constraints.effectors[e].use[k]) err = std::max(err, std::abs(s.effector[e][k] - s.goals[e][k]));
  s.goal_error = err;
  s.reached = err <= goal_tolerance(m);  // NaN: not reached
}

int qp_severity(const step::QpOutcome& q) {
  if (!q.ran) return 0;
  switch (q.status) {
    case solvers::QpStatus::Optimal: return 1;
    case solvers::QpStatus::NotLeastNorm: return 2;
    case solvers::QpStatus::Infeasible: return 3;
    case solvers::QpStatus::Unbounded: return 4;
    case solvers::QpStatus::MaxIterations: return 5;
  }
  return 5;
}

// The result-level flags from one goal's final sample.
void account_goal(const TaskSpec& t, const ConstraintSample& s, ConstrainedResult& r) {
  r.qp_feasible &= s.qp_feasible;
  if (qp_severity(s.qp) > qp_severity(r.worst_qp)) r.worst_qp = s.qp;
  if (!t.inverse()) return;
  ++r.goals_total;
  if (!s.reached) ++r.goals_missed;
  r.worst_goal_error = std::max(r.worst_goal_error, s.goal_error);
  r.goals_reached = r.goals_missed == 0;
}

const char* length_unit(const Model& m) { return m.options.units == Units::MmKgS ? "mm" : "m"; }

// "" without closed segments, else "; cable L0: points[13] and points[14] have met (...)".
std::string describe_closed_segments(const Model& m, const std::vector<ClosedSegment>& closed) {
  const char* unit = length_unit(m);
  std::string out;
  const ConstraintSet& c = m.constraints;
  for (const ClosedSegment& s : closed) {
    const int first = s.first_point;
    const std::string a = first < 0 ? std::string("the pull point") : "points[" + std::to_string(first) + "]";
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "; %s %s: %s and points[%d] have met (%.3g %s apart, %.3g %s at rest): the body between them has "
                  "closed; the model has no contact, and below %g%% of its rest length a segment's length is smoothed",
                  s.sensor ? "sensor" : "cable", (s.sensor ? c.sensors[s.index].name : c.actuators[s.index].name).c_str(),
                  a.c_str(), first + 1, s.length, unit, s.rest_length, unit, 100 * kSegmentSmoothing);
    out += buf;
  }
  return out;
}

// The status line after "converged" / "steps completed" / "diverged": goals, limits, QP.
std::string describe_outcome(const Model& m, const ConstrainedResult& r) {
  std::string out;
  char buf[256];
  if (r.spec.inverse() && r.goals_total > 0) {
    const char* unit = length_unit(m);
    if (r.goals_missed == 0 && r.goals_total == 1)
      std::snprintf(buf, sizeof buf, "; goal reached within %.2g %s", r.worst_goal_error, unit);
    else if (r.goals_missed == 0)
      std::snprintf(buf, sizeof buf, "; all %d goals reached within %.2g %s", r.goals_total, r.worst_goal_error, unit);
    else if (r.goals_total == 1)
      std::snprintf(buf, sizeof buf, "; goal not reached: %.3g %s away (tolerance %.2g %s), the closest point within "
                    "the actuator limits", r.worst_goal_error, unit, goal_tolerance(m), unit);
    else
      std::snprintf(buf, sizeof buf, "; %d of %d goals not reached (largest error %.3g %s, tolerance %.2g %s): the "
                    "closest points within the actuator limits", r.goals_missed, r.goals_total, r.worst_goal_error,
                    unit, goal_tolerance(m), unit);
    out += buf;
  }
  out += describe_closed_segments(m, r.closed);
  if (!r.samples.empty()) {
    const ConstraintSample& s = r.samples.back();
    std::string limits;
    for (std::size_t i = 0; i < s.limit.size(); ++i)
      if (s.limit[i] != step::ActiveLimit::None) limits += (limits.empty() ? "" : ", ") + describe_limit(m, int(i), s.limit[i]);
    if (!limits.empty()) out += "; " + limits;
    if (m.constraints.contact.any()) {
      const auto& obs = m.constraints.contact.obstacles;
      std::string touching;
      for (std::size_t o = 0; o < obs.size() && o < s.contact_touching.size(); ++o)
        if (s.contact_touching[o] > 0) {
          const auto& f = s.contact_force[o];
          std::snprintf(buf, sizeof buf, "%s%s (%d nodes, force %.4g", touching.empty() ? "" : ", ", obs[o].name.c_str(),
                        s.contact_touching[o], std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]));
          touching += buf;
          if (obs[o].friction > 0 && o < s.contact_sliding.size()) {  // and how many of them slide
            std::snprintf(buf, sizeof buf, ", %d sliding", s.contact_sliding[o]);
            touching += buf;
          }
          touching += ")";
        }
      if (!touching.empty()) out += "; in contact with " + touching;
      if (s.contact_penetrates) {
        std::snprintf(buf, sizeof buf,
                      "; a surface node (%d) lies %.3g inside an obstacle, beyond contact.tolerance (%d node-obstacle "
                      "pairs found no contact row: raise contact.maxContacts)",
                      s.contact_gap_node, -s.contact_gap, s.contact_overflow);
        out += buf;
      }
    }
  }
  if (r.worst_qp.ran) switch (r.worst_qp.status) {
      case solvers::QpStatus::Optimal: break;
      case solvers::QpStatus::NotLeastNorm:
        out += "; a QP's least-norm refinement hit its cap: the multipliers minimize the objective but may not be "
               "the least-norm ones";
        break;
      case solvers::QpStatus::Infeasible: out += "; a QP was infeasible: least-violation answer"; break;
      case solvers::QpStatus::Unbounded: out += "; a QP was unbounded: its last feasible iterate was used"; break;
      case solvers::QpStatus::MaxIterations: out += "; a QP hit its iteration limit: its last iterate was used"; break;
    }
  if (r.pcg_refinement_failures > 0)
    out += "; " + std::to_string(r.pcg_refinement_failures) +
           " stale-factor PCG refinement(s) did not converge: those steps refactored and solved directly";
  return out;
}

// The targets of one goal moved from where the run stands (fraction 0: the forces applied, the
// cable deltas, effector positions and sensor lengths of the last good state) to the goal's own
// (fraction 1): the load increments of a cut-back goal.
struct GoalRamp {
  std::vector<std::array<double, 3>> goal_from, goal_to;
  std::vector<double> imposed_from, imposed_to, sensor_from, sensor_to;
  std::vector<std::array<double, 3>> obstacle_from, obstacle_to;  ///< obstacle translations
  double load_from = 1;  ///< the load scale (gravity, payloads, prescribed motion) of the last good state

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
      const ValueType v = c.actuators[i].value_type;
      if (v == ValueType::Force) imposed_from[i] = applied[i];
      if (v == ValueType::Displacement) imposed_from[i] = st.delta[c.actuator_row(i)];
    }
    sensor_from = sensor_to;
    for (std::size_t i = 0; i < c.sensors.size(); ++i)
      if (!std::isnan(sensor_to[i])) sensor_from[i] = st.measure[c.sensor_row(int(i))];
    obstacle_from = st.contact.offset_solved;
    obstacle_to = st.contact.offset;
  }

  void apply(const Model& m, State& st, double t) const {
    auto lerp = [t](double a, double b) { return t >= 1 ? b : a + t * (b - a); };
    step::apply_prescribed(m, st, lerp(load_from, 1.0));
    for (std::size_t e = 0; e < goal_to.size(); ++e)
      for (int k = 0; k < 3; ++k) st.goals[e][k] = lerp(goal_from[e][k], goal_to[e][k]);
    for (std::size_t i = 0; i < imposed_to.size(); ++i) st.imposed[i] = lerp(imposed_from[i], imposed_to[i]);
    for (std::size_t i = 0; i < sensor_to.size(); ++i) st.sensor_targets[i] = lerp(sensor_from[i], sensor_to[i]);
    for (std::size_t o = 0; o < obstacle_to.size(); ++o)
      for (int k = 0; k < 3; ++k) st.contact.offset[o][k] = lerp(obstacle_from[o][k], obstacle_to[o][k]);
  }
};

// The smallest load increment tried before a goal is declared out of reach (fraction of the goal).
constexpr double kSmallestIncrement = 1.0 / 1024;


// Converged mode: linearized steps at the current targets until the force residual, the change
// of lambda and the effector motion settle. Full Newton steps: a failed attempt is cut back in load
// increments by the caller (measured: a line search on the force residual or on the potential makes
// both tangents slower here: the PneuNet at 50 kPa on the elastic tangent 51 -> 198 iterations, the
// Trunk under gravity on the consistent one 18 -> hundreds; a good step often raises both merits
// before they fall). A failed solve (SolveError: a non-finite state, a singular tangent) or no
// convergence within solver.maxIterations is returned as !ok.
// A cut-back increment whose residual wanders far from any solution is given up early, so that the
// next, smaller increment (or the fallback) starts after a few iterations rather than after
// solver.maxIterations: stalled when, over the last kStallWindow iterations, the relative residual
// stayed above kStallResidual and never fell below half the best Newton iterate before them (the
// start is not one). Slow linear convergence near a solution (small residuals) is never cut off.
// A goal's first attempt is judged only after kFirstAttemptPatience iterations: the bundled Trunk
// inverse (large, elastic) wanders near 1 for more than 30 iterations from rest and then
// converges (142 iterations in all); judged after 30, it cut back and diverged after 3,711. The
// Trunk forward under gravity at L0 20 mm takes 156 iterations (polar; 255 never given up) and
// 2,548 (large, elastic; 5,062 never given up).
constexpr int kStallWindow = 30;
constexpr int kFirstAttemptPatience = 100;  ///< a goal's first attempt is judged after this many
constexpr double kStallResidual = 1e-2;
bool stalled(std::vector<double>& history, double relative, int at_least) {
  history.push_back(relative);
  const std::size_t n = history.size();
  // the start (entry 0) is no Newton iterate: after a small increment it is small by construction
  if (n <= std::size_t(std::max(kStallWindow, at_least)) + 1) return false;
  const double recent = *std::min_element(history.end() - kStallWindow, history.end());
  const double older = *std::min_element(history.begin() + 1, history.end() - kStallWindow);
  return recent > kStallResidual && recent > 0.5 * older;
}

// Anderson acceleration of a linearly converging iteration (issue 9: SOFA's `large` frame has no
// exact symmetric tangent, and its quasi-Newton iteration on the Trunk contracts by about 0.98 a
// step). The iterate is x = (u over the free DOFs, lambda) and the step f = x_new - x of one
// linearized step; with the last m differences dX, dF, gamma = argmin |f - dF gamma| and the next
// iterate is x + f - (dX + dF) gamma (Walker and Ni's form, mixing 1). Only below a relative
// residual of kAndersonStart, where the iteration is in its linear regime. Safeguards: the
// history is dropped when the QP's active limits change, when the residual grows past ten times
// the best of this attempt, and an
// accelerated point farther than 1000 |f| from the plain step's, or moving a node by more than a
// tenth of the body, is not taken.
constexpr double kAndersonStart = 1e-2;  ///< relative residual below which the iterates are mixed
/// Modified Newton mixes only once a step on the kept factor contracted the residual by less than
/// this (measured on the Diamond's 200-sample LHS workspace: 13.6 -> 9.5 iterations a sample; mixing
/// every step from kAndersonStart took the Finger's grid chain, whose kept factor contracts by 0.05,
/// from 25 to 37 iterations)
constexpr double kAndersonSlow = 0.2;
// Plain loops and std::vector only: Eigen's dynamic decompositions instantiated here would be
// exported from the executable and interpose libgmsh's own (built with another alignment), which
// then frees its matrices with the wrong allocator (measured: gmsh's fullMatrix::luSolve crashed).
class Anderson {
 public:
  /// only_slow: mix only once a step contracted the residual by less than kAndersonSlow (modified
  /// Newton, whose kept factor often contracts fast on its own: mixing there only disturbs)
  Anderson(int depth, int32_t n_free, int na, bool only_slow)
      : depth_(depth), n_(std::size_t(n_free) + std::size_t(na)), only_slow_(only_slow) {}
  bool on() const { return depth_ > 0; }

  void gather(const Model& m, const State& st, std::vector<double>& x) const {
    x.resize(n_);
    for (int32_t i = 0; i < m.n_free; ++i) x[i] = st.u[m.free_dofs[i]];
    for (std::size_t a = 0; a < st.lambda.size(); ++a) x[std::size_t(m.n_free) + a] = st.lambda[a];
  }
  // Called after a plain step from x (the state before it) to the current state; may move the
  // current state to the accelerated point. `relative` is the residual at x.
  void step(const Model& m, State& st, const std::vector<double>& x, double relative) {
    // the goal's start is no iterate of it: a warm start has the last goal's (converged) force
    // residual, its new targets not yet seen in it, and counting it would switch mixing off
    // (nor is the first step's contraction one: it includes the targets' change)
    const double contraction = steps_ >= 2 && last_ > 0 ? relative / last_ : 0;
    if (steps_ > 0) best_ = std::min(best_, relative);
    ++steps_;
    last_ = relative;
    if (only_slow_ && !slow_) {
      slow_ = relative <= kAndersonStart && contraction > kAndersonSlow;
      if (!slow_) return clear();
    }
    // far from the solution (the first, wandering Newton steps) mixing only disturbs: measured on
    // the Trunk from rest, accelerating from the first step doubled the iterations
    if (relative > kAndersonStart || relative > 10 * best_) {
      clear();
      return;
    }
    // a QP whose active set changed maps x differently: the old differences no longer describe it
    if (st.active_limit != active_) {
      active_ = st.active_limit;
      clear();
    }
    // the buffers below are members, sized on first use: no allocation in later iterations
    gather(m, st, xn_);
    f_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) f_[i] = xn_[i] - x[i];
    if (has_prev_) {
      // the newest difference goes last; a full history drops its oldest (kept in order)
      if (k_ < depth_) {
        if (int(dx_.size()) <= k_) dx_.emplace_back(n_), df_.emplace_back(n_);
        ++k_;
      } else {
        std::rotate(dx_.begin(), dx_.begin() + 1, dx_.begin() + k_);
        std::rotate(df_.begin(), df_.begin() + 1, df_.begin() + k_);
      }
      std::vector<double>&dx = dx_[k_ - 1], &df = df_[k_ - 1];
      for (std::size_t i = 0; i < n_; ++i) dx[i] = x[i] - x_prev_[i], df[i] = f_[i] - f_prev_[i];
    }
    x_prev_ = x;
    f_prev_ = f_;
    has_prev_ = true;
    const int k = k_;
    if (k == 0) return;
    // gamma = argmin |f - dF gamma|: the normal equations (k <= 20), Cholesky with a relative ridge
    std::vector<double>&a = a_, &b = b_, &gamma = gamma_;
    a.assign(std::size_t(k) * k, 0.0);
    b.assign(k, 0.0);
    gamma.assign(k, 0.0);
    double trace = 0;
    for (int p = 0; p < k; ++p) {
      for (int q = 0; q <= p; ++q) {
        double d = 0;
        for (std::size_t i = 0; i < n_; ++i) d += df_[p][i] * df_[q][i];
        a[p * k + q] = a[q * k + p] = d;
      }
      double d = 0;
      for (std::size_t i = 0; i < n_; ++i) d += df_[p][i] * f_[i];
      b[p] = d;
      trace += a[p * k + p];
    }
    if (!(trace > 0)) return clear();
    for (int p = 0; p < k; ++p) a[p * k + p] += 1e-12 * trace;
    for (int p = 0; p < k; ++p) {  // in place: lower factor L with L L^T = A
      for (int q = 0; q < p; ++q) a[p * k + p] -= a[p * k + q] * a[p * k + q];
      if (!(a[p * k + p] > 0)) return clear();
      a[p * k + p] = std::sqrt(a[p * k + p]);
      for (int r = p + 1; r < k; ++r) {
        for (int q = 0; q < p; ++q) a[r * k + p] -= a[r * k + q] * a[p * k + q];
        a[r * k + p] /= a[p * k + p];
      }
    }
    for (int p = 0; p < k; ++p) {  // L y = b, then L^T gamma = y
      double v = b[p];
      for (int q = 0; q < p; ++q) v -= a[p * k + q] * gamma[q];
      gamma[p] = v / a[p * k + p];
    }
    for (int p = k - 1; p >= 0; --p) {
      double v = gamma[p];
      for (int q = p + 1; q < k; ++q) v -= a[q * k + p] * gamma[q];
      gamma[p] = v / a[p * k + p];
    }
    // xa = xn - (dX + dF) gamma; a rate near 1 puts the fixed point about |f| / (1 - rate) away:
    // the Trunk's accelerated point lies 47 |f| beyond the plain step's, so the bound is loose; no
    // node may jump more than a tenth of the body
    xa_ = xn_;
    double shift2 = 0, f2 = 0, jump = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      double d = 0;
      for (int p = 0; p < k; ++p) d += (dx_[p][i] + df_[p][i]) * gamma[p];
      xa_[i] -= d;
      shift2 += d * d;
      f2 += f_[i] * f_[i];
      if (i < std::size_t(m.n_free)) jump = std::max(jump, std::abs(d));
    }
    if (!std::isfinite(shift2) || shift2 > 1e6 * f2 || jump > 0.1 * m.length_scale) return clear();
    for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] = xa_[i];
    for (std::size_t a2 = 0; a2 < st.lambda.size(); ++a2) st.lambda[a2] = xa_[std::size_t(m.n_free) + a2];
  }

 private:
  void clear() {
    k_ = 0;  // the difference buffers keep their storage
    has_prev_ = false;
  }
  int depth_;
  std::size_t n_;
  std::vector<std::vector<double>> dx_, df_;  ///< the first k_ are the history, oldest first
  int k_ = 0;
  std::vector<double> x_prev_, f_prev_, xn_, f_, xa_, a_, b_, gamma_;
  std::vector<int8_t> active_;  ///< the QP's active limits at the last step
  bool has_prev_ = false;
  int steps_ = 0;        ///< calls so far
  bool only_slow_ = false;
  bool slow_ = false;    ///< a slow step was seen (only_slow_)
  double last_ = 0;      ///< the residual at the last step's start
  double best_ = INFINITY;
};

// The squared change of the contact forces over a step, pair by pair: the pairs before it are in
// State::Contact::old_* (n_before of them), the slots may have been reassigned since. A pair that
// appears or goes counts with its whole force.
double contact_force_change(const State& st, int n_before, int rps) {
  const auto& ct = st.contact;
  double d = 0;
  auto sq = [&](const double* a, const double* b) {
    double v = 0;
    for (int k = 0; k < rps; ++k) v += (a[k] - (b ? b[k] : 0.0)) * (a[k] - (b ? b[k] : 0.0));
    return v;
  };
  for (int j = 0; j < ct.n_assigned; ++j) {
    const double* before = nullptr;
    for (int i = 0; i < n_before; ++i)
      if (ct.prev_node[i] == ct.node[j] && ct.prev_obstacle[i] == ct.obstacle[j]) before = &ct.prev_lambda[std::size_t(rps) * i];
    d += sq(&ct.lambda[std::size_t(rps) * j], before);
  }
  for (int i = 0; i < n_before; ++i) {
    bool kept = false;
    for (int j = 0; j < ct.n_assigned && !kept; ++j) kept = ct.prev_node[i] == ct.node[j] && ct.prev_obstacle[i] == ct.obstacle[j];
    if (!kept) d += sq(&ct.prev_lambda[std::size_t(rps) * i], nullptr);
  }
  return d;
}

constexpr double kTrustResidual = 0.1;

Attempt converge(const Model& m, State& st, const TaskSpec& t, int g, ConstrainedResult& r,
                 std::vector<std::array<double, 3>>& before, std::vector<std::array<double, 3>>& after,
                 bool give_up_early) {
  const SolverOptions& sol = m.options.solver;
  // modified Newton: a factor is kept while the iterations on it contract enough (across goals
  // too); the tangent is assembled only for the iterations that refactor
  const bool modified = (sol.newton == NewtonKind::Modified);
  // a new goal starts on the factor of the last one when its last iteration contracted enough
  bool hold = modified && st.factor_valid && st.factor_contraction <= kModifiedNewtonContraction;
  double previous = INFINITY, before_previous = INFINITY, floor = 0;
  bool floor_measured = false;
  Attempt a;
  // The answer of an inverse (or forward-kinematics) goal depends on W beyond the fixed point
  // (the energy term, redundant actuators): under modified Newton its last QP must run on a
  // factor of the tangent at the converged x, so a goal that converged on a kept factor takes
  // one more iteration on a fresh one and is checked again.
  const bool answer_needs_fresh_w = t.solves_for_free_actuators();
  bool last_step_fresh = false;
  // With no effector and no unknown multiplier the lambda and effector tests hold trivially:
  // the increment test of the static task stands in for them (||du|| relative to ||u||).
  bool any_unknown = false;
  for (int i = 0; i < m.constraints.n_actuators(); ++i) any_unknown |= step::actuator_is_unknown(m, i, t);
  const bool contacts = m.constraints.contact.any();
  const bool test_increment = m.constraints.effectors.empty() && !any_unknown;
  double d_u = INFINITY;
  std::vector<double> history;
  // Anderson acceleration where the tangent is inexact; under modified Newton only once a step on
  // the kept factor contracts slowly (kAndersonSlow)
  // (hyperelastic elements have their exact tangent whatever `method` says: no mixing there)
  // full Newton on method large with solver.exactJacobian inverts the exact Jacobian once the
  // relative residual is below step::kExactStart; above it, the quasi-Newton steps on the polar
  // Hessian (measured: exact steps from rest send the Trunk under gravity wandering near 1)
  const bool exact = m.exact_jacobian && !modified && t.task != TaskKind::Dynamic;
  const bool inexact = !m.has_hyperelastic() && !exact &&
                       ((m.options.formulation == Formulation::Corotational && m.options.method == kernels::RotationMethod::Large) ||
                        !m.tangent.consistent);
  // (not with contacts: their rows change hands between iterations)
  Anderson anderson(inexact && t.task != TaskKind::Dynamic && !contacts ? sol.anderson : 0, m.n_free,
                    m.constraints.n_actuators(), modified);
  std::vector<double> x_before;
  int n_contacts_before = 0;
  // Trust region on the multipliers the goal solves for (valueType free): a step after which the
  // relative residual is above kTrustResidual and above the one before it bounds how far the next
  // QPs may move each of them by one radius, half the largest change that step made to any of them
  // (one radius per actuator measured slower: the Trunk inverse diverged); a step that halves the
  // residual to the lowest of the attempt doubles it (only the lowest: in a period-2 cycle every
  // other step halves the residual). Unbounded until a step fails so: iterations that converge are
  // untouched. A goal is not accepted while a multiplier sits at its bound (QpOutcome::trust_bound):
  // the bound is lifted and the iteration goes on, so an answer is a fixed point of the plain
  // iteration.
  struct TrustReset {  // no other solve sees this attempt's trust region
    std::vector<double>& v;
    ~TrustReset() { std::fill(v.begin(), v.end(), INFINITY); }
  } trust_reset{st.lambda_trust};
  // Inverse and forward-kinematics goals only, and not their displacement-controlled actuators
  // (equality rows the bound could make infeasible): under displacement control (the Trunk under
  // gravity with L0 pulled) Newton's residual often rises before it falls, and the trust region
  // measured slower there (polar, L0 at 20 mm: 156 iterations -> 3,562).
  const bool trust_region = sol.trust_region && t.solves_for_free_actuators();
  auto trusted = [&](int i) {
    return step::actuator_is_unknown(m, i, t) && m.constraints.actuators[i].value_type == ValueType::Free;
  };
  double trust_radius = INFINITY, trust_previous = INFINITY, trust_best = INFINITY;
  try {
    for (int k = 0; k <= sol.max_iterations; ++k) {
      const bool with_tangent = !modified || (k == 0 && !hold);
      a.it = evaluate(m, st, t, true, with_tangent);
      if (trust_region && k > 0) {
        if (a.it.relative > kTrustResidual && a.it.relative > trust_previous) {
          double moved = 0;
          for (int i = 0; i < m.constraints.n_actuators(); ++i)
            if (trusted(i)) moved = std::max(moved, std::abs(st.lambda[i] - st.lambda_prev[i]));
          if (moved > 0) trust_radius = 0.5 * std::min(trust_radius, moved);
        } else if (a.it.relative < 0.5 * trust_previous && a.it.relative < trust_best) {
          trust_radius *= 2;
        }
        trust_best = std::min(trust_best, a.it.relative);
        for (int i = 0; i < m.constraints.n_actuators(); ++i)
          if (trusted(i)) st.lambda_trust[i] = trust_radius;
      }
      trust_previous = a.it.relative;
      if (modified && k > 0) {
        st.factor_contraction = a.it.relative / std::max(previous, 1e-300);
        hold = st.factor_contraction <= kModifiedNewtonContraction;
      }
      previous = a.it.relative;
      r.iteration_history.push_back({g, k, a.it.relative, a.d_lambda, a.d_effector});
      if (stalled(history, a.it.relative, give_up_early ? kStallWindow : kFirstAttemptPatience)) {
        char why[200];
        std::snprintf(why, sizeof why,
                      "the iterations stalled far from a solution (relative residual above %.3g for the last %d "
                      "iterations, not half the best before them)", kStallResidual, kStallWindow);
        a.failure = why;
        st.factor_contraction = INFINITY;
        return a;
      }
      const double lambda_scale = std::max(std::hypot(norm(st.lambda), norm(st.contact.lambda)), 1e-300);
      // with contacts, no surface node may lie inside an obstacle beyond the tolerance (a node
      // that found no row, or one the last linearization did not see coming)
      // (pairs that found no row cannot be held: the answer is then flagged, not iterated on)
      const bool contact_ok = !contacts || st.contact.overflow > 0 ||
                              contact::smallest_gap(m, st, st.u.data()).gap >= -m.constraints.contact.tolerance;
      if (k > 0 && a.it.relative <= sol.tolerance && a.d_lambda <= m.options.lambda_tolerance * lambda_scale &&
          a.d_effector <= m.options.effector_tolerance * m.length_scale &&
          (!test_increment || d_u <= sol.increment_tolerance) && contact_ok) {
        if (a.q.trust_bound) {  // the last QP was held by the trust region: lift it and go on
          trust_radius = INFINITY;
          std::fill(st.lambda_trust.begin(), st.lambda_trust.end(), INFINITY);
        } else if (!(modified && answer_needs_fresh_w && !last_step_fresh)) {
          a.ok = true;
          return a;
        }
        hold = false;  // one more iteration, on the tangent at this x
      }
      // stagnating above the tolerance while x, lambda and the effectors move by units in their
      // last place: measure the round-off floor (once) and accept a residual within kFloorFactor of it
      if (k >= 2 && a.it.relative > sol.tolerance && a.it.relative >= 0.5 * before_previous &&
          a.d_lambda <= std::min(step::kVanishingIncrement, m.options.lambda_tolerance) * lambda_scale &&
          a.d_effector <= std::min(step::kVanishingIncrement, m.options.effector_tolerance) * m.length_scale &&
          (!test_increment || d_u <= std::min(step::kVanishingIncrement, sol.increment_tolerance)) && contact_ok &&
          !a.q.trust_bound && !(modified && answer_needs_fresh_w && !last_step_fresh)) {
        if (!floor_measured)
          floor = step::measured_floor(m, st, [&] { return evaluate(m, st, t, true, false).norms; }), floor_measured = true;
        a.it.norms.measured_floor = floor;
        // only where the tolerance asks for less than the floor allows
        if (sol.tolerance < floor && a.it.relative <= step::kFloorFactor * floor) {
          a.it.norms.at_floor = true;
          a.ok = true;
          return a;
        }
      }
      before_previous = a.it.relative;
      if (k == sol.max_iterations) break;
      effector_positions(m, st, before);
      st.lambda_prev = st.lambda;
      if (contacts) {  // the contact forces before the step, by (node, obstacle) pair
        std::copy(st.contact.lambda.begin(), st.contact.lambda.end(), st.contact.prev_lambda.begin());
        std::copy(st.contact.node.begin(), st.contact.node.end(), st.contact.prev_node.begin());
        std::copy(st.contact.obstacle.begin(), st.contact.obstacle.end(), st.contact.prev_obstacle.begin());
        n_contacts_before = st.contact.n_assigned;
      }
      if (!hold && !with_tangent) step::tangent(m, st, balance(t));  // to refactor, at the forces' x
      if (anderson.on()) anderson.gather(m, st, x_before);
      a.q = linearized_step(m, st, t, false, step::RowsAt::FreeMotion,
                            hold ? step::FactorReuse::KeepValid : step::FactorReuse::Refactor,
                            exact && a.it.relative < step::kExactStart ? step::Jacobian::Exact : step::Jacobian::Tangent,
                            step::exact_forcing(a.it.relative));
      if (anderson.on()) anderson.step(m, st, x_before, a.it.relative);
      last_step_fresh = st.factor_fresh;
      if (test_increment) {
        double du = 0, un = 0;
        for (int32_t i = 0; i < m.n_free; ++i) {
          du += std::pow(st.dx[i] + st.correction[i], 2);
          un += std::pow(st.u[m.free_dofs[i]], 2);
        }
        d_u = std::sqrt(du) / std::max(std::sqrt(un), 1e-12 * m.length_scale);
      }
      effector_positions(m, st, after);
      double dl = 0;
      for (std::size_t i = 0; i < st.lambda.size(); ++i) dl += std::pow(st.lambda[i] - st.lambda_prev[i], 2);
      if (contacts) dl += contact_force_change(st, n_contacts_before, m.constraints.contact.rows_per_slot);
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


// The derivative of the load a cut-back goal applies in its fraction, at the current x: the ramped
// forces and pressures along their rows, and gravity and payloads where they ramp too (n_free).
std::vector<double> load_direction(const Model& m, const State& st, const GoalRamp& ramp) {
  const ConstraintSet& c = m.constraints;
  std::vector<double> f(m.n_free, 0.0);
  for (int i = 0; i < c.n_actuators(); ++i) {
    const double d = ramp.imposed_to[i] - ramp.imposed_from[i];
    if (c.actuators[i].value_type != ValueType::Force || d == 0) continue;
    const double* col = st.ht.data() + std::size_t(c.actuator_row(i)) * m.n_free;
    for (int32_t k = 0; k < m.n_free; ++k) f[k] += d * col[k];
  }
  if (ramp.load_from < 1) {
    const double d = 1 - ramp.load_from;
    for (int32_t k = 0; k < m.n_free; ++k) f[k] += d * m.f_ext[m.free_dofs[k]];
    // effector payloads scale with the loads (add_known_constraint_forces)
    for (std::size_t e = 0; e < c.effectors.size(); ++e)
      for (int a = 0; a < 3; ++a) {
        const double p = d * c.effectors[e].payload[a];
        if (p == 0) continue;
        const double* col = st.ht.data() + std::size_t(3 * e + a) * m.n_free;
        for (int32_t k = 0; k < m.n_free; ++k) f[k] += p * col[k];
      }
  }
  return f;
}

// The pseudo-transient fallback of a forward goal whose load increments failed (issue 9, item 2):
// from the last good state, semi-implicit steps of SOFA's usual scheme (dt 0.01 s, Rayleigh 0.1 /
// 0.1, the scene's mass) on the goal's targets until a step moves no node more than 1e-6, then
// 1e-8, then 1e-10 of the body size, with Newton (converge) tried after each; at most
// kSettleSteps steps in all. Returns whether Newton converged (a then holds its attempt).
constexpr int kSettleSteps = 4000;
bool pseudo_transient(const Model& m, State& st, const TaskSpec& t, int g, ConstrainedResult& r, const GoalRamp& ramp,
                      std::vector<std::array<double, 3>>& before, std::vector<std::array<double, 3>>& after, Attempt& a,
                      int& iters) {
  ramp.apply(m, st, 1.0);
  DynamicOptions d;
  d.dt = 0.01;
  d.rayleigh_mass = 0.1;
  d.rayleigh_stiffness = 0.1;
  int steps = 0;
  for (double tolerance : {1e-6, 1e-8, 1e-10}) {
    const SettleOutcome so = settle(m, st, t, d, kSettleSteps - steps, tolerance);
    steps += so.steps;
    r.iterations += so.steps;
    iters += so.steps;
    r.pseudo_transient_steps += so.steps;
    if (!so.failure.empty()) {
      a.failure = so.failure;
      return false;
    }
    a = converge(m, st, t, g, r, before, after);
    iters += a.iterations;
    if (a.ok) {
      ++r.pseudo_transient_goals;
      return true;
    }
    if (!so.settled) return false;  // the step budget is spent
  }
  return false;
}

}  // namespace constrained_steps

using namespace constrained_steps;

ConstrainedResult solve_constrained(const Model& m, State& st, const TaskSpec& t, const StepObserver& observer,
                                    const SampleObserver& on_sample) {
  st.check_compatible(m);
  TENDRIL_CHECK(st.factor, "constrained tasks need the Cholesky factor");
  if (m.support_unchecked && t.task != TaskKind::Dynamic)
    throw InputError(m.options.source + ": this Model was built for task: dynamic, which does not check that the body is "
                     "held (a free body is fine there); a quasi-static solve needs that check: build it from a scene with "
                     "a quasi-static task");
  const ConstraintSet& c = m.constraints;
  const SolverOptions& sol = m.options.solver;
  if (!t.steps() && m.options.solver.refactor_drift > 0)
    throw InputError(m.options.source + ": solver.refactorDrift: the real-time mode runs in steps mode only (the "
                     "Model has it; the task asked for mode converged)");
  ConstrainedResult r;
  r.spec = t;
  st.residual_reference = 0;
  const int64_t pcg_failures_before = st.pcg_refinement_failures;
  const int64_t exact_solves_before = st.exact.solves, exact_iterations_before = st.exact.iterations,
                exact_unconverged_before = st.exact.unconverged, lu_failures_before = st.exact.lu_failures;
  st.qp_warm = false;
  step::apply_prescribed(m, st, 1.0);
  const int goals = t.single_goal ? 1 : n_goals(c);
  std::vector<std::array<double, 3>> before, after;

  if (t.steps()) {
    const int n_steps = goals * m.options.steps_per_goal;
    // freeMotionActuation: zero (the thesis and SOFA: lambda_a = 0 in the free motion) or
    // previous (the last step's multipliers stay applied and the QP solves for their change)
    const bool keep = m.options.free_motion_keeps_actuation;
    Iterate it;
    GoodState good;
    for (int k = 0; k < n_steps; ++k) {
      set_goal(m, st, k / m.options.steps_per_goal);
      contact::anchor(m, st);  // friction: a step's slip is its own motion
      good.save(st);
      try {
        // the evaluation that closed the previous step assembled this x already
        it = k == 0 ? evaluate(m, st, t, keep) : refresh(m, st, t, keep);
        for (int i = 0; i < c.n_actuators(); ++i) st.delta_prev[i] = st.delta[c.actuator_row(i)];
        st.lambda_prev = st.lambda;
        const step::QpOutcome q = linearized_step(m, st, t, true);
        ++r.iterations;
        const Iterate after_step = evaluate(m, st, t, keep);
        if ((k + 1) % m.options.steps_per_goal == 0) check_goal_held(after_step, k / m.options.steps_per_goal);
        ConstraintSample s = sample(m, st, k, 1, after_step.relative, after_step.relative <= sol.tolerance, q);
        judge_goal(m, t, s);
        // the run's flags from the last step of each goal (every step has its own in trajectory.csv)
        if ((k + 1) % m.options.steps_per_goal == 0 || k + 1 == n_steps) account_goal(t, s, r);
        r.samples.push_back(std::move(s));
        if (on_sample) on_sample(r.samples.back());
      } catch (const SolveError& e) {
        // the step diverged: stop at the last step that held (with the forces it applied), flagged
        good.restore(st);
        for (int i = 0; i < c.n_actuators(); ++i)
          if (c.actuators[i].value_type == ValueType::Force) st.imposed[i] = good.lambda[i];
        const Iterate held = evaluate(m, st, t, false);
        if (r.samples.empty()) {
          r.samples.push_back(sample(m, st, k, 0, held.relative, false, {}));
          judge_goal(m, t, r.samples.back());
          account_goal(t, r.samples.back(), r);
          if (on_sample) on_sample(r.samples.back());
        }
        r.diverged = true;
        r.diverged_goal = k;
        r.load_fraction = double(k) / n_steps;
        r.divergence = e.what();
        break;
      }
      if (observer) observer(k + 1, n_steps, st);
    }
    it = refresh(m, st, t, false);
    r.norms = it.norms;
    r.residual = it.relative;
    r.converged = !r.diverged && r.residual <= sol.tolerance;
    r.completed = true;
  } else {
    r.converged = r.completed = true;
    GoodState good;
    GoalRamp ramp;
    // a State at rest has none of the loads yet: a cut-back of its first goal ramps them up too
    bool loads_applied = false;
    for (int32_t d : m.free_dofs) loads_applied |= st.u[d] != 0;
    for (int g = 0; g < goals; ++g) {
      set_goal(m, st, g);
      contact::anchor(m, st);  // friction: a goal's slip is measured from the state it starts at
      good.save(st);
      int iters = 0;
      // an obstacle that moves is followed in increments (contact::motion_increments): nodes it
      // would jump past in one go could leave it by the wrong side. A failed increment leaves the
      // goal to the usual attempt and cut-back from the last good state.
      if (const int parts = c.contact.any() ? contact::motion_increments(m, st) : 1; parts > 1) {
        GoalRamp motion;
        motion.capture(m, st, st.lambda);
        motion.load_from = loads_applied ? 1.0 : 0.0;
        for (int p = 1; p < parts; ++p) {
          motion.apply(m, st, double(p) / parts);
          const Attempt part = converge(m, st, t, g, r, before, after, true);
          iters += part.iterations;
          ++r.load_increments;
          if (!part.ok) {
            good.restore(st);
            break;
          }
          loads_applied = true;
          contact::balanced(m, st);
          good.save(st);
        }
        motion.apply(m, st, 1.0);
      }
      Attempt a = converge(m, st, t, g, r, before, after);
      iters += a.iterations;
      if (a.ok) contact::balanced(m, st);
      if (!a.ok) {
        // Cut back: follow the goal in load increments from the last good state, halving the
        // increment after a failure and doubling it after a success, down to kSmallestIncrement.
        good.restore(st);
        ramp.capture(m, st, good.lambda);
        // the loads ramp with the targets while the state is still the unloaded one it started from
        ramp.load_from = loads_applied ? 1.0 : 0.0;
        // no increment moves an obstacle farther than its motion increments allow
        const double cap = c.contact.any() ? 1.0 / contact::motion_increments(m, st) : 1.0;
        double reached = 0, inc = std::min(0.5, cap);
        while (reached < 1) {
          ramp.apply(m, st, reached + inc);
          a = converge(m, st, t, g, r, before, after, true);
          iters += a.iterations;
          ++r.load_increments;
          if (a.ok) {
            loads_applied = true;
            reached += inc;
            contact::balanced(m, st);
            good.save(st);
            inc = std::min({2 * inc, 1 - reached, cap});
            continue;
          }
          good.restore(st);
          inc /= 2;
          if (inc < kSmallestIncrement) break;
        }
        if (reached < 1) {
          // under load control (forces, pressures, gravity: no unknown multiplier, no prescribed
          // motion), say whether the load peaked at the last good state; under displacement
          // control a singular tangent is no limit point (the imposed value can go on)
          ramp.apply(m, st, reached);
          a.it = evaluate(m, st, t, true);
          bool unknown = c.contact.any();  // contact forces are unknown multipliers too
          for (int i = 0; i < c.n_actuators(); ++i) unknown |= step::actuator_is_unknown(m, i, t);
          if (!unknown && !has_prescribed_motion(m)) {
            r.limit = limit_check(m, st, reached, load_direction(m, st, ramp));
            a.it = evaluate(m, st, t, true);  // the tangent values back (the check overwrote them)
          }
        }
        // past a limit point there is no equilibrium to settle on: no fallback there
        if (reached < 1 && !r.limit.limit_point && sol.pseudo_transient && m.total_mass > 0 &&
            t.task == TaskKind::Forward) {
          // the pseudo-transient fallback: from the last good state, settle dynamically on the
          // goal's targets the way SOFA does, then polish with Newton
          const std::string why = a.failure;
          if (pseudo_transient(m, st, t, g, r, ramp, before, after, a, iters)) {
            reached = 1;
            loads_applied = true;
            contact::balanced(m, st);
            r.limit = {};
          } else {
            good.restore(st);
            a.failure = why + "; the pseudo-transient fallback did not settle either (" + a.failure + ")";
            ramp.apply(m, st, reached);
            a.it = evaluate(m, st, t, true);
          }
        }
        if (reached < 1) {
          // out of reach: the last good state, at the targets it holds, is the answer
          r.diverged = true;
          r.diverged_goal = g;
          r.load_fraction = reached;
          r.divergence = a.failure;
        }
      }
      if (a.ok) loads_applied = true;
      ConstraintSample s = sample(m, st, g, iters, a.it.relative, a.ok, a.q);
      if (r.diverged) {
        s.goals = ramp.goal_to;
        s.converged = a.it.relative <= sol.tolerance;
      }
      judge_goal(m, t, s);
      account_goal(t, s, r);
      r.samples.push_back(std::move(s));
      if (on_sample) on_sample(r.samples.back());
      r.norms = a.it.norms;
      r.residual = a.it.relative;
      if (a.ok && a.it.norms.at_floor) ++r.floor_goals, r.floor_max = std::max(r.floor_max, a.it.norms.measured_floor);
      if (r.diverged) {
        r.converged = false;
        break;
      }
    }
  }
  r.pcg_refinement_failures = st.pcg_refinement_failures - pcg_failures_before;
  r.exact_solves = st.exact.solves - exact_solves_before;
  r.exact_krylov_iterations = st.exact.iterations - exact_iterations_before;
  r.exact_unconverged = st.exact.unconverged - exact_unconverged_before;
  r.exact_lu_failures = st.exact.lu_failures - lu_failures_before;
  r.w = st.w;
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.options.linear() ? nullptr : st.rot.data());
  r.closed = closed_segments(m, st.u.data());
  if (r.diverged) {
    r.status = "diverged" + describe_outcome(m, r);
    if (r.limit.checked) r.status += "; " + r.limit.description;
  } else if (r.status.empty()) {
    r.status = (t.steps() ? "steps completed" : "converged") + describe_outcome(m, r);
  }
  if (r.floor_goals > 0) {
    char b[240];
    std::snprintf(b, sizeof b,
                  "; %d goal%s converged at the round-off floor (within %g times the measured floor, at most %.3g; "
                  "solver.tolerance %.3g lies below it)",
                  r.floor_goals, r.floor_goals > 1 ? "s" : "", step::kFloorFactor, r.floor_max, m.options.solver.tolerance);
    r.status += b;
  }
  if (r.pseudo_transient_goals > 0)
    r.status += "; " + std::to_string(r.pseudo_transient_goals) + " goal" + (r.pseudo_transient_goals > 1 ? "s" : "") +
                " settled by the pseudo-transient fallback (" + std::to_string(r.pseudo_transient_steps) +
                " dynamic steps) after the load increments failed";
  int unsettled = 0;
  for (const ConstraintSample& s : r.samples) unsettled += !s.friction_settled;
  if (unsettled > 0)
    r.status += "; friction not settled at " + std::to_string(unsettled) + (t.steps() ? " step" : " goal") +
                (unsettled > 1 ? "s" : "") +
                " (the last QP's friction passes hit their cap: those tangential forces are not a Coulomb state)";
  return r;
}

double goal_tolerance(const Model& m) {
  return m.options.goal_tolerance_relative ? m.options.goal_tolerance * m.length_scale : m.options.goal_tolerance;
}

const char* limit_key(const Model& m, int actuator, step::ActiveLimit l) {
  const ActuatorModel& d = m.constraints.actuators[actuator];
  const ActuatorVocabulary& v = vocabulary(d.type);
  switch (l) {
    case step::ActiveLimit::None: return "";
    case step::ActiveLimit::MinForce: return d.min_force == 0 ? v.zero_force_key : v.min_force_key;
    case step::ActiveLimit::MaxForce: return v.max_force_key;
    case step::ActiveLimit::MinDelta: return v.min_delta_key;
    case step::ActiveLimit::MaxDelta: return v.max_delta_key;
    case step::ActiveLimit::ForceVariation: return v.force_variation_key;
    case step::ActiveLimit::DeltaVariation: return v.delta_variation_key;
  }
  return "";
}

std::string describe_limit(const Model& m, int actuator, step::ActiveLimit l) {
  const ActuatorModel& d = m.constraints.actuators[actuator];
  const std::string key = limit_key(m, actuator, l);
  char buf[64] = "";
  switch (l) {
    case step::ActiveLimit::None: return d.name + " free";
    case step::ActiveLimit::MinForce:
      if (d.min_force == 0) return d.name + vocabulary(d.type).zero_force_words;
      std::snprintf(buf, sizeof buf, " %.6g", d.min_force);
      break;
    case step::ActiveLimit::MaxForce: std::snprintf(buf, sizeof buf, " %.6g", d.max_force); break;
    case step::ActiveLimit::MinDelta:
      std::snprintf(buf, sizeof buf, " %.6g", vocabulary(d.type).min_delta_sign * d.min_delta);
      break;
    case step::ActiveLimit::MaxDelta: std::snprintf(buf, sizeof buf, " %.6g", d.max_delta); break;
    case step::ActiveLimit::ForceVariation: return d.name + " at its per-step force variation limit";
    case step::ActiveLimit::DeltaVariation:
      std::snprintf(buf, sizeof buf, " %.6g per step", d.max_delta_variation);
      break;
  }
  return d.name + " at " + key + buf;
}

namespace {

// The compliance's effector and actuator columns with the touching contacts held: their gaps stay
// closed and a sticking node's slip stays 0, so the contact forces follow the actuators. With
// the held conditions G (combinations of rows), the forces F the held multipliers apply (combinations
// of the rows' unit forces) and the actuators' unit forces E_a: lambda_c = -(G W F)^-1 G W E_a
// lambda_a, so the columns are W (E_a - F (G W F)^-1 G W E_a). A node sliding on one side of the
// friction polygon (side normal n_k in the tangent plane, s_k along the side) has its force
// lambda_n (n + mu n_k) + beta s_k: its gap and its slip along s_k hold (maximal dissipation: it
// slides along n_k). At a corner of the polygon its tangential force is lambda_n times a fixed
// vector, and only its gap holds. Returns W E_a so modified (k x na, column-major).
Eigen::MatrixXd held_columns(const Model& m, const State& st, const Eigen::Map<const Eigen::MatrixXd>& w) {
  const ConstraintSet& c = m.constraints;
  const int k = c.n_rows(), ne = c.n_effector_rows(), na = c.n_actuators();
  const int rps = c.contact.rows_per_slot;
  using Combination = std::vector<std::pair<int, double>>;  // (row, weight)
  std::vector<Combination> held, forces;                   // G's rows and F's columns, in pairs
  auto hold = [&](Combination g, Combination f) { held.push_back(std::move(g)), forces.push_back(std::move(f)); };
  for (int j = 0; j < st.contact.n_assigned; ++j) {
    const std::size_t r0 = std::size_t(rps) * std::size_t(j);
    const double ln = st.contact.lambda[r0];
    if (!(ln > 0)) continue;
    const int rn = c.contact_row(j, 0);
    const double mu = c.contact.friction() ? c.contact.obstacles[std::size_t(st.contact.obstacle[j])].friction : 0.0;
    if (!(mu > 0)) {
      hold({{rn, 1.0}}, {{rn, 1.0}});
      continue;
    }
    const int r1 = c.contact_row(j, 1), r2 = c.contact_row(j, 2);
    const double l1 = st.contact.lambda[r0 + 1], l2 = st.contact.lambda[r0 + 2];
    std::array<std::array<double, 2>, 2> side;
    const int sides = contact::friction_sides(m, st, j, side);
    if (sides == 0) {  // sticking: the slip holds in both tangents
      hold({{rn, 1.0}}, {{rn, 1.0}});
      hold({{r1, 1.0}}, {{r1, 1.0}});
      hold({{r2, 1.0}}, {{r2, 1.0}});
    } else if (sides == 1) {
      const auto [n1, n2] = side[0];
      hold({{rn, 1.0}}, {{rn, 1.0}, {r1, mu * n1}, {r2, mu * n2}});
      hold({{r1, -n2}, {r2, n1}}, {{r1, -n2}, {r2, n1}});
    } else {
      hold({{rn, 1.0}}, {{rn, 1.0}, {r1, l1 / ln}, {r2, l2 / ln}});
    }
  }
  Eigen::MatrixXd cols = w.middleCols(ne, na);  // W E_a
  if (held.empty()) return cols;
  const int nh = int(held.size());
  Eigen::MatrixXd wf = Eigen::MatrixXd::Zero(k, nh);  // W F
  for (int h = 0; h < nh; ++h)
    for (const auto& [row, weight] : forces[std::size_t(h)]) wf.col(h) += weight * w.col(row);
  Eigen::MatrixXd gwf = Eigen::MatrixXd::Zero(nh, nh), gwe = Eigen::MatrixXd::Zero(nh, na);
  for (int h = 0; h < nh; ++h)
    for (const auto& [row, weight] : held[std::size_t(h)]) gwf.row(h) += weight * wf.row(row), gwe.row(h) += weight * cols.row(row);
  cols -= wf * gwf.completeOrthogonalDecomposition().solve(gwe);
  return cols;
}

}  // namespace

std::vector<double> kinematic_jacobian(const Model& m, const State& st) {
  const ConstraintSet& c = m.constraints;
  const int k = c.n_rows(), ne = c.n_effector_rows(), na = c.n_actuators();
  Eigen::Map<const Eigen::MatrixXd> w(st.w.data(), k, k);
  // with contact: the touching nodes' rows held (held_columns); W_ea W_aa^-1 otherwise
  const Eigen::MatrixXd held = c.contact.any() ? held_columns(m, st, w) : Eigen::MatrixXd(w.middleCols(ne, na));
  const Eigen::MatrixXd wea = held.topRows(ne), waa = held.middleRows(ne, na);
  // J = W_ea W_aa^-1, as (W_aa^-T W_ea^T)^T; W_aa^T = W_aa unless solver.exactJacobian put
  // the exact (nonsymmetric) compliance in the unknown actuators' columns
  const Eigen::MatrixXd waat = m.exact_jacobian ? Eigen::MatrixXd(waa.transpose()) : waa;
  const Eigen::MatrixXd j = waat.completeOrthogonalDecomposition().solve(wea.transpose()).transpose();
  return std::vector<double>(j.data(), j.data() + j.size());
}

}  // namespace tendril
