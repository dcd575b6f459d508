#include "engine/tasks/static_task.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/exact_jacobian.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

namespace {

double free_norm(const Model& m, const std::vector<double>& v) {
  double s = 0;
  for (double a : v) s += a * a;
  return std::sqrt(s);
}

double displacement_norm(const Model& m, const State& st) {
  double s = 0;
  for (int32_t i = 0; i < m.n_free; ++i) {
    const double u = st.u[m.free_dofs[i]];
    s += u * u;
  }
  return std::sqrt(s);
}

// u_free = base + alpha dx.
void update_displacements(const Model& m, State& st, const std::vector<double>& base, double alpha) {
  for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] = base[m.free_dofs[i]] + alpha * st.dx[i];
}

// rotations_current: st.rot already belongs to st.u (the line search's accepted trial).
step::ResidualNorms evaluate(const Model& m, State& st, bool tangent, bool rotations_current = false) {
  if (!rotations_current) step::rotations(m, st);
  return step::internal_forces(m, st, tangent, step::Balance::Static);
}

// Applies the prescribed motion at scale s and records the force it causes as the residual's
// fallback scale (see ResidualNorms::reference).
step::ResidualNorms apply_load_scale(const Model& m, State& st, double s) {
  step::apply_prescribed(m, st, s);
  step::ResidualNorms norms = evaluate(m, st, true);
  if (m.has_nonzero_prescribed) st.residual_reference = std::max(st.residual_reference, norms.f_int);
  norms.reference = st.residual_reference;
  return norms;
}

bool needs_factor(const Model& m) { return m.options.solver.linear == LinearSolverKind::Cholmod; }

// Whether the internal forces are the gradient of the elastic energy (linear or polar), so that the
// total potential is an exact merit for the line search; method large has none (its forces are not
// that gradient, and accepting steps on it stalled the Tripod).
bool has_potential(const Model& m) {
  if (m.options.linear() || m.options.method == kernels::RotationMethod::Polar) return true;
  // with `large`, only when no element has a linear part (hyperelastic elements alone)
  for (int32_t e = 0; e < m.n_tets; ++e)
    if (m.lambda[e] != 0 || m.mu[e] != 0) return false;
  return true;
}

// How the static task's line search judges a trial, fixed for a solve.
struct Merit {
  bool potential = false;        // the internal forces are the gradient of the elastic energy
  bool potential_first = false;  // hyperelastic: the potential decides, the residual only in its round-off
  double noise = 0;              // the potential's round-off (energy_round_off)
};

// The total potential at the current x: elastic energy minus the work of the loads at the current
// load scale (its gradient over the free DOFs is -st.residual).
double potential_energy(const Model& m, const State& st) {
  double work = 0;
  for (std::size_t d = 0; d < st.u.size(); ++d) work += m.f_ext[d] * st.u[d];
  return kernels::elastic_energy(m.elements(), st.u.data(),
                                 m.options.linear() ? nullptr : st.rot.data()) -
         st.load_scale * work;
}

// 64 eps sum_e V_e (K_e + 4/3 mu_e) over the small-strain moduli: the round-off of the elastic energy
// of hyperelastic elements (their energy terms cancel to the strain's square from O(1) values).
double energy_round_off(const Model& m) {
  double s = 0;
  for (int32_t e = 0; e < m.n_tets; ++e) {
    double k = kernels::pwave_modulus(m.lambda[e], m.mu[e]);
    if (!m.hyper_law.empty() && m.hyper_law[e] >= 0) k += m.hyper_laws[m.hyper_law[e]].pwave_modulus();
    s += m.volume[e] * k;
  }
  return 64 * std::numeric_limits<double>::epsilon() * s;
}

// The final figures; `norms` when the caller has just evaluated the current x.
double finish(const Model& m, State& st, StaticResult& r, const step::ResidualNorms* norms = nullptr) {
  r.norms = norms ? *norms : evaluate(m, st, false);
  r.residual = r.norms.relative();
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.options.linear() ? nullptr : st.rot.data());
  return r.residual;
}

