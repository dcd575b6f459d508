#pragma once
// The constraint rows of a Model (thesis 3.5-3.13): end-effectors, actuators (cables,
// cavities) and sensors as Lagrange-multiplier rows. Row order: 3 rows per effector (x, y, z),
// then one per actuator, then one per sensor.
//   effector row:  delta = p_a (the position; the QP subtracts the goal), H = d p_a / dx
//   cable:         delta = L0 - L (shortening, SOFA's sign),            H = -dL/dx
//   cavity:        delta = V - V0 (volume growth, pressure inflates),   H = dV/dx
//   length sensor: delta = L,                                           H = dL/dx (no force)
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/constraints/point_map.hpp"
#include "engine/options.hpp"
#include "kernels/signed_distance.hpp"

// The constraint set's data only (what the Model holds); the functions that build and evaluate
// it are in constraints.hpp.

namespace tendril {

// The compiled constraints: what the stages and outputs need of each, resolved at build (the
// scene's text, file names and source locations stay in the SceneDef).

/// An end-effector point (3.5): three rows, its x, y and z.
struct EffectorModel {
  std::string name;
  std::array<double, 3> position{};                ///< the point at rest (placed frame)
  std::array<double, 3> goal{};                    ///< effectorGoal
  std::array<bool, 3> use{true, true, true};       ///< useDirections: the rows the inverse QP tracks
  std::vector<std::array<double, 3>> trajectory;   ///< goals in turn (replaces goal when given)
  std::array<double, 3> payload{};                 ///< a known force on the point
  MappedPoint point;                               ///< its barycentric map
};

/// A cable (3.6-3.11) or a pneumatic cavity (3.12): one row; lambda the tension or pressure, delta
/// the shortening L0 - L or the volume growth V - V0.
struct ActuatorModel {
  std::string name;
  ActuatorType type = ActuatorType::Cable;
  ValueType value_type = ValueType::Free;
  double value = 0;
  std::vector<double> trajectory;                  ///< imposed values in turn (replaces value when given)
  // limits (infinite where absent): on lambda, on delta, and their per-step variations
  double min_force = 0, max_force = INFINITY;
  double min_delta = -INFINITY, max_delta = INFINITY;
  double max_delta_variation = INFINITY, max_force_variation = INFINITY;
  // cable: the optional fixed pull point, then the mapped points in order
  bool has_pull_point = false;
  std::array<double, 3> pull_point{};
  std::vector<MappedPoint> points;
  // cavity: mapped vertices and triangles oriented so that the volume is positive
  std::vector<MappedPoint> vertices;
  std::vector<int32_t> triangles;
  /// cavity: its edges, n_edges x 4 (a, b, c, d) with a < b, c the third vertex of the triangle that
  /// runs a -> b and d that of the one that runs b -> a (the volume Hessian's edge blocks)
  std::vector<int32_t> edges;
  double rest_measure = 0;  ///< L0 or V0
  /// cable: per segment of the path (pull point first), the length below which it is smoothed
  /// (kSegmentSmoothing of its rest length; kernels::smoothed_segment_length)
  std::vector<double> segment_eps;
};

/// A string-length sensor (3.13): one row, its length; no force.
struct SensorModel {
  std::string name;
  std::optional<double> target;    ///< forward_kinematics: the measured length
  std::vector<double> trajectory;  ///< forward_kinematics: measured lengths in turn
  std::vector<MappedPoint> points;
  double rest_length = 0;
  std::vector<double> segment_eps;  ///< as ActuatorModel::segment_eps
};

/// What the scene format and the outputs call an actuator type's quantities (each type's module
/// defines its own: cable.cpp, cavity.cpp). Output columns, JSON keys, limit names and messages
/// take them from here, never from a test of the type.
struct ActuatorVocabulary {
  const char* type;              ///< "cable" | "cavity"
  const char* measure;           ///< the measured quantity: "length" | "volume"
  const char* force_value;       ///< valueType of an imposed lambda: "force" | "pressure"
  const char* delta_value;       ///< valueType of an imposed delta: "displacement" | "volumeGrowth"
  const char* zero_force_key;    ///< the limit lambda = 0: "slack" | "zeroPressure"
  const char* zero_force_words;  ///< the same in a sentence, after the name: " slack" | " at zero pressure"
  const char* min_force_key, *max_force_key, *min_delta_key, *max_delta_key;  ///< the scene's limit keys
  const char* force_variation_key, *delta_variation_key;
  double min_delta_sign;         ///< the scene's lower delta limit is this times min_delta
};

/// A cable or sensor segment shorter than this fraction of its rest length is smoothed
/// (kernels::smoothed_segment_length): there the two points have (nearly) met, the body between
/// them has closed, and the exact length's kink at zero would stop Newton. Reported in the
/// results (closed_segments) wherever it happens.
constexpr double kSegmentSmoothing = 0.01;

/// A cable or sensor segment in its smoothed zone (shorter than its smoothing length): its two
/// points have met.
struct ClosedSegment {
  bool sensor = false;  ///< false: actuators[index] (a cable), true: sensors[index]
  int index = 0;
  /// the segment runs from points[first_point] to points[first_point + 1] of the scene's list
  /// (-1: from the pull point to points[0])
  int first_point = 0;
  double rest_length = 0, length = 0;
};

/// A rigid obstacle: its shape at the start of the run and its translations in turn (or, for
/// `self`, the body's own surface).
class MeshObstacle;  // engine/constraints/mesh_obstacle.hpp
class SelfSurface;   // engine/constraints/self_contact.hpp

struct ObstacleModel {
  std::string name;
  std::string type;                               ///< plane | sphere | box | cylinder | mesh | self
  /// a mesh's shape is Mesh and its c the translation of the trajectory (its triangles are placed)
  kernels::ObstacleGeometry geometry;
  std::shared_ptr<const MeshObstacle> mesh;       ///< mesh: the placed surface and its BVH
  /// self: the body's own boundary surface (contact.self), the last obstacle when present
  std::shared_ptr<const SelfSurface> self;
  std::vector<std::array<double, 3>> trajectory;  ///< translation per goal (empty: it stays)
  double friction = 0;                            ///< Coulomb coefficient mu (0: frictionless)
};

/// Unilateral contact of the body's surface nodes with rigid obstacles
/// (engine/constraints/contact.hpp): a fixed number of slots, each holding one (node, obstacle)
/// pair chosen as the solve goes (State::contact). A slot's first row is the normal one: gap g =
/// signed distance >= 0, lambda >= 0, g lambda = 0; H = dg/dx (the obstacle's outward normal at
/// the node). With friction on any obstacle every slot has two more rows, the node's slip along
/// two tangents t1, t2 of the obstacle since the last balanced state, H = t_k (Coulomb:
/// |lambda_t| <= mu lambda_n, stick or slip against the force); a frictionless pair leaves them
/// unused (lambda_t = 0).
struct ContactModel {
  std::vector<ObstacleModel> obstacles;
  std::vector<int32_t> candidates;  ///< boundary nodes with a free DOF, ascending
  int slots = 0;                    ///< contact rows
  double distance = 0;              ///< a pair closer than this (at x or x_free) gets a row
  double tolerance = 0;             ///< penetration accepted at convergence
  int rows_per_slot = 1;            ///< 1 (frictionless) or 3 (normal, t1, t2)
  /// sides of the polygon circumscribed to the friction disc (4, 8 or 16): the effective
  /// coefficient lies between mu and mu / cos(pi / friction_facets)
  int friction_facets = 8;
  bool any() const { return !obstacles.empty(); }
  bool friction() const { return rows_per_slot == 3; }
};

struct ConstraintSet {
  std::vector<EffectorModel> effectors;
  std::vector<ActuatorModel> actuators;
  std::vector<SensorModel> sensors;
  ContactModel contact;

  int n_effector_rows() const { return 3 * int(effectors.size()); }
  int n_actuators() const { return int(actuators.size()); }
  int actuator_row(int i) const { return n_effector_rows() + i; }
  int sensor_row(int i) const { return n_effector_rows() + n_actuators() + i; }
  /// Rows of the effectors, actuators and sensors; the contact rows follow them.
  int n_base_rows() const { return n_effector_rows() + n_actuators() + int(sensors.size()); }
  /// Row k (0 normal, 1 and 2 the tangents with friction) of a contact slot.
  int contact_row(int slot, int k = 0) const { return n_base_rows() + contact.rows_per_slot * slot + k; }
  /// The contact rows of the first `slots` slots.
  int n_contact_rows(int slots) const { return contact.rows_per_slot * slots; }
  int n_rows() const { return n_base_rows() + n_contact_rows(contact.slots); }
  bool empty() const { return n_rows() == 0; }
};

}  // namespace tendril
