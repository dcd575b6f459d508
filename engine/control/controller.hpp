#pragma once
// The thesis's controller in sensor space (4.3, 4.8-4.15), on its own: the reference from the
// inverse model, the estimator (the model put into the measured lengths by forward kinematics,
// 3.28), J_sa from the estimator's compliance, the PI law v = -kp e - ki h and the allocation
// QP min |J_sa du - v|^2 within the actuator limits and the per-period variation, with
// conditional integration while the allocation saturates. It knows nothing of a plant: one
// call per period, measured lengths in, the next command out. `tendril control` drives it
// against a simulated plant; a real robot's program can drive it the same way.
#include <Eigen/Core>

#include <array>
#include <memory>
#include <vector>

#include "engine/model.hpp"
#include "engine/options.hpp"
#include "engine/state.hpp"
#include "solvers/qp.hpp"

namespace tendril {

struct ConstrainedResult;
/// One goal of a constrained task (converged mode) with the State's overrides: the controller's
/// and the simulated plant's unit of work.
ConstrainedResult solve_single_goal(const Model& m, State& st, TaskKind task);

struct ControllerSettings {
  double kp = 0.14, ki = 0.0003;         ///< per period
  ValueType input = ValueType::Force;     ///< what the commands are: force/pressure or displacement/volume growth
  std::vector<double> lo, hi;             ///< per actuator, the command's limits
  std::vector<double> max_variation;      ///< per actuator, the most a command may change in one period (empty: none)
};

/// The model's answer for one target of effector 0.
struct Reference {
  std::array<double, 3> target{};
  std::vector<double> desired;       ///< per sensor, the lengths at the model's answer
  std::vector<double> actuation;     ///< per actuator, the input there (the feedforward)
  std::array<double, 3> effector{};  ///< where the model's effector is
  bool reached = false;
  double goal_error = 0;
};

class SensorSpaceController {
 public:
  /// model: the scene with every actuator free (its inverse gives the references); estimator: the
  /// same body whose forward kinematics inverts the measured lengths (commonly epsilon 0).
  SensorSpaceController(std::shared_ptr<const Model> model, std::shared_ptr<const Model> estimator,
                        ControllerSettings settings);

  /// The inverse model's answer for a target (warm-started from the last one).
  Reference reference(const std::array<double, 3>& target);
  /// Switches to a target: the first one sets the command to its actuation, later ones add
  /// the change of the reference's actuation (feedforward); the feedback state carries on.
  void set_reference(const Reference& r);

  struct Step {
    std::vector<double> command;     ///< per actuator, for the next period
    std::array<double, 3> estimate{};  ///< the estimator's effector 0
    bool estimator_converged = false;
    bool saturated = false;           ///< a limit or variation bound was active (integration held)
    bool held = false;                ///< no usable J_sa (the estimator failed): command and integral held
    Eigen::VectorXd predicted;        ///< J_sa du: the sensor change the model predicts for the new command
  };
  /// One period: the measured lengths (one per sensor) in, the next command out.
  Step step(const std::vector<double>& measured);

  /// New gains; the command, the target and the estimator's state stay, the integral restarts.
  void set_gains(double kp, double ki) {
    s_.kp = kp;
    s_.ki = ki;
    h_.setZero();
  }

  const std::vector<double>& command() const { return u_; }
  const Reference& current() const { return ref_; }
  bool has_reference() const { return has_ref_; }
  const ControllerSettings& settings() const { return s_; }
  /// The integral state h (per sensor).
  const Eigen::VectorXd& integral() const { return h_; }

 private:
  std::shared_ptr<const Model> model_, estimator_;
  ControllerSettings s_;
  State ref_state_, est_state_;
  solvers::QpSolver qp_;
  Reference ref_;
  bool has_ref_ = false;
  std::vector<double> u_, du_;
  Eigen::VectorXd h_;
};

}  // namespace tendril