void solve_steps(const Model& m, State& st, StaticResult& r, const StepObserver& observer) {
  const int n = std::max(1, m.options.steps);
  for (int k = 1; k <= n; ++k) {
    const step::ResidualNorms norms = apply_load_scale(m, st, double(k) / n);
    if (needs_factor(m)) step::factorize(m, st);
    NewtonRecord rec;
    rec.increment = k;
    rec.residual = norms.relative();
    rec.linear_iterations = step::free_motion(m, st, step::Balance::Static);
    for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] += st.dx[i];
    rec.increment_norm = free_norm(m, st.dx) / std::max(displacement_norm(m, st), 1e-300);
    r.history.push_back(rec);
    ++r.iterations;
    if (observer) {
      step::rotations(m, st);  // so the observer sees rotations (stresses) of the new shape
      observer(k, n, st);
    }
  }
  finish(m, st, r);
  r.converged = r.residual <= m.options.solver.tolerance;
  r.completed = true;
  r.status = r.converged ? "steps completed, equilibrium within tolerance"
                         : "steps completed (one linearization per step; not iterated to equilibrium)";
}

// Newton at load fraction s_try from the current state. False (with the reason) when it does not
// converge in maxIterations or an iterate cannot be evaluated.
bool newton_at(const Model& m, State& st, StaticResult& r, double s_try, int inc, const Merit& merit,
               step::ResidualNorms& norms, std::string& reason, bool& stalled) {
  const SolverOptions& sol = m.options.solver;
  double first_rel = INFINITY;
  double last_increment = INFINITY, previous_rel = INFINITY, floor = 0;
  bool floor_measured = false;
  bool rotations_current = false;
  for (int it = 0; it <= sol.max_iterations; ++it) {
    norms = it == 0 ? apply_load_scale(m, st, s_try) : evaluate(m, st, true, rotations_current);
    const double rel = norms.relative();
    if (it == 0) first_rel = rel;
    if (rel <= sol.tolerance && (it == 0 || last_increment <= sol.increment_tolerance)) {
      return true;
    }
    // stagnating above the tolerance while x moves by units in its last place: measure the floor
    // (once) and accept a residual within kFloorFactor of it
    if (it >= 2 && rel > sol.tolerance && last_increment <= std::min(step::kVanishingIncrement, sol.increment_tolerance) &&
        rel >= 0.5 * previous_rel) {
      if (!floor_measured) floor = step::measured_floor(m, st, [&] { return evaluate(m, st, false); }), floor_measured = true;
      norms.measured_floor = floor;
      // only where the tolerance asks for less than the floor allows
      if (sol.tolerance < floor && rel <= step::kFloorFactor * floor) {
        norms.at_floor = true;
        return true;
      }
    }
    previous_rel = rel;
    if (it == sol.max_iterations) break;
    if (needs_factor(m)) step::factorize_tangent(m, st, step::Balance::Static);
    // the inner solve need not beat a tenth of the Newton tolerance in absolute terms
    const double pcg_target = 0.1 * sol.tolerance * norms.denominator();
    NewtonRecord rec;
    rec.increment = inc;
    rec.iteration = it;
    rec.residual = rel;
    std::copy(st.u.begin(), st.u.end(), st.u_base.begin());
    double alpha = 1, best_alpha = 1, best_rel = INFINITY;
    std::string failure;  // why the last trial could not be evaluated (an inverted element)
    // The exact (unprojected) tangent can be definite yet nearly singular far from equilibrium
    // (compressed hyperelastic elements): its step then inverts elements at every length. Such an
    // iteration is redone once on the projected tangent, whose step is a descent direction.
    const bool can_project = needs_factor(m) && !m.tangent.project && (m.tangent.consistent || m.has_hyperelastic());
    for (int attempt = 0; attempt < (can_project ? 2 : 1) && !std::isfinite(best_rel); ++attempt) {
      if (attempt == 1) {
        std::copy(st.u_base.begin(), st.u_base.end(), st.u.begin());
        evaluate(m, st, false);  // the residual and rotations at the iterate again
        kernels::TangentSpec projected = m.tangent;
        projected.project = true;
        step::tangent(m, st, projected, step::Balance::Static);
        step::factorize(m, st);
        ++st.tangent_fallbacks;
        alpha = 1;
      }
      rec.linear_iterations += step::free_motion(m, st, step::Balance::Static, pcg_target);
      // method large with solver.exactJacobian: the Newton step of the exact Jacobian near the
      // solution (as in the constrained tasks, engine/step/exact_jacobian.hpp)
      if (m.exact_jacobian && attempt == 0 && rel < step::kExactStart) {
        step::exact_jacobian(m, st);
        step::exact_free_motion(m, st, step::exact_forcing(rel));
      }
      // Backtracking line search: a trial passes when the total potential decreases by the Armijo
      // fraction of its slope -r . dx (the merit of the minimization; a definite tangent always
      // gives a descent direction for it, an exact one or not) or the residual norm does (near the
      // solution, where the potential's changes drown in round-off).
      // With the consistent tangent full Newton steps do better (see the constrained task): one
      // trial, no merit. Method large keeps the residual alone (has_potential).
      // Hyperelastic elements: the potential is the merit (Armijo on it), the residual norm only
      // where the potential's change drowns in round-off; full steps that merely lower the residual
      // norm wander far from rest (measured: a cantilever at 20 g, 110 iterations against 11).
      const bool potential_first = merit.potential_first;
      const int trials = m.tangent.consistent && !potential_first ? 1 : 8;
      // the hyperelastic energy is computed from F = I + H: its absolute round-off is about eps
      // times the moduli times the volume, whatever the strain
      const double energy_noise = merit.noise;
      const bool energy_merit = trials > 1 && merit.potential;
      const double pi0 = energy_merit ? potential_energy(m, st) : 0.0;
      double slope = 0;
      for (int32_t i = 0; energy_merit && i < m.n_free; ++i) slope -= st.residual[i] * st.dx[i];
      // a trial that cannot be evaluated is halved, whatever the trial count, up to 2^-10
      for (int ls = 0; ls < trials || (!std::isfinite(best_rel) && ls < 11); ++ls) {
        update_displacements(m, st, st.u_base, alpha);
        double trial = INFINITY;
        try {
          trial = evaluate(m, st, false).relative();
        } catch (const SolveError& e) {
          failure = e.what();
          alpha *= 0.5;
          continue;
        }
        if (trial < best_rel) {
          best_rel = trial;
          best_alpha = alpha;
        }
        if (potential_first) {
          const double pi = potential_energy(m, st);
          const bool drowned = std::abs(pi - pi0) <= energy_noise + 1e-12 * std::abs(pi0) || !(slope < 0);
          if ((slope < 0 && pi <= pi0 + 1e-4 * alpha * slope) || (drowned && trial <= (1 - 1e-4 * alpha) * rel) ||
              rel <= sol.tolerance) {
            best_alpha = alpha;
            break;
          }
          alpha *= 0.5;
          continue;
        }
        if (trial <= (1 - 1e-4 * alpha) * rel || rel <= sol.tolerance) break;
        if (energy_merit && slope < 0 && potential_energy(m, st) <= pi0 + 1e-4 * alpha * slope) {
          best_alpha = alpha;  // accepted on the potential
          break;
        }
        alpha *= 0.5;
      }
    }
    if (!std::isfinite(best_rel)) {
      reason = failure + " on every step length down to 2^-10 of the Newton step";
      break;
    }
    rotations_current = alpha == best_alpha;  // the last trial evaluated is the one kept
    if (!rotations_current) update_displacements(m, st, st.u_base, best_alpha);
    rec.step_length = best_alpha;
    last_increment = best_alpha * free_norm(m, st.dx) /
                     std::max(displacement_norm(m, st), 1e-12 * m.length_scale);
    rec.increment_norm = last_increment;
    r.history.push_back(rec);
    ++r.iterations;
  }
  if (reason.empty()) {
    reason = "Newton did not converge in " + std::to_string(sol.max_iterations) + " iterations (relative residual " +
             std::to_string(norms.relative()) + ")";
    // converging but short of the tolerance (too few iterations, or stalled at the round-off
    // floor): a smaller load step would not help, and this state is the best answer
    if (norms.relative() <= 1e-3 * first_rel) stalled = true;
  }
  return false;
}

