#pragma once
// The closed loop of thesis chapter 4 in simulation (docs/control.md): a plant (the scene with
// `control.plant`'s differences: stiffness, payload, sensor quantization and noise, actuator dead
// zone and lag, a disturbance from a given period) driven by
//   feedforward: the inverse model's actuation for each target, open loop (4.2);
//   closed loop: the same feedforward plus a PI law in sensor space (4.8-4.12) whose correction
//     v is allocated to the actuators by a QP (4.13-4.15) through the Jacobian J_sa of an
//     estimator simulation, the model put into the measured sensor lengths by forward
//     kinematics (3.28) every period. Conditional integration (anti-windup) when the allocation
//     saturates.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "engine/control/controller.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

/// One control period of one controller.
struct ControlRow {
  int period = 0;
  double time = 0;
  int target_index = 0;
  std::array<double, 3> target{};
  std::array<double, 3> effector{};   ///< the plant's effector 0
  std::array<double, 3> estimate{};   ///< the estimator's (closed loop; the model's answer for feedforward)
  double error = 0;                   ///< |effector - target| over the effector's controlled directions
  std::vector<double> desired;        ///< per sensor, the reference lengths
  std::vector<double> measured;       ///< per sensor, quantized and noisy
  std::vector<double> command;        ///< per actuator, what the controller sent
  std::vector<double> applied;        ///< per actuator, what the plant's actuators did (dead zone, lag, limits)
  double inversion_ratio = NAN;       ///< ||ds - v|| / ||v|| (4.19, 4.27), closed loop, where v is above the resolution
  bool saturated = false;             ///< the allocation hit a limit (integration held)
  bool plant_converged = true;
};

struct ControllerSummary {
  std::string name;
  double max_error = 0, rms_error = 0;     ///< effector error over all periods
  double final_error = 0;                  ///< at the last period
  double steady_state_error = 0;           ///< the largest error at the end of a target's periods
  double steady_sensor_error = 0;          ///< the largest |measured - desired| at the end of a target's periods
  double settling_time = 0;                ///< s: the longest time for the error to stay within 5% of its step (or the steady state + resolution); the first step starts at rest
  double overshoot = 0;                    ///< the largest overshoot past a target along the step, relative to the step
  int saturated_periods = 0;
  int ratio_above_gamma = 0;               ///< periods whose inversion ratio exceeds the certified gamma
  int plant_failures = 0;
};

struct ControlOutcome {
  std::vector<std::string> sensors, actuators;
  std::vector<ControlRow> feedforward, closed_loop;
  ControllerSummary ff_summary, cl_summary;
  double max_gamma = 0;  ///< robustness_bound(kp, ki)
  std::string status;
};

/// The controller's models and settings for a scene with a `control:` section: the model (every
/// actuator free), the estimator (the same; epsilon 0 when the sensors are at least as many as
/// the actuators, so its forward kinematics inverts them exactly) and the limits of the input.
struct ControlModels {
  std::shared_ptr<const Model> model, estimator;
  ControllerSettings settings;
};
ControlModels control_models(const SceneDef& scene);

/// Runs the scene's `control:` scenario (InputError when the scene has none).
/// progress(done, total) is called after each period.
ControlOutcome run_control(const SceneDef& scene, const std::function<void(int, int)>& progress = {});

/// Writes control.csv and summary.json into out_dir.
void write_control(const SceneDef& scene, const ControlOutcome& o, const std::string& out_dir);

}  // namespace tendril
