#pragma once
// The constant-curvature baseline beside the FEM (thesis 3.7.1.1, Table 3.1): over actuation
// sampled in the scene's `ccBaseline.range`, the FEM's forward equilibrium (the reference) gives
// the sensor lengths and the effector; the CC model (constant_curvature.hpp) turns the same
// lengths into an effector position; the table gives the RMS and the largest distance between the
// two, per load case (free, a payload, a side load), so users see where the cheap model holds.
// Sections from the sensors: each section's three sensors run along the backbone (the z axis
// through x = y = 0), d is the distance of their first points from it and sigma their angles.
#include <array>
#include <string>
#include <vector>

#include "engine/control/constant_curvature.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

struct CcSample {
  std::string load_case;
  int index = 0;
  std::vector<double> values;     ///< per actuator
  std::array<double, 3> fem{}, cc{};
  double error = 0;
  bool converged = false;
};

struct CcCaseSummary {
  std::string name;
  int samples = 0, converged = 0;
  double rms = 0, max = 0;  ///< over the converged samples
};

struct CcBaselineOutcome {
  std::vector<CcSection> sections;
  std::array<double, 3> base{};
  double length = 0;  ///< the trunk's rest length along its sensors
  std::vector<CcSample> samples;
  std::vector<CcCaseSummary> cases;
};

/// The length of a sensor's polyline (its rest length, given the scene's points).
double polyline_length(const std::vector<std::array<double, 3>>& points);

/// The sections of the scene's ccBaseline from its sensors' rest points.
std::vector<CcSection> cc_sections(const SceneDef& scene, std::array<double, 3>& base, double& length);

CcBaselineOutcome run_cc_baseline(const SceneDef& scene);

/// cc_baseline.csv (per sample) and cc_baseline.json (the table) into out_dir.
void write_cc_baseline(const CcBaselineOutcome& o, const std::string& out_dir);

}  // namespace tendril
