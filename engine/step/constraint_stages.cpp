#include "engine/step/constraint_stages.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "engine/constraints/constraints.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"

namespace tendril::step {

namespace {

constexpr double kPi = 3.14159265358979323846;
using MatMap = Eigen::Map<Eigen::MatrixXd>;
using ConstMatMap = Eigen::Map<const Eigen::MatrixXd>;

// max_i sum_j |a_ij| of an n x n block in place (no temporaries: the qp stage allocates nothing)
double inf_norm(const MatMap& a) {
  double best = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    double s = 0;
    for (Eigen::Index j = 0; j < a.cols(); ++j) s += std::abs(a(i, j));
    best = std::max(best, s);
  }
  return best;
}

}  // namespace

const char* qp_outcome_name(const QpOutcome& q) { return q.ran ? solvers::qp_status_name(q.status) : "none"; }

bool actuator_is_unknown(const Model& m, int i, const TaskSpec& task) {
  const ValueType v = m.constraints.actuators[i].value_type;
  return v == ValueType::Displacement || (v == ValueType::Free && task.solves_for_free_actuators());
}

ConstraintForceNorms add_known_constraint_forces(const Model& m, State& st, const TaskSpec& task, bool keep_unknown) {
  const ConstraintSet& c = m.constraints;
  evaluate_constraints(m, st.u.data(), st.delta.data(), st.measure.data(), st.ht.data());
  Eigen::Map<Eigen::VectorXd> r(st.residual.data(), m.n_free);
  ConstMatMap ht(st.ht.data(), m.n_free, c.n_rows());
  // scratch until their own stages: dx holds H^T lambda_known, correction H^T lambda_unknown
  Eigen::Map<Eigen::VectorXd> known(st.dx.data(), m.n_free), unknown(st.correction.data(), m.n_free);
  known.setZero();
  unknown.setZero();
  for (std::size_t e = 0; e < c.effectors.size(); ++e)
    for (int a = 0; a < 3; ++a) {
      const double f = c.effectors[e].payload[a] * st.load_scale;
      if (f != 0) known += f * ht.col(3 * e + a);
    }
  for (int i = 0; i < c.n_actuators(); ++i) {
    if (actuator_is_unknown(m, i, task)) {
      unknown += st.lambda[i] * ht.col(c.actuator_row(i));
      st.lambda_base[i] = keep_unknown ? st.lambda[i] : 0.0;
    } else {
      st.lambda_base[i] = 0;
      st.lambda[i] = c.actuators[i].value_type == ValueType::Force ? st.imposed[i] : 0.0;
      known += st.lambda[i] * ht.col(c.actuator_row(i));
    }
  }
  // contact forces are unknown multipliers like a displacement-controlled cable's
  if (c.contact.any()) {
    contact::evaluate(m, st, st.u.data(), st.delta.data(), st.measure.data(), st.ht.data());
    auto& ct = st.contact;
    for (int r = 0; r < c.n_contact_rows(ct.n_assigned); ++r) {
      if (ct.lambda[r] != 0) unknown += ct.lambda[r] * ht.col(c.n_base_rows() + r);
      ct.lambda_base[r] = keep_unknown ? ct.lambda[r] : 0.0;
    }
  }
  r += known;
  ConstraintForceNorms n;
  n.h_lambda = (known + unknown).norm();
  n.residual_all = (r + unknown).norm();
  if (keep_unknown) r += unknown;
  return n;
}

void constraint_curvature(const Model& m, State& st, bool pressure) {
  if (!m.cable_stiffness && !m.pressure_stiffness) return;
  int64_t calls = 0;  // timed as assembly, not counted as another internal_forces call
  ScopedStageTimer t{st.times.internal_forces, calls};
  if (m.cable_stiffness) add_cable_curvature(m, st.u.data(), st.lambda.data(), st.values.data());
  if (m.pressure_stiffness && pressure) add_pressure_curvature(m, st.u.data(), st.lambda.data(), st.values.data());
}

