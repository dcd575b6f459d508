// The closed loop in simulation (engine/control, docs/control.md) on the Finger scenario
// (scenes/finger/control.yaml: force-controlled cable, a length sensor along the top, gravity; the
// plant 20% softer with a 10 g tip payload the model does not know, a 0.01 mm sensor resolution,
// 5 g more from period 120). References: the desired sensor lengths from the inverse model, the
// actuator limits, and the plant itself when it equals the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/control/control_loop.hpp"
#include "engine/error.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

SceneDef finger() { return load_scene(test::source_path("scenes/finger/control.yaml")); }

double sensor_error(const ControlRow& r) {
  double e = 0;
  for (std::size_t i = 0; i < r.measured.size(); ++i) e = std::max(e, std::abs(r.measured[i] - r.desired[i]));
  return e;
}

const ControlOutcome& finger_outcome() {
  static const ControlOutcome o = run_control(finger());
  return o;
}

}  // namespace

// Under the stiffness mismatch and the payload, the closed loop ends every target with the
// measured length within the sensor resolution of the desired one; feedforward leaves an error
// at least 5 times larger (measured: 0.0055 against 2.94 mm).
TEST(Control, ClosedLoopReachesTheDesiredLengthsWithinTheResolution) {
  const SceneDef s = finger();
  const ControlOutcome& o = finger_outcome();
  const double resolution = s.control.sensor_resolution;
  ASSERT_EQ(o.closed_loop.size(), s.control.targets.size() * std::size_t(s.control.periods_per_target));
  EXPECT_LE(o.cl_summary.steady_sensor_error, resolution);
  EXPECT_GE(o.ff_summary.steady_sensor_error, 5 * std::max(o.cl_summary.steady_sensor_error, resolution));
  // the effector comes closer too, though one sensor cannot see the payload's share of the shape
  EXPECT_LT(o.cl_summary.steady_state_error, 0.6 * o.ff_summary.steady_state_error);
  EXPECT_EQ(o.cl_summary.plant_failures, 0);
  EXPECT_EQ(o.ff_summary.plant_failures, 0);
  // the desired lengths are the model's at its inverse answer: the feedforward plant differs
  // from them only through the mismatch, so it cannot be within the resolution
  EXPECT_GT(sensor_error(o.feedforward.back()), 10 * resolution);
}

// The disturbance (5 g more at period 120) moves the sensor by more than 100 resolutions; the
// loop brings it back within 2 resolutions in at most 30 periods (measured: 18) and within one
// by the end.
TEST(Control, DisturbanceIsRejected) {
  const SceneDef s = finger();
  const ControlOutcome& o = finger_outcome();
  const int at = s.control.disturbance_period;
  const double res = s.control.sensor_resolution;
  ASSERT_GT(sensor_error(o.closed_loop[at]), 100 * res);
  int back = -1;
  for (int k = at; k < int(o.closed_loop.size()); ++k)
    if (sensor_error(o.closed_loop[k]) <= 2 * res) {
      back = k - at;
      break;
    }
  ASSERT_GE(back, 0);
  EXPECT_LE(back, 30);
  RecordProperty("periods_to_reject", back);
  EXPECT_LE(sensor_error(o.closed_loop.back()), res);
}

// With the cable's tension capped below what the plant needs for the second target, the
// allocation saturates: commands and applied tensions stay within the limits at every period,
// integration is held (no windup), and the loop recovers as soon as the target is reachable.
TEST(Control, ActuatorLimitsHoldAtEveryPeriod) {
  SceneDef s = finger();
  s.actuators[0].max_force = 900;  // the plant needs about 1,020 mN at the second target
  s.control.disturbance.clear();
  s.control.disturbance_period = -1;
  s.control.targets.push_back(s.control.targets[0]);  // and back to the first target
  const ControlOutcome o = run_control(s);
  int saturated = 0;
  for (const ControlRow& r : o.closed_loop) {
    EXPECT_GE(r.command[0], 0.0) << r.period;
    EXPECT_LE(r.command[0], 900.0) << r.period;
    EXPECT_LE(r.applied[0], 900.0) << r.period;
    saturated += r.saturated;
  }
  EXPECT_GT(saturated, 10);
  // back at the first target the loop settles as in the unsaturated run
  const int n = s.control.periods_per_target;
  EXPECT_LE(sensor_error(o.closed_loop.back()), s.control.sensor_resolution);
  EXPECT_GT(sensor_error(o.closed_loop[2 * n - 1]), 10 * s.control.sensor_resolution);  // out of reach
}

