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
#include <optional>
#include <string>
#include <vector>

#include "engine/constraints/point_map.hpp"
#include "engine/mesh_io/mesh.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

struct Model;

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

/// The vocabulary of an actuator type (a switch over every type).
const ActuatorVocabulary& vocabulary(ActuatorType type);

/// How constraint points are mapped (the scene's barycentricTolerance and pointMapping).
struct PointMapSettings {
  double tolerance = 0.5;
  PointMapping rule = PointMapping::Sofa;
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

/// The closed segments at displacement u, in constraint order.
std::vector<ClosedSegment> closed_segments(const Model& m, const double* u);

/// The smoothing lengths of a path's k points at rest (k - 1 segments): kSegmentSmoothing of each
/// segment's rest length, or of the mean segment for a segment of zero rest length.
std::vector<double> segment_smoothing(const double* rest_points, int k);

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

/// The volume mesh file's physical surface groups (TetMesh::triangles and the rest; node
/// indices are the Model's), for cavities given by `surfaceRegion`.
struct MeshSurfaceGroups {
  std::vector<int32_t> triangles;        ///< n_triangles x 3
  std::vector<int32_t> triangle_region;  ///< n_triangles, physical tag
  std::vector<SurfaceGroup> groups;
  std::string source;                    ///< the mesh file, for messages
};

/// Maps every constraint point into the model (InputError naming the constraint when a point
/// is too far outside, a cavity surface is not closed, a surface group is missing, ...). The
/// model's mesh must be final. A cavity given by `surfaceRegion` takes its triangles from
/// `surfaces`; its vertices are mesh nodes, mapped exactly (weight 1 on the node).
ConstraintSet build_constraints(const Model& m, const SceneDef& s, const MeshSurfaceGroups& surfaces = {});

/// Values and gradients at displacement u (n_nodes x 3): delta (n_rows), measure (n_rows: the
/// position coordinate, length L or volume V) and H^T restricted to the free DOFs, dense
/// column-major n_free x n_rows (overwritten). Allocation-free.
void evaluate_constraints(const Model& m, const double* u, double* delta, double* measure, double* ht);

/// Adds the cables' tension curvature sum_i max(lambda_i, 0) d2L_i/dx2 at displacement u to the
/// tangent values (the Model's pattern, Model::cable_slots; needs Model::cable_stiffness).
/// lambda: n_actuators. Allocation-free. This is -d(H^T lambda)/dx for the cables (H = -dL/dx),
/// positive semi-definite; a pushing cable (lambda < 0) is left out so the tangent stays definite.
void add_cable_curvature(const Model& m, const double* u, const double* lambda, double* values);

/// Adds the cavities' pressure stiffness -sum_i lambda_i d2V_i/dx2 at displacement u to the tangent
/// values (Model::cavity_slots, over the surface's edges; needs Model::pressure_stiffness). This is -d(H^T lambda)/dx for the
/// cavities (H = dV/dx): symmetric (pressure times volume is a potential) and indefinite, so it
/// lowers the tangent's definiteness as the pressure grows. Allocation-free.
void add_pressure_curvature(const Model& m, const double* u, const double* lambda, double* values);

}  // namespace tendril