TangentInertia tangent_inertia(const Model& m, State& st, const std::vector<double>& load_direction) {
  TangentInertia out;
  kernels::TangentSpec exact = m.tangent;
  exact.consistent = true;
  exact.project = false;
  const std::size_t nnz = st.values.size();
  std::vector<double> rest(nnz, 0.0), zero(st.u.size(), 0.0), y(m.n_free, 0.0), y0(m.n_free, 0.0);
  kernels::assemble_forces_tangent(m.elements(), m.coloring, kernels::ScatterMap{m.scatter.data()}, zero.data(), nullptr,
                                   m.n_nodes, nullptr, rest.data(), int64_t(nnz), exact);
  tangent(m, st, exact, Balance::Static);  // the limit point is the static balance's
  constraint_curvature(m, st, true);
  for (int i = 0; i < m.constraints.n_actuators(); ++i)
    if (st.lambda[i] != 0)
      switch (m.constraints.actuators[i].type) {
        case ActuatorType::Cable: out.complete &= m.cable_stiffness; break;
        case ActuatorType::Cavity: out.complete &= m.pressure_stiffness; break;
      }
  out.exact = solvers::ldlt_inertia(solvers::SymCsc{&m.pattern, st.values.data()}, load_direction.data(), y.data());
  const solvers::Inertia at_rest = solvers::ldlt_inertia(solvers::SymCsc{&m.pattern, rest.data()}, load_direction.data(), y0.data());
  double fy = 0, fy0 = 0;
  for (int32_t i = 0; i < m.n_free; ++i) fy += load_direction[i] * y[i], fy0 += load_direction[i] * y0[i];
  if (out.exact.factored && out.exact.zero == 0 && at_rest.factored && fy != 0) out.current_stiffness = fy0 / fy;
  return out;
}

void factorize_tangent(const Model& m, State& st, Balance balance, FactorReuse reuse) {
  kernels::TangentSpec projected = m.tangent;
  projected.project = true;
  // the ladder: the tangent as assembled, then projected elements, then without the pressure term;
  // only rungs that change the matrix are tried, and the last one's failure is thrown
  const int last =
      m.pressure_stiffness ? 2 : (m.tangent.consistent || m.has_hyperelastic()) && !m.tangent.project ? 1 : 0;
  for (int rung = 0;; ++rung) {
    if (rung == 1 && m.tangent.project) continue;  // already projected: rung 1 would repeat rung 0
    if (rung > 0) {
      ++st.tangent_fallbacks;
      tangent(m, st, projected, balance);
    }
    constraint_curvature(m, st, rung < 2);
    if (rung == last) {
      factorize(m, st, reuse);
      return;
    }
    try {
      factorize(m, st, reuse);
      return;
    } catch (const SolveError&) {
    }
  }
}

// The contact pairs for the step from x to x_free = x + dx (u_base receives x_free): a changed
// assignment invalidates the QP's warm start (its variables are the slots).
static void assign_contacts(const Model& m, State& st) {
  std::copy(st.u.begin(), st.u.end(), st.u_base.begin());
  for (int32_t i = 0; i < m.n_free; ++i) st.u_base[m.free_dofs[i]] += st.dx[i];
  contact::assign(m, st, st.u.data(), st.u_base.data());
  if (st.contact.changed) st.qp_warm = false;
}

void constraints(const Model& m, State& st, RowsAt at) {
  ScopedStageTimer t{st.times.constraints, st.times.n_constraints};
  const bool contacts = m.constraints.contact.any();
  if (contacts) assign_contacts(m, st);
  if (at == RowsAt::Current) {
    // the contact rows at x for the pairs just chosen
    if (contacts) contact::evaluate(m, st, st.u.data(), st.delta.data(), st.measure.data(), st.ht.data());
    const int k = m.constraints.n_rows();
    ConstMatMap ht(st.ht.data(), m.n_free, k);
    Eigen::Map<Eigen::VectorXd>(st.delta_free.data(), k) =
        Eigen::Map<const Eigen::VectorXd>(st.delta.data(), k) + ht.transpose() * Eigen::Map<const Eigen::VectorXd>(st.dx.data(), m.n_free);
    std::copy(st.ht.begin(), st.ht.end(), st.ht_free.begin());
    return;
  }
  // x_free = x + dx, evaluated without touching st.u
  if (!contacts) {
    std::copy(st.u.begin(), st.u.end(), st.u_base.begin());
    for (int32_t i = 0; i < m.n_free; ++i) st.u_base[m.free_dofs[i]] += st.dx[i];
  }
  evaluate_constraints(m, st.u_base.data(), st.delta_free.data(), st.measure_free.data(), st.ht_free.data());
  if (contacts) contact::evaluate(m, st, st.u_base.data(), st.delta_free.data(), st.measure_free.data(), st.ht_free.data());
}

void compliance(const Model& m, State& st) {
  ScopedStageTimer t{st.times.compliance, st.times.n_compliance};
  const int k = m.constraints.n_rows();
  // the rows in use: empty contact slots (zero rows) are neither solved nor multiplied
  const int used = m.constraints.n_base_rows() + m.constraints.n_contact_rows(st.contact.n_assigned);
  if (used == 0) return;
  st.factor->solve_forward(st.ht_free.data(), st.y.data(), used);
  ConstMatMap y(st.y.data(), m.n_free, used);
  MatMap(st.w.data(), k, k).topLeftCorner(used, used).noalias() = y.transpose() * y;
}