// loadIncrements equal increments of the load fraction, each solved by Newton. An increment that
// fails is retried from the last converged state at half the step (down to 2^-10 of 1 / loadIncrements,
// 40 cut-backs in all), and the step grows back (doubling, up to 1 / loadIncrements) after each
// increment that converges. Scenes whose increments all converge run exactly as without it. An
// increment that ran out of iterations while converging (its residual down by 1e-3 or more) is not
// cut back: it ends the solve unconverged, in that state.
// "; at the round-off floor ...": a converged status's explanation when the tolerance was below
// the floor.
std::string at_floor_words(const step::ResidualNorms& n, double tolerance) {
  char b[240];
  std::snprintf(b, sizeof b,
                " at the round-off floor (relative residual %.3g, within %g times the measured floor %.3g; "
                "solver.tolerance %.3g lies below what double precision can resolve here)",
                n.relative(), step::kFloorFactor, n.measured_floor, tolerance);
  return b;
}

void solve_converged(const Model& m, State& st, StaticResult& r) {
  const SolverOptions& sol = m.options.solver;
  const int n_inc = std::max(1, sol.load_increments);
  const double full_step = 1.0 / n_inc;
  constexpr int kMaxHalvings = 10, kMaxCutBacks = 40;
  Merit merit;
  merit.potential = has_potential(m);
  merit.potential_first = m.has_hyperelastic() && merit.potential;
  if (merit.potential_first) merit.noise = energy_round_off(m);
  std::vector<double> u_good = st.u;
  double s_done = 0, ds = full_step;
  int inc = 0, halvings = 0, cut_backs = 0;
  step::ResidualNorms last;
  while (s_done < 1) {
    const double s_try = s_done + ds >= 1 - 1e-12 ? 1.0 : s_done + ds;
    ++inc;
    step::ResidualNorms norms;
    std::string reason;
    bool ok = false, stalled = false;
    try {
      ok = newton_at(m, st, r, s_try, inc, merit, norms, reason, stalled);
    } catch (const SolveError& e) {
      reason = e.what();  // a tangent that does not factor, forces that are not finite
    }
    if (stalled) {
      finish(m, st, r, &norms);
      r.converged = false;
      r.status = "Newton did not converge in " + std::to_string(sol.max_iterations) + " iterations (load fraction " +
                 std::to_string(s_try) + ", relative residual " + std::to_string(r.residual) + ")";
      return;
    }
    if (ok) {
      s_done = s_try;
      u_good = st.u;
      last = norms;
      halvings = 0;
      ds = std::min(full_step, 2 * ds);
      continue;
    }
    // stop when the step is down to 2^-10 of the first one, or after 40 cut-backs in all (near an
    // unreachable load the step would otherwise creep towards it forever)
    if (++halvings > kMaxHalvings || ds * 0.5 < full_step / 1024 || cut_backs >= kMaxCutBacks) {
      st.u = u_good;
      step::apply_prescribed(m, st, s_done);
      finish(m, st, r);
      r.converged = false;
      r.status = "stopped at load fraction " + std::to_string(s_done) + " after " + std::to_string(cut_backs) +
                 " cut-backs: " + reason + "; the last converged state is kept";
      // under load control (gravity, loads), say whether the load peaked here
      if (!has_prescribed_motion(m)) {
        std::vector<double> f(m.n_free);
        for (int32_t i = 0; i < m.n_free; ++i) f[i] = m.f_ext[m.free_dofs[i]];
        r.limit = limit_check(m, st, s_done, f);
        r.status += "; " + r.limit.description;
      }
      return;
    }
    ++cut_backs;
    st.u = u_good;
    ds *= 0.5;
  }
  finish(m, st, r, &last);
  r.converged = r.completed = true;
  r.status = cut_backs == 0 ? "converged" : "converged (after " + std::to_string(cut_backs) + " load cut-backs)";
  if (last.at_floor) r.status += at_floor_words(r.norms, sol.tolerance);
}

}  // namespace

