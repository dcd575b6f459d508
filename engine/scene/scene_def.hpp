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

#include "engine/constraints/point_map.hpp"
#include "kernels/material.hpp"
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

/// Isotropic material: linear elastic (young, poisson; corotational or linear per `formulation`)
/// or, when `hyper` is set, a hyperelastic law (kernels/material.hpp; young and poisson then hold
/// its small-strain equivalents); mass from a density or a total mass.
struct MaterialDef {
  double young = 0;
  double poisson = 0;
  std::optional<kernels::HyperLaw> hyper;
  std::string model = "linear";  ///< the `model` key as given (for output)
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
  std::optional<kernels::HyperLaw> hyper;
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
enum class TaskKind { Static, Forward, Inverse, ForwardKinematics, Dynamic };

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
  // cavity: a surface file, or a physical surface group of the volume mesh (Gmsh)
  std::string surface_path;
  std::string surface_region;        ///< surfaceRegion as written: a physical tag or a group name ("" if unused)
  std::string surface_region_where;  ///< "scene.yaml:14: actuators[1].surfaceRegion" for messages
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
  std::string factor = "auto";          ///< auto | native | supernodal | simplicial
  std::string ordering = "auto";        ///< auto | amd | metis | natural
  /// cableStiffness: add the cable tension curvature lambda d2L/dx2 (positive semi-definite for
  /// lambda >= 0) to the tangent of constrained tasks. Unset: the mode's default (build_model).
  std::optional<bool> cable_stiffness;
  /// tangent: elastic (R K0 R^T, SOFA's) or consistent (the exact Hessian of the polar energy plus
  /// the cable curvature and the cavities' pressure stiffness). Unset: elastic, in converged
  /// mode too for now (opt-in: see docs/nonlinear.md for where it wins and where it still fails).
  std::optional<bool> consistent_tangent;
  /// Real-time mode (steps mode, direct solver): refactor the tangent only when some element
  /// has rotated more than this many radians since the last factorization; in between the
  /// stale factor solves the free motion and the correction and gives the compliance. 0: refactor
  /// every step.
  double refactor_drift = 0;
  /// Real-time mode: when > 0, the free motion of a step with a stale factor is refined by PCG
  /// on the current (matrix-free) tangent, preconditioned by the stale factor, to this relative
  /// residual; 0: one solve with the stale factor.
  double refactor_pcg_tolerance = 0;
  /// Converged mode, direct solver: `newton: modified` factorizes the tangent at the first
  /// iteration of each goal (load increment, sweep sample) and keeps that factor for the later
  /// iterations while each of them divides the residual by at least 1 / kModifiedNewtonContraction;
  /// an iteration that contracts less refactors at the next. Same convergence test as `full`.
  bool modified_newton = false;
  /// Forward tasks, converged mode: when a goal's load increments fail, settle it dynamically with
  /// SOFA's scheme before declaring it out of reach (constrained_task.cpp, pseudo_transient). On
  /// by default; off by default in a scene with a `sweep:` (a failing sample would cost up to
  /// 4,000 dynamic steps).
  bool pseudo_transient = true;
  /// Converged forward, inverse and forward-kinematics goals on an inexact tangent (SOFA's
  /// `large` frame, or the elastic tangent), full Newton: Anderson acceleration over this many
  /// past iterates of (u, lambda) (0: off). Those iterations converge linearly, the Trunk's at a
  /// rate near 0.98; the accelerated ones take a fraction of the steps (constrained_task.cpp).
  int anderson = 5;
};

/// `task: dynamic` (docs/scene-format.md "Dynamics"): implicit Euler in time with a lumped mass,
/// Rayleigh damping D = rayleighMass M + rayleighStiffness K, and the constraints solved at every
/// step (free motion, compliance, QP, correction), SOFA's EulerImplicitSolver under its
/// FreeMotionAnimationLoop.
enum class DynamicScheme {
  SemiImplicit,   ///< SOFA's: one linearization per step
  BackwardEuler,  ///< the implicit Euler equations iterated to solver.tolerance each step
};
struct DynamicDef {
  double dt = 0;                  ///< time step (required)
  int steps = 0;                  ///< time steps to run (required)
  double rayleigh_stiffness = 0;  ///< r_K (SOFA's rayleighStiffness)
  double rayleigh_mass = 0;       ///< r_M (SOFA's rayleighMass)
  bool first_order = false;       ///< SOFA's firstOrder: M v = f (no inertia, no Rayleigh terms)
  DynamicScheme scheme = DynamicScheme::SemiImplicit;
  /// stop once no node moved more than this times the body size in one step (0: run every step)
  double settle_tolerance = 0;
  int output_every = 0;           ///< a .vtu every this many steps (0: about 100 in all)
};