// The forward problem with an exact, nonsymmetric W_uu: the QP (on its symmetric part) chose
// which multipliers sit on a bound; the others solve the exact linearization W_ff x_f = -(c_f +
// W_fb x_b) in the change x from lambda_base (c = delta_free - value), by Gaussian elimination
// with partial pivoting (plain loops, no allocation once sized). Kept only when the answer stays
// within the bounds; otherwise the QP's answer stands.
static void exact_forward_multipliers(const Model& m, State& st, int n, const MatMap& a, const solvers::QpProblem& prob) {
  const ConstraintSet& c = m.constraints;
  auto& b = st.qp;
  const auto& bound = st.qp_solver->bound_state();
  b.free.clear();
  for (int p = 0; p < n; ++p)
    if (bound[p] == solvers::kQpFree) b.free.push_back(p);
  const int nf = int(b.free.size());
  if (nf == 0) return;
  b.lu.assign(std::size_t(nf) * nf, 0.0);
  b.rhs.assign(nf, 0.0);
  for (int i = 0; i < nf; ++i) {
    const int p = b.free[i];
    double r = -(st.delta_free[c.actuator_row(b.vars[p])] - st.imposed[b.vars[p]]);
    for (int s = 0; s < n; ++s)
      if (bound[s] != solvers::kQpFree) r -= a(p, s) * (b.x[s] - st.lambda_base[b.vars[s]]);
    b.rhs[i] = r;
    for (int j = 0; j < nf; ++j) b.lu[std::size_t(i) * nf + j] = a(p, b.free[j]);
  }
  for (int col = 0; col < nf; ++col) {  // row-major elimination with row swaps
    int piv = col;
    for (int i = col + 1; i < nf; ++i)
      if (std::abs(b.lu[std::size_t(i) * nf + col]) > std::abs(b.lu[std::size_t(piv) * nf + col])) piv = i;
    if (!(std::abs(b.lu[std::size_t(piv) * nf + col]) > 0)) return;
    if (piv != col) {
      for (int j = 0; j < nf; ++j) std::swap(b.lu[std::size_t(piv) * nf + j], b.lu[std::size_t(col) * nf + j]);
      std::swap(b.rhs[piv], b.rhs[col]);
    }
    for (int i = col + 1; i < nf; ++i) {
      const double f = b.lu[std::size_t(i) * nf + col] / b.lu[std::size_t(col) * nf + col];
      for (int j = col; j < nf; ++j) b.lu[std::size_t(i) * nf + j] -= f * b.lu[std::size_t(col) * nf + j];
      b.rhs[i] -= f * b.rhs[col];
    }
  }
  for (int i = nf - 1; i >= 0; --i) {
    double v = b.rhs[i];
    for (int j = i + 1; j < nf; ++j) v -= b.lu[std::size_t(i) * nf + j] * b.rhs[j];
    b.rhs[i] = v / b.lu[std::size_t(i) * nf + i];
  }
  for (int i = 0; i < nf; ++i) {
    const double y = st.lambda_base[b.vars[b.free[i]]] + b.rhs[i];
    if (!std::isfinite(y) || y < prob.lb[b.free[i]] || y > prob.ub[b.free[i]]) return;
  }
  for (int i = 0; i < nf; ++i) b.x[b.free[i]] = st.lambda_base[b.vars[b.free[i]]] + b.rhs[i];
}

// Coulomb friction in the forward QP (docs/contact.md, "Friction"): a fixed point on the friction
// bound. With each frictional contact's bound fixed at b_i = mu lambda_n^k, the normal force of
// the pass before (Tresca), the contact and cable forces minimize 1/2 l^T W l + l^T (delta_free -
// value) with each tangential force in the polygon of ContactModel::friction_facets sides
// circumscribed to the disc |lambda_t| <= b_i (sides normal to t1 and t2 are the variables'
// bounds, the others rows of the QP). The QP is convex and its answer sticks (slip 0) inside the
// polygon and slides on a side, against the slip along that side's normal (maximal dissipation).
// Passes update b_i until it settles (kFrictionTolerance, relative; about ten passes; after
// kFrictionPlainPasses, half way each pass). The
// effective coefficient lies between mu (a side's normal) and mu / cos(pi / facets) (a corner).
// kFrictionPasses passes at most; a QP left unsettled is counted
// (State::Contact::friction_unsettled).
constexpr int kFrictionPasses = 100;
constexpr int kFrictionPlainPasses = 20;  // then the bounds move half way each pass
constexpr double kFrictionTolerance = 1e-10;

