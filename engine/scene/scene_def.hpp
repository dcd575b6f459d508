#pragma once
// SceneDef: the plain data of a scene file, every key validated and every path resolved.
// Built by load_scene (scene/load_scene.cpp) and consumed by build_model (model.cpp).
// Key names follow SOFA's where SOFA has the parameter; docs/scene-format.md is the reference.
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kernels/rotation.hpp"

namespace tendril {

/// Which nodes (or elements, by centroid) a scene entry applies to.
struct Selector {
  enum class Kind { Box, Sphere, Nodes, Region, All };
  Kind kind = Kind::All;
  std::array<double, 6> box{};     ///< xmin ymin zmin xmax ymax zmax (placed frame)
  std::array<double, 3> center{};  ///< sphere centre
  double radius = 0;               ///< sphere radius
  std::vector<int> nodes;          ///< 0-based node ids, file order
  int region = 0;                  ///< region tag
  std::string where;               ///< "scene.yaml:12: fixed[0]" for messages
};

/// A fixed or prescribed group: its selected DOFs follow X + s * motion(X) for load scale s.
struct FixedDef {
  Selector select;
  std::array<bool, 3> axes{true, true, true};   ///< which components are held
  std::array<double, 3> displacement{};          ///< prescribed translation (default none)
  bool has_rotation = false;                     ///< rigid rotation about an axis
  std::array<double, 3> rotation_center{};
  std::array<double, 3> rotation_axis{1, 0, 0};
  double rotation_angle_deg = 0;
};

/// An external force on a node set: total force split equally over the selected nodes,
/// or a force on each selected node.
struct LoadDef {
  Selector select;
  std::array<double, 3> force{};
  bool per_node = false;
};

/// Isotropic linear elastic material; mass from a density or a total mass.
struct MaterialDef {
  double young = 0;
  double poisson = 0;
  std::optional<double> mass_density;
  std::optional<double> total_mass;
  std::string where;
};

/// A material override on a region tag or a box of element centroids; `add` stacks its
/// stiffness on top of the base material (the PneuNet's stiffer layer) instead of replacing it.
struct MaterialRegionDef {
  Selector select;
  double young = 0;
  double poisson = 0;
  bool add = false;
  std::string where;
};

struct TransformDef {
  std::array<double, 3> rotation_deg{};  ///< about x, then y, then z
  std::array<double, 3> translation{};
  double scale = 1;
};

enum class Formulation { Linear, Corotational };
enum class LinearSolverKind { Cholmod, Pcg };
enum class PcgPreconditionerKind { Jacobi, StaleCholesky };
enum class TaskKind { Static, Forward, Inverse, ForwardKinematics };

/// An end-effector point (thesis 3.5): mapped barycentrically into its tetrahedron.
struct EffectorDef {
  std::string name;
  std::array<double, 3> point{};
  std::array<double, 3> goal{};               ///< effectorGoal
  std::array<bool, 3> use{true, true, true};  ///< useDirections
  std::vector<std::array<double, 3>> trajectory;  ///< goals in turn (replaces goal when given)
  std::array<double, 3> payload{};            ///< a known force on the point (lambda_e = m g)
  std::string where;
};

enum class ActuatorType { Cable, Cavity };
enum class ValueType { Free, Force, Displacement };  ///< cavity: pressure / volumeGrowth

/// A cable through frictionless guides (3.6-3.11) or a pneumatic cavity (3.12). lambda is the
/// tension or pressure; delta the cable shortening L0 - L or the volume growth V - V0.
struct ActuatorDef {
  std::string name;
  ActuatorType type = ActuatorType::Cable;
  // cable
  bool has_pull_point = true;
  std::array<double, 3> pull_point{};
  std::vector<std::array<double, 3>> points;
  // cavity
  std::string surface_path;
  bool flip_normal = false;
  bool flip_normal_given = false;
  // limits (infinite where absent); min_force defaults to 0 (tension only / no vacuum)
  double min_force = 0, max_force = INFINITY;      ///< minForce/maxForce, minPressure/maxPressure
  double min_delta = -INFINITY, max_delta = INFINITY;  ///< -maxNegativeDisp..maxPositiveDisp, min/maxVolumeGrowth
  double max_delta_variation = INFINITY;           ///< maxDispVariation / maxVolumeGrowthVariation (steps mode)
  double max_force_variation = INFINITY;           ///< maxPressureVariation (steps mode)
  ValueType value_type = ValueType::Free;
  double value = 0;
  std::vector<double> trajectory;                  ///< values in turn (replaces value when given)
  std::string where;
};

/// A string-length sensor through guide points (3.13): no force.
struct SensorDef {
  std::string name;
  std::vector<std::array<double, 3>> points;
  std::optional<double> target;   ///< forward_kinematics: the measured length (targetLength)
  std::vector<double> trajectory; ///< forward_kinematics: measured lengths in turn
  std::string where;
};
enum class StaticMode { Converged, Steps };

struct SolverDef {
  LinearSolverKind linear = LinearSolverKind::Cholmod;
  double tolerance = 1e-10;             ///< relative force residual
  double increment_tolerance = 1e-10;   ///< ||dx|| / max(||u||, ...) at convergence
  int max_iterations = 50;              ///< Newton iterations per load increment
  int load_increments = 1;              ///< converged mode: load ramped in this many increments
  PcgPreconditionerKind preconditioner = PcgPreconditionerKind::Jacobi;
  double pcg_tolerance = 1e-12;         ///< relative residual of each inner PCG solve
  int pcg_max_iterations = 20000;
  std::string factor = "auto";          ///< auto | supernodal | simplicial
  std::string ordering = "auto";        ///< auto | amd | metis | natural
};

/// One swept input: an actuator's imposed value (its valueType) over [lo, hi].
struct SweepInputDef {
  std::string actuator;
  double lo = 0, hi = 0;
  int count = 0;  ///< grid points (grid sampling)
  std::string where;
};

/// The `sweep:` section: a workspace sweep of forward equilibria over actuator values.
struct SweepDef {
  bool present = false;
  std::string sampling = "grid";  ///< grid | random | lhs
  int samples = 0;                ///< random / lhs sample count
  uint64_t seed = 1;
  int chain_length = 32;          ///< samples per warm-start chain (fixed by the definition)
  std::vector<SweepInputDef> inputs;
  std::string where;
};

struct SceneDef {
  std::string path;        ///< the scene file
  std::string units = "SI";
  std::string mesh_path;   ///< resolved relative to the scene file
  TransformDef transform;
  MaterialDef material;
  std::vector<MaterialRegionDef> materials;
  std::array<double, 3> gravity{};
  std::vector<FixedDef> fixed;
  std::vector<LoadDef> loads;
  Formulation formulation = Formulation::Corotational;
  kernels::RotationMethod method = kernels::RotationMethod::Polar;
  SolverDef solver;
  TaskKind task = TaskKind::Static;
  StaticMode mode = StaticMode::Converged;
  int steps = 1;

  std::vector<EffectorDef> effectors;
  std::vector<ActuatorDef> actuators;
  std::vector<SensorDef> sensors;
  double epsilon = 1e-3;              ///< energy weight of the inverse QP (3.26), SOFA's scaling
  bool epsilon_trace_scaling = false; ///< the thesis's trace ratio (3.27) instead of SOFA's
  double barycentric_tolerance = 0.5; ///< points may lie outside down to barycentric -tolerance
  int steps_per_goal = 1;             ///< steps mode: steps spent on each trajectory entry
  double lambda_tolerance = 1e-8;     ///< converged mode: relative change of lambda
  double effector_tolerance = 1e-9;   ///< converged mode: effector motion relative to the body size
  SweepDef sweep;                     ///< `tendril sweep`
};

/// Parses and validates a scene file; InputError naming "file:line: field" on any problem.
SceneDef load_scene(const std::string& path);

}  // namespace tendril