/// Modified Newton keeps its factor while every iteration multiplies the relative residual by
/// at most this.
inline constexpr double kModifiedNewtonContraction = 0.35;

/// One swept input over [lo, hi] (count grid points) or an explicit list of values.
///   workspace:    an actuator's imposed value (its valueType), `actuator: NAME`
///   reachability: a target coordinate of an effector, `target: <effector>.<x|y|z>`
///   design:       a model parameter, `parameter: material.youngModulus | material.poissonRatio |
///                 material.massDensity | mesh.<generator parameter>`
struct SweepInputDef {
  std::string actuator;  ///< workspace: the actuator
  std::string name;      ///< the input's name: the actuator, "<effector>.<axis>" or the parameter
  int effector = -1;     ///< reachability: effector index
  int axis = -1;         ///< reachability: 0, 1, 2
  double lo = 0, hi = 0;
  int count = 0;               ///< grid points (grid sampling)
  std::vector<double> values;  ///< design: explicit values (instead of range and count)
  std::string where;
};

enum class SweepKind { Workspace, Reachability, Design };

/// The `sweep:` section: workspace (forward equilibria over actuator values), reachability
/// (inverse solves over effector targets) or design (parameter grid, a load sweep per design).
struct SweepDef {
  bool present = false;
  SweepKind kind = SweepKind::Workspace;
  std::string sampling = "grid";  ///< grid | random | lhs | sobol
  int samples = 0;                ///< random / lhs / sobol sample count
  uint64_t seed = 1;
  bool scramble = false;          ///< sobol: a seeded random digital shift
  int chain_length = 32;          ///< samples per warm-start chain (fixed by the definition)
  int cold_check = -1;            ///< samples re-run from rest to measure continuation (-1: default)
  std::vector<SweepInputDef> inputs;
  // design: the load sweep run on every design (warm-started in order) and the design goal
  std::string load_actuator;
  std::vector<double> loads;
  bool has_target = false;
  std::string target_metric = "elongation";
  double target_value = 0, target_load = 0;
  std::string where;
};

/// `mesh: {generator: NAME, ...}`: a parametric mesh generator (engine/mesh_gen/) instead of a
/// mesh file; its parameters as given (validated by the generator).
struct MeshGeneratorDef {
  std::string kind;                               ///< "" (a mesh file) or "bellows"
  std::vector<std::pair<std::string, double>> params;  ///< camelCase name, value
  std::vector<std::string> param_where;           ///< "scene.yaml:3: mesh.folds" per parameter
  std::string where;                              ///< "scene.yaml:3: mesh"
};

struct SceneDef {
  std::string path;        ///< the scene file
  std::string units = "SI";
  std::string mesh_path;   ///< resolved relative to the scene file (empty with a generator)
  MeshGeneratorDef generator;  ///< mesh: {generator: ...}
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
  DynamicDef dynamic;                 ///< task: dynamic

  std::vector<EffectorDef> effectors;
  std::vector<ActuatorDef> actuators;
  std::vector<SensorDef> sensors;
  double epsilon = 1e-3;              ///< energy weight of the inverse QP (3.26), SOFA's scaling
  bool epsilon_trace_scaling = false; ///< the thesis's trace ratio (3.27) instead of SOFA's
  double barycentric_tolerance = 0.5; ///< points may lie outside down to barycentric -tolerance
  PointMapping point_mapping = PointMapping::Sofa;  ///< which tetrahedron a point maps into
  int steps_per_goal = 1;             ///< steps mode: steps spent on each trajectory entry
  /// steps mode: the free motion keeps the previous step's actuator multipliers (and the QP
  /// solves for their change) instead of lambda_a = 0 (`freeMotionActuation: previous | zero`)
  bool free_motion_keeps_actuation = false;
  double lambda_tolerance = 1e-8;     ///< converged mode: relative change of lambda
  double effector_tolerance = 1e-9;   ///< converged mode: effector motion relative to the body size
  /// inverse: a goal is reached when every controlled direction is within this (`goalTolerance`:
  /// a number in the scene's length unit, or {relative: R} times the body size)
  double goal_tolerance = 1e-4;
  bool goal_tolerance_relative = true;
  SweepDef sweep;                     ///< `tendril sweep`
};

/// Parses and validates a scene file; InputError naming "file:line: field" on any problem.
SceneDef load_scene(const std::string& path);

}  // namespace tendril