// Every assigned slot's node has its three DOFs free and no other slot, and no slot is a
// self-contact one (so that the contact rows have independent H columns).
bool unique_contact_nodes(const Model& m, State& st) {
  const auto& ct = st.contact;
  for (int j = 0; j < ct.n_assigned; ++j) {
    // a self-contact row also acts on the nodes of the triangle it faces: its H columns may repeat
    if (m.constraints.contact.obstacles[std::size_t(ct.obstacle[j])].self) return false;
    const int32_t nd = ct.node[j];
    for (int a = 0; a < 3; ++a)
      if (m.free_index[3 * std::size_t(nd) + a] < 0) return false;
    for (int k = 0; k < j; ++k)
      if (ct.node[k] == nd) return false;
  }
  return true;
}

template <class Solve>
solvers::QpResult friction_passes(const Model& m, State& st, solvers::QpProblem& prob, int n, Solve&& solve_all) {
  const ConstraintSet& c = m.constraints;
  const int na = c.n_actuators();
  auto& b = st.qp;
  auto& ct = st.contact;
  const int nfr = int(b.fvars.size()) / 3;
  auto mu_of = [&](int i) { return c.contact.obstacles[ct.obstacle[(b.vars[b.fvars[3 * i]] - na) / 3]].friction; };
  double scale = 0;
  for (int p = 0; p < n; ++p) scale = std::max(scale, std::abs(b.x[p]));
  b.fbound.assign(nfr, 0.0);
  for (int i = 0; i < nfr; ++i) b.fbound[i] = mu_of(i) * std::max(0.0, b.x[b.fvars[3 * i]]);
  // the polygon's other sides: facets / 2 - 2 two-sided rows per contact, at angles k pi / (facets / 2)
  const int half = c.contact.friction_facets / 2, per = half - 2;
  // the polygon's rows, for the contacts that press (b_i > 0) only: the others' bounds are 0. They
  // are rebuilt when that set changes (and the QP then starts cold, its (n, m) changed).
  b.fwith.assign(nfr, 0);
  int rows = 0;
  auto build_rows = [&] {
    rows = 0;
    for (int i = 0; i < nfr; ++i) rows += (b.fwith[i] = b.fbound[i] > 0) ? per : 0;
    b.cut_a.assign(std::size_t(rows) * n, 0.0);
    b.cut_lo.assign(rows, 0.0);
    b.cut_hi.assign(rows, 0.0);
    int r = 0;
    for (int i = 0; i < nfr; ++i) {
      if (!b.fwith[i]) continue;
      for (int k = 1; k < half; ++k) {
        if (2 * k == half) continue;  // 90 degrees: the bound on t2
        const double th = kPi * k / half;
        b.cut_a[std::size_t(b.fvars[3 * i + 1]) * rows + r] = std::cos(th);
        b.cut_a[std::size_t(b.fvars[3 * i + 2]) * rows + r] = std::sin(th);
        ++r;
      }
    }
    prob.m = rows;
    prob.a = rows ? b.cut_a.data() : nullptr;
    prob.a_lo = rows ? b.cut_lo.data() : nullptr;
    prob.a_hi = rows ? b.cut_hi.data() : nullptr;
  };
  const solvers::QpProblem outer = prob;
  // the forward problem's Q is positive definite, its minimizer unique, when every contact's node
  // has all three DOFs free and one slot only (then the least-norm refinement has no choice to make
  // and only cycles on weakly active bounds); otherwise the refinement stays on
  prob.least_norm = !unique_contact_nodes(m, st);
  build_rows();
  double* lb = const_cast<double*>(prob.lb);
  double* ub = const_cast<double*>(prob.ub);
  solvers::QpResult res;
  bool settled = false;
  bool warm = st.qp_warm;  // the solver drops its working set itself when (n, m) changed
  for (int pass = 0; pass < kFrictionPasses && !settled; ++pass) {
    bool changed = false;
    for (int i = 0; i < nfr; ++i) changed |= (b.fbound[i] > 0) != (b.fwith[i] != 0);
    if (changed) build_rows(), warm = false;
    int r = 0;
    for (int i = 0; i < nfr; ++i) {
      for (int k = 1; k <= 2; ++k) lb[b.fvars[3 * i + k]] = -b.fbound[i], ub[b.fvars[3 * i + k]] = b.fbound[i];
      if (b.fwith[i])
        for (int e = 0; e < per; ++e, ++r) b.cut_lo[r] = -b.fbound[i], b.cut_hi[r] = b.fbound[i];
    }
    res = solve_all(warm);
    warm = true;
    settled = true;
    for (int p = 0; p < n; ++p) scale = std::max(scale, std::abs(b.x[p]));
    const double tiny = 1e-14 * std::max(scale, 1e-300);
    for (int i = 0; i < nfr; ++i) {
      const double fb = mu_of(i) * std::max(0.0, b.x[b.fvars[3 * i]]);
      if (std::abs(fb - b.fbound[i]) > kFrictionTolerance * b.fbound[i] + tiny) settled = false;
      // after 20 passes, half steps: where the tip sticks the plain update cycles (a node's
      // bound from a pass where it pressed, applied in one where it lifts off); measured on the
      // Finger at 12 mm: mu 5 settled in 13 iterations (it had not settled in 18), mu 20 takes 20
      // iterations instead of 211
      b.fbound[i] = pass < kFrictionPlainPasses ? fb : 0.5 * (fb + b.fbound[i]);
    }
  }
  prob.m = outer.m;
  prob.a = outer.a;
  prob.a_lo = outer.a_lo;
  prob.a_hi = outer.a_hi;
  prob.least_norm = outer.least_norm;
  if (!settled) ++ct.friction_unsettled;
  ct.friction_settled = settled;
  return res;
}

