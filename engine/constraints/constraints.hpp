#pragma once
// The constraint rows of a Model (thesis 3.5-3.13): end-effectors, actuators (cables,
// cavities) and sensors as Lagrange-multiplier rows. Row order: 3 rows per effector (x, y, z),
// then one per actuator, then one per sensor.
//   effector row:  delta = p_a (the position; the QP subtracts the goal), H = d p_a / dx
//   cable:         delta = L0 - L (shortening, SOFA's sign),            H = -dL/dx
//   cavity:        delta = V - V0 (volume growth, pressure inflates),   H = dV/dx
//   length sensor: delta = L,                                           H = dL/dx (no force)
#include <array>
#include <string>
#include <vector>

#include "engine/constraints/point_map.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

struct Model;

struct EffectorModel {
  EffectorDef def;
  MappedPoint point;
};

struct ActuatorModel {
  ActuatorDef def;
  // cable: the optional fixed pull point, then the mapped points in order
  std::vector<MappedPoint> points;
  // cavity: mapped vertices and triangles oriented so that the volume is positive
  std::vector<MappedPoint> vertices;
  std::vector<int32_t> triangles;
  double rest_measure = 0;  ///< L0 or V0
};

struct SensorModel {
  SensorDef def;
  std::vector<MappedPoint> points;
  double rest_length = 0;
};

struct ConstraintSet {
  std::vector<EffectorModel> effectors;
  std::vector<ActuatorModel> actuators;
  std::vector<SensorModel> sensors;

  int n_effector_rows() const { return 3 * int(effectors.size()); }
  int n_actuators() const { return int(actuators.size()); }
  int actuator_row(int i) const { return n_effector_rows() + i; }
  int sensor_row(int i) const { return n_effector_rows() + n_actuators() + i; }
  int n_rows() const { return n_effector_rows() + n_actuators() + int(sensors.size()); }
  bool empty() const { return n_rows() == 0; }
};

/// Maps every constraint point into the model (InputError naming the constraint when a point
/// is too far outside, a cavity surface is not closed, ...). The model's mesh must be final.
ConstraintSet build_constraints(const Model& m, const SceneDef& s);

/// Values and gradients at displacement u (n_nodes x 3): delta (n_rows), measure (n_rows: the
/// position coordinate, length L or volume V) and H^T restricted to the free DOFs, dense
/// column-major n_free x n_rows (overwritten). Allocation-free.
void evaluate_constraints(const Model& m, const double* u, double* delta, double* measure, double* ht);

}  // namespace tendril