// Effects the robustness bound does not cover (docs/control.md): a first-order actuator lag of 2
// periods, a 2 mN dead zone and 0.005 mm of sensor noise on top of the mismatch. The loop stays
// stable: it still ends each target with the sensor within a few noise levels of the desired
// length, the command never oscillates between the limits, and it does better than feedforward.
TEST(Control, StaysStableWithLagDeadZoneAndNoise) {
  SceneDef s = finger();
  s.control.lag = 2;
  s.control.dead_zone = 2;
  s.control.sensor_noise = 0.005;
  const ControlOutcome o = run_control(s);
  EXPECT_EQ(o.cl_summary.plant_failures, 0);
  EXPECT_LT(o.cl_summary.steady_sensor_error, 0.05);  // measured 0.014 (noise 0.005, resolution 0.01)
  EXPECT_LT(o.cl_summary.steady_sensor_error, 0.1 * o.ff_summary.steady_sensor_error);
  EXPECT_EQ(o.cl_summary.saturated_periods, 0);
  // the last 20 periods of each target: the command settles (no growing oscillation)
  const int n = s.control.periods_per_target;
  for (std::size_t t = 0; t < s.control.targets.size(); ++t) {
    double lo = INFINITY, hi = -INFINITY;
    for (int k = int(t + 1) * n - 20; k < int(t + 1) * n; ++k) {
      lo = std::min(lo, o.closed_loop[k].command[0]);
      hi = std::max(hi, o.closed_loop[k].command[0]);
    }
    EXPECT_LT(hi - lo, 20.0) << "target " << t;  // mN, against commands of 600-1,000
  }
  RecordProperty("steady_sensor_error", std::to_string(o.cl_summary.steady_sensor_error));
}