StaticResult solve_static(const Model& m, State& st, StaticMode mode, const StepObserver& observer) {
  st.check_compatible(m);
  if (m.support_unchecked)
    throw InputError(m.options.source + ": this Model was built for task: dynamic, which does not check that the body is "
                     "held (a free body is fine there); a quasi-static solve needs that check: build it from a scene with "
                     "a quasi-static task");
  st.residual_reference = 0;
  if (mode != StaticMode::Steps && m.options.solver.refactor_drift > 0)
    throw InputError(m.options.source + ": solver.refactorDrift: the real-time mode runs in steps mode only (the "
                     "Model has it; the task asked for mode converged)");
  StaticResult r;
  r.spec = {TaskKind::Static, mode};
  if (mode == StaticMode::Steps)
    solve_steps(m, st, r, observer);
  else
    solve_converged(m, st, r);
  return r;
}

bool has_prescribed_motion(const Model& m) {
  for (const PrescribedGroup& g : m.prescribed)
    if (g.has_rotation || g.displacement[0] != 0 || g.displacement[1] != 0 || g.displacement[2] != 0) return true;
  return false;
}

LimitCheck limit_check(const Model& m, State& st, double load_fraction, const std::vector<double>& load_direction) {
  LimitCheck c;
  c.checked = true;
  c.load_fraction = load_fraction;
  const step::TangentInertia ti = step::tangent_inertia(m, st, load_direction);
  c.complete = ti.complete;
  c.factored = ti.exact.factored;
  c.negative = ti.exact.negative;
  c.current_stiffness = ti.current_stiffness;
  char buf[360];
  if (!c.complete) {
    std::snprintf(buf, sizeof buf, "stopped at load fraction %.6g; whether the load peaks there is not checked: the "
                  "tangent lacks the cavities' and cables' curvature (solver.tangent: consistent has it)", load_fraction);
    c.description = buf;
    return c;
  }
  if (c.factored && c.negative > 0) {
    c.limit_point = true;
    std::snprintf(buf, sizeof buf,
                  "a limit point at load fraction %.6g: the exact tangent there has %lld negative eigenvalue%s (LDL^T "
                  "inertia)", load_fraction, static_cast<long long>(c.negative), c.negative == 1 ? "" : "s");
  } else if (c.factored && c.current_stiffness <= kLimitStiffness) {
    c.limit_point = true;
    std::snprintf(buf, sizeof buf,
                  "a limit point at load fraction %.6g: the exact tangent is definite (LDL^T inertia) but the load "
                  "path's stiffness has fallen to %.3g of its value at rest: the load peaks there", load_fraction,
                  c.current_stiffness);
  } else if (!c.factored) {
    std::snprintf(buf, sizeof buf, "stopped at load fraction %.6g; the limit-point check was inconclusive (the LDL^T "
                  "factorization met a zero pivot)", load_fraction);
  } else {
    std::snprintf(buf, sizeof buf,
                  "not a limit point: at load fraction %.6g the exact tangent is definite (LDL^T inertia) and the load "
                  "path keeps %.3g of its stiffness at rest; the iterations stopped for another reason",
                  load_fraction, c.current_stiffness);
  }
  c.description = buf;
  return c;
}

}  // namespace tendril
