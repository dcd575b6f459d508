#include "engine/tasks/static_task.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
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
  return step::internal_forces(m, st, tangent);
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

bool needs_factor(const Model& m) { return m.scene.solver.linear == LinearSolverKind::Cholmod; }

// Whether the internal forces are the gradient of the elastic energy (linear or polar), so that the
// total potential is an exact merit for the line search; method large has none (its forces are not
// that gradient, and accepting steps on it stalled the Tripod).
bool has_potential(const Model& m) {
  return m.scene.formulation == Formulation::Linear || m.scene.method == kernels::RotationMethod::Polar;
}

// The total potential at the current x: elastic energy minus the work of the loads at the current
// load scale (its gradient over the free DOFs is -st.residual).
double potential_energy(const Model& m, const State& st) {
  double work = 0;
  for (std::size_t d = 0; d < st.u.size(); ++d) work += m.f_ext[d] * st.u[d];
  return kernels::elastic_energy(m.elements(), st.u.data(),
                                 m.scene.formulation == Formulation::Linear ? nullptr : st.rot.data()) -
         st.load_scale * work;
}

// The final figures; `norms` when the caller has just evaluated the current x.
double finish(const Model& m, State& st, StaticResult& r, const step::ResidualNorms* norms = nullptr) {
  r.norms = norms ? *norms : evaluate(m, st, false);
  r.residual = r.norms.relative();
  r.energy = kernels::elastic_energy(m.elements(), st.u.data(),
                                     m.scene.formulation == Formulation::Linear ? nullptr : st.rot.data());
  return r.residual;
}

void solve_steps(const Model& m, State& st, StaticResult& r, const StepObserver& observer) {
  const int n = std::max(1, m.scene.steps);
  for (int k = 1; k <= n; ++k) {
    const step::ResidualNorms norms = apply_load_scale(m, st, double(k) / n);
    if (needs_factor(m)) step::factorize(m, st);
    NewtonRecord rec;
    rec.increment = k;
    rec.residual = norms.relative();
    rec.linear_iterations = step::free_motion(m, st);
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
  r.converged = r.residual <= m.scene.solver.tolerance;
  r.completed = true;
  r.status = r.converged ? "steps completed, equilibrium within tolerance"
                         : "steps completed (one linearization per step; not iterated to equilibrium)";
}

void solve_converged(const Model& m, State& st, StaticResult& r) {
  const SolverDef& sol = m.scene.solver;
  const int n_inc = std::max(1, sol.load_increments);
  step::ResidualNorms last;
  for (int inc = 1; inc <= n_inc; ++inc) {
    double last_increment = INFINITY;
    bool done = false, rotations_current = false;
    step::ResidualNorms norms;
    for (int it = 0; it <= sol.max_iterations; ++it) {
      norms = it == 0 ? apply_load_scale(m, st, double(inc) / n_inc) : evaluate(m, st, true, rotations_current);
      const double rel = norms.relative();
      if (rel <= sol.tolerance && (it == 0 || last_increment <= sol.increment_tolerance)) {
        done = true;
        break;
      }
      if (it == sol.max_iterations) break;
      if (needs_factor(m)) step::factorize_tangent(m, st);
      // the inner solve need not beat a tenth of the Newton tolerance in absolute terms
      st.pcg_absolute_target = 0.1 * sol.tolerance * std::max({norms.f_ext, norms.f_int, norms.h_lambda, norms.reference});
      NewtonRecord rec;
      rec.increment = inc;
      rec.iteration = it;
      rec.residual = rel;
      rec.linear_iterations = step::free_motion(m, st);
      // Backtracking line search: a trial passes when the total potential decreases by the Armijo
      // fraction of its slope -r . dx (the merit of the minimization; a definite tangent always
      // gives a descent direction for it, an exact one or not) or the residual norm does (near the
      // solution, where the potential's changes drown in round-off).
      // With the consistent tangent full Newton steps do better (see the constrained task): one
      // trial, no merit. Method large keeps the residual alone (has_potential).
      const int trials = m.tangent.consistent ? 1 : 8;
      const bool energy_merit = trials > 1 && has_potential(m);
      const double pi0 = energy_merit ? potential_energy(m, st) : 0.0;
      double slope = 0;
      for (int32_t i = 0; energy_merit && i < m.n_free; ++i) slope -= st.residual[i] * st.dx[i];
      std::copy(st.u.begin(), st.u.end(), st.u_base.begin());
      double alpha = 1, best_alpha = 1, best_rel = INFINITY;
      for (int ls = 0; ls < trials; ++ls) {
        update_displacements(m, st, st.u_base, alpha);
        const double trial = evaluate(m, st, false).relative();
        if (trial < best_rel) {
          best_rel = trial;
          best_alpha = alpha;
        }
        if (trial <= (1 - 1e-4 * alpha) * rel || rel <= sol.tolerance) break;
        if (energy_merit && slope < 0 && potential_energy(m, st) <= pi0 + 1e-4 * alpha * slope) {
          best_alpha = alpha;  // accepted on the potential
          break;
        }
        alpha *= 0.5;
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
    if (!done) {
      finish(m, st, r, &norms);
      r.converged = false;
      r.status = "Newton did not converge in " + std::to_string(sol.max_iterations) + " iterations (load increment " +
                 std::to_string(inc) + " of " + std::to_string(n_inc) + ", relative residual " +
                 std::to_string(r.residual) + ")";
      return;
    }
    last = norms;
  }
  finish(m, st, r, &last);
  r.converged = r.completed = true;
  r.status = "converged";
}

}  // namespace

StaticResult solve_static(const Model& m, State& st, const StepObserver& observer) {
  st.check_compatible(m);
  st.residual_reference = 0;
  st.pcg_absolute_target = 0;
  StaticResult r;
  if (m.scene.mode == StaticMode::Steps)
    solve_steps(m, st, r, observer);
  else
    solve_converged(m, st, r);
  return r;
}

}  // namespace tendril
