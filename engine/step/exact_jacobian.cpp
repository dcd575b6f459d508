#include "engine/step/exact_jacobian.hpp"

#include <algorithm>

#include "engine/constraints/constraints.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"
#include "kernels/assemble.hpp"
#include "solvers/gmres.hpp"
#include "solvers/pcg.hpp"

namespace tendril::step {

namespace {

// J v over the free DOFs: the assembled K v plus the element defects of the large frame.
class ExactJacobianOperator final : public solvers::LinearOperator {
 public:
  ExactJacobianOperator(const Model& m, State& st) : m_(m), st_(st) {}
  int32_t n() const override { return m_.n_free; }
  void apply(const double* x, double* y) const override {
    solvers::sym_csc_multiply(solvers::SymCsc{&m_.pattern, st_.values.data()}, x, y);
    double* full = st_.full_a.data();
    std::fill(st_.full_a.begin(), st_.full_a.end(), 0.0);
    for (int32_t i = 0; i < m_.n_free; ++i) full[m_.free_dofs[i]] = x[i];
    kernels::element_matrices_multiply(m_.elements(), m_.coloring, m_.n_nodes, st_.exact.defects.data(), full,
                                       st_.full_b.data());
    for (int32_t i = 0; i < m_.n_free; ++i) y[i] += st_.full_b[m_.free_dofs[i]];
  }

 private:
  const Model& m_;
  State& st_;
};

}  // namespace

double exact_forcing(double relative_residual) {
  return std::clamp(relative_residual, kExactTolerance, 1e-2);
}

void exact_solve(const Model& m, State& st, const double* b, double* x, double tolerance) {
  solvers::GmresOptions opt;
  opt.rel_tolerance = tolerance;
  opt.max_iterations = kExactMaxIterations;
  const solvers::CholeskyPreconditioner pre(st.factor.get());
  const solvers::GmresResult r = solvers::gmres_solve(ExactJacobianOperator(m, st), pre, b, x, opt, st.exact.gmres);
  ++st.exact.solves;
  st.exact.iterations += r.iterations;
  if (!r.converged) ++st.exact.unconverged;
}

void exact_jacobian(const Model& m, State& st) {
  int64_t calls = 0;  // timed as assembly
  ScopedStageTimer t{st.times.internal_forces, calls};
  st.exact.defects.resize(144 * std::size_t(m.n_tets));
  kernels::large_jacobian_defects(m.elements(), st.rot.data(), st.u.data(), st.assembled, st.exact.defects.data());
}

void exact_free_motion(const Model& m, State& st, double tolerance) {
  int64_t calls = 0;  // timed with the free motion it refines, not counted as another call
  ScopedStageTimer t{st.times.free_motion, calls};
  exact_solve(m, st, st.residual.data(), st.dx.data(), tolerance);
}

void exact_compliance(const Model& m, State& st, const TaskSpec& task, double tolerance) {
  int64_t calls = 0;
  ScopedStageTimer t{st.times.compliance, calls};
  const ConstraintSet& c = m.constraints;
  const int k = c.n_rows();
  const std::size_t nf = std::size_t(m.n_free);
  for (int i = 0; i < c.n_actuators(); ++i) {
    if (!actuator_is_unknown(m, i, task)) continue;
    const int col = c.actuator_row(i);
    const double* h = st.ht_free.data() + nf * col;
    double* z = st.exact.z.data() + nf * i;
    st.factor->solve_backward(st.y.data() + nf * col, z, 1);  // K^-1 h from compliance's L^-1 P h
    exact_solve(m, st, h, z, tolerance);
    for (int r = 0; r < k; ++r) {
      const double* hr = st.ht_free.data() + nf * r;
      double s = 0;
      for (std::size_t d = 0; d < nf; ++d) s += hr[d] * z[d];
      st.w[std::size_t(col) * k + r] = s;
    }
  }
}

}  // namespace tendril::step
