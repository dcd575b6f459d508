#pragma once
// The tasks on a State: static, forward, inverse, forward kinematics and dynamic
// (docs/scene-format.md). A solve that does not converge is not an exception: its Result says
// what happened (converged(), status(), diverged()); Error is for bad input and broken invariants.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendril/model.hpp"

namespace tendril {
struct DynamicResult;
}  // namespace tendril

namespace tendril::api {

using ConstMatrixMap = Eigen::Map<const Eigen::MatrixXd>;

class Result;

/// One goal (converged mode), one step (steps mode) or one time step (dynamic) of a Result: views
/// into the Result, valid while it lives.
class Sample {
 public:
  Sample(const Sample&) = default;  // a handle: no move, which would leave an empty one
  Sample& operator=(const Sample&) = default;
  ConstRowsX3Map effector() const;  ///< n_effectors x 3, effector positions
  ConstRowsX3Map goals() const;     ///< n_effectors x 3, the goals it was solved for
  ConstVectorMap lambda() const;    ///< per actuator: tension or pressure
  ConstVectorMap delta() const;     ///< per actuator: cable shortening or volume growth
  ConstVectorMap measure() const;   ///< per actuator: cable length or cavity volume
  ConstVectorMap sensor() const;    ///< per sensor: length
  int iterations() const;
  double residual() const;  ///< relative force residual
  bool converged() const;
  bool reached() const;       ///< inverse: every controlled direction within goalTolerance
  double goal_error() const;  ///< inverse: the largest |position - goal| over controlled directions
  bool limits_active() const;
  double time() const;        ///< dynamic: the time at the end of the step (NaN otherwise)

 private:
  friend class Result;
  Sample(std::shared_ptr<const tendril::DynamicResult> r, int i) : r_(std::move(r)), i_(i) {}
  std::shared_ptr<const tendril::DynamicResult> r_;
  int i_;
};

class Result {
 public:
  Task task() const;
  Mode mode() const;
  bool converged() const;   ///< every goal (or the last step) within the tolerances
  bool completed() const;   ///< the mode did its job (false only when the iterations failed)
  bool diverged() const;    ///< a goal could not be followed: the State holds the last good answer
  double load_fraction() const;  ///< where a diverged goal stopped (1: reached)
  bool goals_reached() const;    ///< inverse: every goal reached
  bool qp_feasible() const;
  std::string status() const;    ///< the plain-words status line of `tendril run`
  int iterations() const;        ///< Newton iterations (linear solves) in all
  double residual() const;       ///< final relative force residual
  double energy() const;         ///< elastic energy at the end
  int n_samples() const;
  Sample sample(int i) const;
  Sample last() const;
  /// The compliance W = H K^-1 H^T of the last step (rows: 3 per effector, then one per actuator,
  /// then one per sensor): a view, k x k. Its blocks (thesis 3.16-3.19) are W_ea = W.block(0,
  /// 3 ne, 3 ne, na), W_aa = W.block(3 ne, 3 ne, na, na), W_sa = W.block(3 ne + na, 3 ne, ns, na).
  ConstMatrixMap compliance() const;
  Eigen::MatrixXd w_ea() const;  ///< copies of W's blocks; NaN of the block's shape when no step formed W
  Eigen::MatrixXd w_aa() const;
  Eigen::MatrixXd w_sa() const;
  int n_effectors() const { return ne_; }  ///< the model's counts, which size W's blocks
  int n_actuators() const { return na_; }
  int n_sensors() const { return ns_; }

  const tendril::DynamicResult& engine() const { return *r_; }
  // handles: copies share the result; there is no move, which would leave an empty handle
  Result(const Result&) = default;
  Result& operator=(const Result&) = default;
  explicit Result(std::shared_ptr<const tendril::DynamicResult> r, int ne, int na, int ns)
      : r_(std::move(r)), ne_(ne), na_(na), ns_(ns) {}

 private:
  std::shared_ptr<const tendril::DynamicResult> r_;
  int ne_ = 0, na_ = 0, ns_ = 0;
};

/// The scene's own task and mode (what `tendril run` solves), from the State's configuration.
Result solve(State& state);
/// A task and mode on any Model (a Model serves every task its constraints allow): one goal per
/// entry of the scene's trajectories, as `tendril run` does, with the State's inputs in place of
/// the values they replace.
Result solve(State& state, Task task, Mode mode = Mode::Converged);
/// The per-call tasks below solve one goal: the values given here, and the first entry of any
/// scene trajectory they do not replace (in steps mode: stepsPerGoal steps toward it, one real-time
/// step with the default). The inputs stay set on the State for later solves (State::clear_inputs).
///
/// Forward with imposed actuator values (one per actuator; NaN keeps the scene's).
Result solve_forward(State& state, const Eigen::Ref<const Eigen::VectorXd>& values, Mode mode = Mode::Converged);
/// Inverse toward effector goals (n_effectors x 3).
Result solve_inverse(State& state, const Eigen::Ref<const RowsX3>& goals, Mode mode = Mode::Converged);
/// Forward kinematics from measured sensor lengths (one per sensor).
Result solve_forward_kinematics(State& state, const Eigen::Ref<const Eigen::VectorXd>& lengths,
                                Mode mode = Mode::Converged);

/// The kinematic Jacobian W_ea W_aa^-1 (thesis 3.21) of the last constrained solve:
/// (3 n_effectors) x n_actuators. With contact, the touching contacts' rows are held (the Schur
/// complement of W over them: docs/contact.md). Usage error when no constrained solve has run on the State since
/// it was made, reset or given a displacement.
Eigen::MatrixXd kinematic_jacobian(State& state);

/// Writes what `tendril run` writes (result.json, displacements.csv, deformed.vtu,
/// trajectory.csv) for a scene file into out_dir and returns its status line.
std::string run_scene(const std::string& scene_path, const std::string& out_dir);

}  // namespace tendril::api
