#include "engine/control/controller.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/error.hpp"
#include "engine/tasks/constrained_task.hpp"

namespace tendril {

ConstrainedResult solve_single_goal(const Model& m, State& st, TaskKind task) {
  TaskSpec spec{task, StaticMode::Converged};
  spec.single_goal = true;
  return solve_constrained(m, st, spec);
}

SensorSpaceController::SensorSpaceController(std::shared_ptr<const Model> model, std::shared_ptr<const Model> estimator,
                                             ControllerSettings settings)
    : model_(std::move(model)), estimator_(std::move(estimator)), s_(std::move(settings)),
      ref_state_(model_->make_state()), est_state_(estimator_->make_state()) {
  const int na = model_->constraints.n_actuators(), ns = int(model_->constraints.sensors.size());
  if (model_->constraints.effectors.empty() || ns == 0 || na == 0)
    throw InputError("the controller needs an effector, sensors and actuators");
  if (int(s_.lo.size()) != na || int(s_.hi.size()) != na || (!s_.max_variation.empty() && int(s_.max_variation.size()) != na))
    throw std::invalid_argument("SensorSpaceController: limits of the wrong size");
  ref_state_.goal_override.assign(model_->constraints.effectors.size(), {NAN, NAN, NAN});
  u_.assign(na, 0.0);
  h_ = Eigen::VectorXd::Zero(ns);
}

Reference SensorSpaceController::reference(const std::array<double, 3>& target) {
  ref_state_.goal_override[0] = target;
  const ConstrainedResult r = solve_single_goal(*model_, ref_state_, TaskKind::Inverse);
  if (r.samples.empty()) throw SolveError("the inverse model failed for a target: " + r.status);
  const ConstraintSample& smp = r.samples.back();
  Reference ref;
  ref.target = target;
  ref.desired = smp.sensor;
  ref.actuation = s_.input == ValueType::Force ? smp.lambda : smp.delta;
  ref.effector = smp.effector[0];
  ref.reached = smp.reached;
  ref.goal_error = smp.goal_error;
  return ref;
}

void SensorSpaceController::set_reference(const Reference& r) {
  for (std::size_t i = 0; i < u_.size(); ++i) {
    u_[i] = has_ref_ ? u_[i] + r.actuation[i] - ref_.actuation[i] : r.actuation[i];
    u_[i] = std::clamp(u_[i], s_.lo[i], s_.hi[i]);
  }
  ref_ = r;
  has_ref_ = true;
}

SensorSpaceController::Step SensorSpaceController::step(const std::vector<double>& measured) {
  if (!has_ref_) throw std::logic_error("SensorSpaceController::step before set_reference");
  const int ne = int(model_->constraints.effectors.size()), na = int(u_.size()), ns = int(h_.size());
  if (int(measured.size()) != ns) throw std::invalid_argument("SensorSpaceController::step: one length per sensor");
  Step out;
  // the estimator: the model put into the measured lengths
  for (int i = 0; i < ns; ++i) est_state_.sensor_override[i] = measured[i];
  const ConstrainedResult e = solve_single_goal(*estimator_, est_state_, TaskKind::ForwardKinematics);
  out.estimator_converged = e.converged && !e.samples.empty();
  out.estimate = e.samples.empty() ? std::array<double, 3>{NAN, NAN, NAN} : e.samples.back().effector[0];
  // J_sa at the estimator's state: sensor motion per unit of the input
  const int k3 = 3 * ne, kdim = k3 + na + ns;
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(ns, na);
  if (int(e.w.size()) == kdim * kdim) {
    const Eigen::Map<const Eigen::MatrixXd> w(e.w.data(), kdim, kdim);
    const Eigen::MatrixXd wsa = w.block(k3 + na, k3, ns, na);
    j = s_.input == ValueType::Force
            ? wsa
            : Eigen::MatrixXd(wsa * w.block(k3, k3, na, na).completeOrthogonalDecomposition().pseudoInverse());
  }
  if (!out.estimator_converged || j.isZero(0.0)) {  // no Jacobian to allocate with: hold everything
    out.held = true;
    out.predicted = Eigen::VectorXd::Zero(ns);
    out.command = u_;
    return out;
  }
  // PI in sensor space (4.8-4.12)
  Eigen::VectorXd err(ns);
  for (int i = 0; i < ns; ++i) err[i] = measured[i] - ref_.desired[i];
  const Eigen::VectorXd v = -s_.kp * err - s_.ki * h_;
  // allocation (4.13-4.15): min |J du - v|^2 + mu |du|^2 within the limits and variation bounds
  Eigen::MatrixXd q = j.transpose() * j;
  const double mu = 1e-10 * std::max(q.trace() / na, 1e-300);
  q.diagonal().array() += mu;
  const Eigen::VectorXd c = -j.transpose() * v;
  std::vector<double> lb(na), ub(na);
  for (int i = 0; i < na; ++i) {
    const double var = s_.max_variation.empty() ? INFINITY : s_.max_variation[i];
    lb[i] = std::max(s_.lo[i] - u_[i], -var);
    ub[i] = std::min(s_.hi[i] - u_[i], var);
    if (lb[i] > ub[i]) lb[i] = ub[i] = 0;  // (u is kept within the limits, so lb <= 0 <= ub)
  }
  solvers::QpProblem p;
  p.n = na;
  p.q = q.data();
  p.c = c.data();
  p.lb = lb.data();
  p.ub = ub.data();
  du_.assign(na, 0.0);
  qp_.solve(p, du_.data(), false);
  for (int i = 0; i < na; ++i) out.saturated = out.saturated || qp_.bound_state()[i] != solvers::kQpFree;
  if (!out.saturated) h_ += err;  // conditional integration: no windup while the allocation saturates
  for (int i = 0; i < na; ++i) u_[i] += du_[i];
  out.predicted = j * Eigen::Map<const Eigen::VectorXd>(du_.data(), na);
  out.command = u_;
  return out;
}

}  // namespace tendril