// A plant of another material law (Neo-Hooke, 20% softer at small strain) and 20% more mass than
// the model (linear corotational): the closed loop still ends each target within the resolution.
TEST(Control, PlantOfAnotherMaterialLaw) {
  std::ifstream in(test::source_path("scenes/finger/control.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string from = "    youngModulusScale: 0.8\n";
  text.replace(text.find(from), from.size(),
               "    material: {model: neoHookean, youngModulus: 480, poissonRatio: 0.45, totalMass: 0.075}\n    massScale: 1.2\n");
  const std::string dir = test::temp_dir("control-hyper").string();
  std::filesystem::copy_file(test::source_path("scenes/finger/finger.vtk"), dir + "/finger.vtk",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/scene.yaml") << text;
  SceneDef s = load_scene(dir + "/scene.yaml");
  ASSERT_TRUE(s.control.material && s.control.material->hyper);
  EXPECT_EQ(s.control.mass_scale, 1.2);
  const ControlOutcome o = run_control(s);
  EXPECT_EQ(o.cl_summary.plant_failures, 0);
  EXPECT_LE(o.cl_summary.steady_sensor_error, s.control.sensor_resolution);
  EXPECT_GE(o.ff_summary.steady_sensor_error, 5 * s.control.sensor_resolution);
  RecordProperty("ff_sensor_error", std::to_string(o.ff_summary.steady_sensor_error));
}

// A plant that moves in time (plant.dynamic: SOFA's implicit Euler, dt 0.01, Rayleigh 0.1 / 0.1,
// ten steps a period) instead of settling each period: in the first period it is still falling
// (its sensor differs from the settled plant's), by the end of a held target it has settled on
// the settled plant's answer, and the closed loop still ends each target within the resolution.
TEST(Control, DynamicPlant) {
  SceneDef s = finger();
  const ControlOutcome settled = finger_outcome();
  s.control.plant_dynamic = true;
  s.control.plant_motion.dt = 0.01;
  s.control.plant_motion.rayleigh_stiffness = 0.1;
  s.control.plant_motion.rayleigh_mass = 0.1;
  const ControlOutcome o = run_control(s);
  EXPECT_EQ(o.cl_summary.plant_failures, 0);
  EXPECT_EQ(o.ff_summary.plant_failures, 0);
  EXPECT_GT(std::abs(o.feedforward[0].measured[0] - settled.feedforward[0].measured[0]), 0.1);  // mm: still moving
  const int n = s.control.periods_per_target;
  EXPECT_NEAR(o.feedforward[n - 1].measured[0], settled.feedforward[n - 1].measured[0], 0.011);  // settled by then
  EXPECT_LE(o.cl_summary.steady_sensor_error, s.control.sensor_resolution);
}

// When the plant is the model (no mismatch, payload, quantization or noise), the estimator's
// effector is the plant's: the estimator's forward kinematics (no energy term: one sensor for one
// actuator) inverts the measured length exactly (measured 2e-10 mm), and both controllers sit
// on the targets.
TEST(Control, EstimatorMatchesThePlantWhenTheModelsAgree) {
  SceneDef s = finger();
  s.control.young_scale = 1;
  s.control.payload.clear();
  s.control.disturbance.clear();
  s.control.disturbance_period = -1;
  s.control.sensor_resolution = 0;
  const ControlOutcome o = run_control(s);
  double worst = 0;
  for (const ControlRow& r : o.closed_loop)
    for (int a = 0; a < 3; ++a) worst = std::max(worst, std::abs(r.estimate[a] - r.effector[a]));
  RecordProperty("estimator_vs_plant_mm", std::to_string(worst));
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(o.ff_summary.steady_state_error, 0.05);
  EXPECT_LT(o.cl_summary.steady_state_error, 0.05);
}

// control.csv and summary.json carry the time series and the metrics.
TEST(Control, WritesTheTimeSeriesAndSummary) {
  const SceneDef s = finger();
  const std::string dir = test::temp_dir("control-out").string();
  write_control(s, finger_outcome(), dir);
  std::ifstream csv(dir + "/control.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_NE(header.find("desired_top,measured_top"), std::string::npos) << header;
  EXPECT_NE(header.find("command_cable,applied_cable"), std::string::npos) << header;
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 2 * int(finger_outcome().closed_loop.size()));
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir + "/summary.json"));
  EXPECT_NEAR(j["controllers"]["closed_loop"]["steady_sensor_error"].get<double>(),
              finger_outcome().cl_summary.steady_sensor_error, 1e-12);
  EXPECT_GT(j["controller"]["max_gamma"].get<double>(), 0.99);
}

// Bad scenarios are refused naming the field; a target out of reach is not bad input.
TEST(Control, BadScenariosAreClearErrors) {
  const std::string base = [] {
    std::ifstream in(test::source_path("scenes/finger/control.yaml"));
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  const std::string dir = test::temp_dir("control-bad").string();
  std::filesystem::copy_file(test::source_path("scenes/finger/finger.vtk"), dir + "/finger.vtk",
                             std::filesystem::copy_options::overwrite_existing);
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& message) {
    std::string text = base;
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    std::ofstream(dir + "/scene.yaml") << text;
    try {
      load_scene(dir + "/scene.yaml");
      ADD_FAILURE() << "accepted: " << to;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  expect_error("  kp: 0.14", "  kp: 0", "control.kp: must be positive");
  expect_error("  ki: 0.00002", "  ki: -1", "control.ki: must be positive");
  expect_error("  period: 0.1", "  period: 0", "control.period: must be positive");
  expect_error("    youngModulusScale: 0.8", "    youngModulusScale: 0.8\n    stiffnes: 2", "control.plant.stiffnes: unknown key");
  expect_error("sensors:\n  - name: top", "extra:\n  - name: top", "unknown key");
  {
    std::string text = base;
    const auto a = text.find("sensors:"), b = text.find("task: inverse");
    text.erase(a, b - a);
    std::ofstream(dir + "/scene.yaml") << text;
    EXPECT_THROW(
        {
          try {
            load_scene(dir + "/scene.yaml");
          } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find("needs sensors"), std::string::npos) << e.what();
            throw;
          }
        },
        InputError);
  }
  // a target far out of reach: the closest answers, flagged, no error
  SceneDef s = finger();
  s.control.targets = {{-100, 80, 7.5}};
  s.control.periods_per_target = 10;
  const ControlOutcome o = run_control(s);
  EXPECT_NE(o.status.find("out of the model's reach"), std::string::npos) << o.status;
}