// The widest gap (relative to the body size) that the inverse QP's complementarity passes may close
// in one step: 0.5% (a quarter of the default activation distance).
constexpr double kCloseReach = 0.005;

QpOutcome qp(const Model& m, State& st, const TaskSpec& task, bool step_limits, Jacobian jac) {
  const bool symmetric_w = jac == Jacobian::Tangent;
  ScopedStageTimer t{st.times.qp, st.times.n_qp};
  const ConstraintSet& c = m.constraints;
  const int k = c.n_rows();
  const int na = c.n_actuators();
  ConstMatMap w(st.w.data(), k, k);
  auto& b = st.qp;
  auto& ct = st.contact;
  // the QP's variables: the unknown actuators (index i < na) and then the contact rows of the
  // assigned slots (index na + the row's offset from the base rows): each slot's normal force
  // (bounds [0, inf), gap row >= 0) and, on an obstacle with friction, its two tangential forces
  b.vars.clear();
  b.fvars.clear();
  for (int i = 0; i < na; ++i)
    if (actuator_is_unknown(m, i, task)) b.vars.push_back(i);
  const int n_act = int(b.vars.size());
  const int rps = c.contact.rows_per_slot;
  for (int j = 0; j < ct.n_assigned; ++j) {
    b.vars.push_back(na + rps * j);
    if (rps == 3 && c.contact.obstacles[ct.obstacle[j]].friction > 0) {
      b.fvars.push_back(int(b.vars.size()) - 1);
      for (int k = 1; k <= 2; ++k) b.fvars.push_back(int(b.vars.size())), b.vars.push_back(na + rps * j + k);
    }
  }
  const int n = int(b.vars.size());
  const int n_fric = int(b.fvars.size()) / 3;
  // friction is solved as the forward problem's minimization (friction_passes); the inverse QP's
  // tangential forces would serve the goal instead (scenes refuse it at load; the C++ API here)
  if (n_fric > 0 && task.solves_for_free_actuators())
    throw InputError("friction (an obstacle's friction > 0) is not yet available in an inverse or forward-kinematics "
                     "solve (docs/contact.md); solve this Model's scene as static, forward or dynamic");
  auto row_of = [&](int v) { return v < na ? c.actuator_row(v) : c.n_base_rows() + (v - na); };
  auto is_normal = [&](int v) { return v >= na && (v - na) % rps == 0; };
  auto base_of = [&](int v) { return v < na ? st.lambda_base[v] : ct.lambda_base[v - na]; };
  auto lambda_of = [&](int v) -> double& { return v < na ? st.lambda[v] : ct.lambda[v - na]; };
  auto imposed_of = [&](int v) { return v < na ? st.imposed[v] : 0.0; };  // a contact's gap target is 0
  QpOutcome out;
  std::fill(st.active_limit.begin(), st.active_limit.end(), int8_t(ActiveLimit::None));
  if (n == 0) return out;
  // forward_kinematics (3.28) is the inverse problem with sensor lengths as the tracked rows
  const bool inverse = task.solves_for_free_actuators();
  const bool track_sensors = task.task == TaskKind::ForwardKinematics;

  // inverse: rows keep each free actuator's delta within its limits, make a
  // displacement-controlled actuator's delta equal its value, and keep each contact's gap >= 0.
  // forward: no rows; the displacement-controlled multipliers and the contact forces minimize
  // 1/2 l^T W_uu l - l^T (value - delta_free) over their bounds, whose KKT conditions say
  // delta = value where the cable pulls and delta >= value where it went slack at lambda =
  // minForce; for a contact (value 0, lambda >= 0) they are the LCP g = g_free + W l >= 0,
  // l >= 0, g l = 0.
  b.q.assign(std::size_t(n) * n, 0.0);
  b.c.assign(n, 0.0);
  b.lb.assign(n, 0.0);
  b.ub.assign(n, 0.0);
  b.a.assign(std::size_t(n) * n, 0.0);
  b.a_lo.assign(n, 0.0);
  b.a_hi.assign(n, 0.0);
  b.tight.assign(n, 0);
  MatMap q(b.q.data(), n, n), a(b.a.data(), n, n);
  Eigen::Map<Eigen::VectorXd> cv(b.c.data(), n);
  for (int p = 0; p < n; ++p) {
    const int rp = row_of(b.vars[p]);
    for (int s = 0; s < n; ++s) a(p, s) = w(rp, row_of(b.vars[s]));
    if (p >= n_act) {  // a contact: lambda >= 0, gap >= 0; a tangential force: set by the friction passes
      const bool normal = is_normal(b.vars[p]);
      b.lb[p] = normal ? 0 : -INFINITY;
      b.ub[p] = INFINITY;
      b.a_lo[p] = normal ? -st.delta_free[rp] : -INFINITY;
      b.a_hi[p] = INFINITY;
      continue;
    }
    const ActuatorModel& d = c.actuators[b.vars[p]];
    double lo = d.min_force, hi = d.max_force;
    if (step_limits && !st.lambda_prev.empty() && std::isfinite(d.max_force_variation)) {
      lo = std::max(lo, st.lambda_prev[b.vars[p]] - d.max_force_variation);
      hi = std::min(hi, st.lambda_prev[b.vars[p]] + d.max_force_variation);
    }
    double dlo = d.min_delta, dhi = d.max_delta;
    if (step_limits && std::isfinite(d.max_delta_variation)) {
      dlo = std::max(dlo, st.delta_prev[b.vars[p]] - d.max_delta_variation);
      dhi = std::min(dhi, st.delta_prev[b.vars[p]] + d.max_delta_variation);
    }
    b.tight[p] = uint8_t((lo > d.min_force ? 1 : 0) | (hi < d.max_force ? 2 : 0) | (dlo > d.min_delta ? 4 : 0) |
                         (dhi < d.max_delta ? 8 : 0));
    // the converged iteration's trust region on the multipliers (constrained_task's converge):
    // bits 16 and 32 where it is the tighter bound (an iteration's step bound, not a limit)
    if (!st.lambda_trust.empty() && std::isfinite(st.lambda_trust[b.vars[p]])) {
      const double prev = st.lambda_prev[b.vars[p]], radius = st.lambda_trust[b.vars[p]];
      if (prev - radius <= hi && prev + radius >= lo) {
        if (prev - radius > lo) lo = prev - radius, b.tight[p] |= 16;
        if (prev + radius < hi) hi = prev + radius, b.tight[p] |= 32;
      }
    }
    b.lb[p] = lo;  // bounds on the multiplier itself (see the change of variables below)
    b.ub[p] = hi;
    b.a_lo[p] = dlo - st.delta_free[rp];
    b.a_hi[p] = dhi - st.delta_free[rp];
  }
  if (inverse) {
    for (int p = 0; p < n_act; ++p)
      if (c.actuators[b.vars[p]].value_type == ValueType::Displacement)
        b.a_lo[p] = b.a_hi[p] = st.imposed[b.vars[p]] - st.delta_free[c.actuator_row(b.vars[p])];
    // min 1/2 |W_tu lambda + (delta_t_free - target)|^2 over the tracked rows t: the used
    // effector directions (inverse) or the sensors with a measured length (forward kinematics)
    auto track = [&](int row, double target) {
      const double off = st.delta_free[row] - target;
      for (int p = 0; p < n; ++p) {
        const double wp = w(row, row_of(b.vars[p]));
        cv[p] += wp * off;
        for (int s = 0; s < n; ++s) q(p, s) += wp * w(row, row_of(b.vars[s]));
      }
    };
    if (track_sensors) {
      for (std::size_t i = 0; i < c.sensors.size(); ++i)
        if (!std::isnan(st.sensor_targets[i])) track(c.sensor_row(int(i)), st.sensor_targets[i]);
    } else {
      for (std::size_t e = 0; e < c.effectors.size(); ++e)
        for (int ax = 0; ax < 3; ++ax)
          if (c.effectors[e].use[ax]) track(3 * int(e) + ax, st.goals[e][ax]);
    }
    if (m.options.epsilon > 0) {
      const auto& waa = a;  // the rows' matrix is W_uu
      const double scale = m.options.epsilon_trace_scaling ? q.trace() / std::max(waa.trace(), 1e-300)
                                                         : inf_norm(q) / std::max(inf_norm(waa), 1e-300);
      // a scene with no used effector direction has q = 0: fall back on the plain weight
      const double eps = m.options.epsilon * (scale > 0 ? scale : 1.0);
      if (symmetric_w) {
        q += eps * waa;
        // the energy term is on the total multiplier base + change
        for (int p = 0; p < n; ++p)
          for (int s = 0; s < n; ++s) cv[p] += eps * waa(p, s) * base_of(b.vars[s]);
      } else {
        // lambda^T W lambda sees only the symmetric part of an exact (nonsymmetric) W
        for (int p = 0; p < n; ++p)
          for (int s = 0; s < n; ++s) {
            const double ws = 0.5 * (waa(p, s) + waa(s, p));
            q(p, s) += eps * ws;
            cv[p] += eps * ws * base_of(b.vars[s]);
          }
      }
    }
  } else {
    if (symmetric_w)
      q = a;
    else
      for (int p = 0; p < n; ++p)
        for (int s = 0; s < n; ++s) q(p, s) = 0.5 * (a(p, s) + a(s, p));
    for (int p = 0; p < n; ++p) cv[p] = st.delta_free[row_of(b.vars[p])] - imposed_of(b.vars[p]);
  }
  // The problem above is in the change x of the unknown multipliers from lambda_base. Solve it
  // in the multipliers themselves, y = lambda_base + x: bounds lo..hi, c - Q base, rows shifted
  // by A base. The same minimizers, but the solver's least-norm choice among them (epsilon = 0
  // with redundant actuators) is then the least-norm multiplier vector, whatever path (previous
  // goal, chain predictor) led to lambda_base.
  b.x.resize(n);
  for (int p = 0; p < n; ++p) {
    double qb = 0, ab = 0;
    for (int s2 = 0; s2 < n; ++s2) {
      qb += q(p, s2) * base_of(b.vars[s2]);
      ab += a(p, s2) * base_of(b.vars[s2]);
    }
    cv[p] -= qb;
    b.a_lo[p] += ab;
    b.a_hi[p] += ab;
    b.x[p] = lambda_of(b.vars[p]);
  }
  solvers::QpProblem prob;
  prob.n = n;
  prob.m = inverse ? n : 0;
  prob.q = b.q.data();
  prob.c = b.c.data();
  prob.lb = b.lb.data();
  prob.ub = b.ub.data();
  prob.a = b.a.data();
  prob.a_lo = b.a_lo.data();
  prob.a_hi = b.a_hi.data();
  if (!st.qp_solver) st.qp_solver = std::make_unique<solvers::QpSolver>();
  // One solve, and in the inverse problem the complementarity passes of the contacts' normal rows.
  auto solve_all = [&](bool warm) {
    solvers::QpResult res = st.qp_solver->solve(prob, b.x.data(), warm);
    if (inverse && n > n_act) {
      auto& viol = b.free;  // scratch: the violating contacts of this pass
      auto& start_copy = b.lu;  // scratch: the answer before the pass
      b.rhs.assign(b.x.begin(), b.x.end());  // scratch: the answer of the pass's first branch
      for (int pass = 0; pass < n - n_act &&
                         (res.status == solvers::QpStatus::Optimal || res.status == solvers::QpStatus::NotLeastNorm);
           ++pass) {
        double lambda_max = 0;
        for (int p = n_act; p < n; ++p)
          if (is_normal(b.vars[p])) lambda_max = std::max(lambda_max, b.x[p]);
        viol.clear();
        bool far = false;  // some violator's gap is too wide to close in one linearized step
        for (int p = n_act; p < n; ++p) {
          if (!is_normal(b.vars[p]) || !(b.x[p] > 1e-9 * lambda_max) || b.ub[p] == 0 || b.a_hi[p] == b.a_lo[p]) continue;
          double gap = -b.a_lo[p];  // the gap at y: (A y)_p - a_lo_p
          for (int s = 0; s < n; ++s) gap += a(p, s) * b.x[s];
          if (gap > c.contact.tolerance) viol.push_back(p), far |= gap > kCloseReach * m.length_scale;
        }
        if (viol.empty()) break;
        start_copy.assign(b.x.begin(), b.x.end());
        b.rhs.assign(b.x.begin(), b.x.end());
        // branch 1: released
        for (int p : viol) b.ub[p] = 0, b.rhs[p] = 0;
        const solvers::QpResult released = st.qp_solver->solve(prob, b.rhs.data(), false);
        for (int p : viol) b.ub[p] = INFINITY;
        // branch 2: closed (only where every gap is narrow: closing a wide one trusts the
        // linearization far beyond this step, measured: the Finger's inverse then ran away)
        for (int p : viol) b.a_hi[p] = b.a_lo[p];
        solvers::QpResult closed;
        closed.status = solvers::QpStatus::Infeasible;
        if (!far) closed = st.qp_solver->solve(prob, b.x.data(), false);
        // a minimizer is an answer (NotLeastNorm too); neither: the answer before this pass stands
        auto good = [](const solvers::QpResult& q) {
          return q.status == solvers::QpStatus::Optimal || q.status == solvers::QpStatus::NotLeastNorm;
        };
        const bool take_closed = good(closed) && (!good(released) || closed.objective < released.objective);
        if (take_closed) {
          res = closed;
        } else if (good(released)) {
          for (int p : viol) b.a_hi[p] = INFINITY, b.ub[p] = 0;
          std::copy(b.rhs.begin(), b.rhs.end(), b.x.begin());
          res = st.qp_solver->solve(prob, b.x.data(), true);  // the released branch again: its active set for below
        } else {
          for (int p : viol) b.a_hi[p] = INFINITY;
          std::copy(start_copy.begin(), start_copy.end(), b.x.begin());
          res = st.qp_solver->solve(prob, b.x.data(), true);
          break;
        }
      }
    }
    return res;
  };
  solvers::QpResult res;
  if (n_fric == 0) {
    res = solve_all(st.qp_warm);
    st.contact.friction_settled = true;  // no frictional contact in this solve: nothing to settle
  } else {
    res = friction_passes(m, st, prob, n, solve_all);
  }
  st.qp_warm = true;
  // the exact forward multipliers need the QP's active set: only from an optimal answer
  // (never with contacts: Model::exact_jacobian is off there)
  if (!symmetric_w && !inverse && res.status == solvers::QpStatus::Optimal) exact_forward_multipliers(m, st, n, a, prob);
  for (int p = 0; p < n; ++p) lambda_of(b.vars[p]) = b.x[p];
  out.ran = true;
  out.status = res.status;
  out.solved = res.status == solvers::QpStatus::Optimal;
  // which limit holds each variable: a bound (force) or, in the inverse problem, a row
  // (displacement; an imposed displacement's equality row is not a limit); a variation limit
  // where it was the tighter one
  const auto& bound = st.qp_solver->bound_state();
  const auto& row = st.qp_solver->row_state();
  for (int p = 0; p < n_act; ++p) {
    const int i = b.vars[p];
    const ActuatorModel& d = c.actuators[i];
    ActiveLimit l = ActiveLimit::None;
    const bool at_lower = bound[p] == solvers::kQpLower || bound[p] == solvers::kQpEquality;
    if ((at_lower && (b.tight[p] & 16)) || (bound[p] == solvers::kQpUpper && (b.tight[p] & 32)))
      out.trust_bound = true;  // held by the trust region: no limit
    else if (at_lower)
      l = b.tight[p] & 1 ? ActiveLimit::ForceVariation : ActiveLimit::MinForce;
    else if (bound[p] == solvers::kQpUpper)
      l = b.tight[p] & 2 ? ActiveLimit::ForceVariation : ActiveLimit::MaxForce;
    else if (p < prob.m && d.value_type != ValueType::Displacement) {
      if (row[p] == solvers::kQpLower)
        l = b.tight[p] & 4 ? ActiveLimit::DeltaVariation : ActiveLimit::MinDelta;
      else if (row[p] == solvers::kQpUpper)
        l = b.tight[p] & 8 ? ActiveLimit::DeltaVariation : ActiveLimit::MaxDelta;
    }
    st.active_limit[i] = int8_t(l);
    out.limits_active |= l != ActiveLimit::None;
  }
  out.violation = res.violation;
  out.iterations = res.iterations;
  return out;
}

