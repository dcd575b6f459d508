#pragma once
// The SoftRobots Finger (scenes/finger/finger.yaml) as the contact tests edit it: its actuation
// and its tail (effectors, task, obstacles) replaced, and an inverse goal for the tip's x and y.
#include <cstdio>
#include <string>

#include "support/test_support.hpp"

namespace tendril::test {

/// finger.yaml with its mesh path made absolute, the cable's `valueType: displacement, value: 10`
/// replaced by `actuation` and the effector, task and mode lines by `rest`.
inline std::string finger_text(const std::string& actuation, const std::string& rest) {
  return edited_source("scenes/finger/finger.yaml",
                       {{"mesh: finger.vtk", "mesh: " + source_path("scenes/finger/finger.vtk")},
                        {"    valueType: displacement\n    value: 10\n", actuation},
                        {"effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n", rest},
                        {"mode: converged\n", ""}});  // the default; `rest` may set another
}

/// The inverse task's lines for a goal (x, y) of the tip (z free), with no energy term.
inline std::string inverse_tip_goal(double x, double y) {
  char goal[240];
  std::snprintf(goal, sizeof goal,
                "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5], useDirections: [1, 1, 0], effectorGoal: [%.17g, "
                "%.17g, 7.5]}\nepsilon: 0\nlambdaTolerance: 1.0e-10\ntask: inverse\n",
                x, y);
  return goal;
}

}  // namespace tendril::test