void correction(const Model& m, State& st, const TaskSpec& task, Jacobian jac) {
  ScopedStageTimer t{st.times.correction, st.times.n_correction};
  const ConstraintSet& c = m.constraints;
  Eigen::Map<Eigen::VectorXd> v(st.correction.data(), m.n_free);
  v.setZero();
  if (jac == Jacobian::Exact) {
    ConstMatMap z(st.exact.z.data(), m.n_free, c.n_actuators());
    for (int i = 0; i < c.n_actuators(); ++i)
      if (actuator_is_unknown(m, i, task) && st.lambda[i] != st.lambda_base[i]) v += (st.lambda[i] - st.lambda_base[i]) * z.col(i);
    for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] += st.dx[i] + st.correction[i];
    return;
  }
  ConstMatMap y(st.y.data(), m.n_free, c.n_rows());
  for (int i = 0; i < c.n_actuators(); ++i)
    if (actuator_is_unknown(m, i, task) && st.lambda[i] != st.lambda_base[i])
      v += (st.lambda[i] - st.lambda_base[i]) * y.col(c.actuator_row(i));
  const auto& ct = st.contact;
  for (int r = 0; r < c.n_contact_rows(ct.n_assigned); ++r)
    if (ct.lambda[r] != ct.lambda_base[r]) v += (ct.lambda[r] - ct.lambda_base[r]) * y.col(c.n_base_rows() + r);
  st.factor->solve_backward(st.correction.data(), st.correction.data(), 1);
  for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] += st.dx[i] + st.correction[i];
}

}  // namespace tendril::step
