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
#include "engine/mesh_gen/generator_def.hpp"
#include "engine/mesh_gen/surface_mesh_cache.hpp"
#include "engine/options.hpp"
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
  int body = -1;                     ///< several bodies: the body a cavity's surface file belongs to
  TransformDef body_transform;       ///< ... and its transform, which places the file's points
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

/// One body of a scene with several (`bodies:`): its own mesh, placement and, optionally, elastic
/// material; everything else (fixed sets, loads, constraints, obstacles) is in the common placed
/// frame. The bodies share one constraint space (docs/contact.md).
struct BodyDef {
  std::string name;
  std::string mesh_path;
  TransformDef transform;
  std::optional<MaterialDef> material;  ///< elastic moduli or a hyperelastic law (mass: the scene's)
  std::string where;
};

/// A rigid obstacle (`obstacles:`) that the body's surface nodes may touch but not enter
/// (frictionless unilateral contact, docs/contact.md). Coordinates are the placed frame's (after
/// `transform`), as effector goals are.
struct ObstacleDef {
  std::string name;
  std::string type;                        ///< plane | sphere | box | cylinder | mesh
  std::array<double, 3> point{};           ///< plane: a point on it; mesh: its translation; the others: the centre
  std::array<double, 3> normal{0, 0, 1};   ///< plane: out of the solid half space
  std::array<double, 3> axis{0, 0, 1};     ///< cylinder
  std::array<double, 3> size{};            ///< box: edge lengths along its axes
  std::array<double, 3> rotation_deg{};    ///< box, mesh: rotation about x, then y, then z (as transform)
  std::string file;                        ///< mesh: the closed STL surface (resolved path)
  std::string file_where;                  ///< mesh: where `file` is in the scene (for errors)
  double scale = 1;                        ///< mesh: the file's coordinates are multiplied by it
  double radius = 0;                       ///< sphere, cylinder
  double height = 0;                       ///< cylinder (along axis)
  std::vector<std::array<double, 3>> trajectory;  ///< translations in turn, one per goal or step
  double friction = 0;                     ///< Coulomb coefficient mu of the body on it (0: frictionless)
  std::string where;
};

/// `contact:` options of the obstacles' contact rows.
struct ContactDef {
  double distance = NAN;   ///< activation distance (NaN: 2% of the body size)
  double tolerance = NAN;  ///< accepted penetration at convergence (NaN: 1e-6 of the body size)
  int max_contacts = 0;    ///< contact rows (0: min(surface nodes x obstacles, 256))
  int friction_facets = 8; ///< sides of the polygon circumscribed to the friction disc
  /// `self`: contact of the body's surface with itself and between bodies (self_contact.hpp)
  bool self = false;
  double self_clearance = 0;     ///< the gap kept between the surfaces
  double self_exclusion = NAN;   ///< rest distance within which a node ignores its own body's triangles (NaN: 2 x distance)
  std::string where;
  std::string self_where;
};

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
enum class Sampling { Grid, Random, Lhs, Sobol };
/// a design sweep's target metric: the axial elongation or the tip displacement
enum class DesignMetric { Elongation, TipDisplacement };
/// The scene-file names of the sampling and the metric (for sweep.json and the CSV header).
inline const char* sampling_name(Sampling s) {
  switch (s) {
    case Sampling::Grid: return "grid";
    case Sampling::Random: return "random";
    case Sampling::Lhs: return "lhs";
    case Sampling::Sobol: return "sobol";
  }
  return "?";
}
inline const char* metric_name(DesignMetric d) {
  switch (d) {
    case DesignMetric::Elongation: return "elongation";
    case DesignMetric::TipDisplacement: return "tipDisplacement";
  }
  return "?";
}

/// The `sweep:` section: workspace (forward equilibria over actuator values), reachability
/// (inverse solves over effector targets) or design (parameter grid, a load sweep per design).
struct SweepDef {
  bool present = false;
  SweepKind kind = SweepKind::Workspace;
  Sampling sampling = Sampling::Grid;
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
  DesignMetric target_metric = DesignMetric::Elongation;
  double target_value = 0, target_load = 0;
  std::string where;
};


/// `tendril control` (docs/control.md): a closed-loop scenario. The model is the scene; the plant
/// (the simulated real robot) is the scene with `plant:`'s differences; the controller is the
/// thesis's PI law in sensor space with QP allocation (4.8-4.15).
struct ControlDef {
  bool present = false;
  std::string where;
  double period = 0.1;   ///< s, the time axis
  double kp = 0.14, ki = 0.0003;  ///< per period (4.11, 4.12)
  std::vector<double> max_variation;  ///< per actuator, the most its input may change in one period (empty: unlimited)
  std::vector<std::array<double, 3>> targets;  ///< via points of effector 0 in turn
  int periods_per_target = 50;
  ValueType input = ValueType::Force;  ///< what the plant's actuators take: force/pressure or displacement/volume growth
  // the plant
  std::optional<MaterialDef> material;  ///< the plant's base material instead of the model's (another law, say)
  double mass_scale = 1;              ///< the plant's mass (density or total) times this
  /// the plant moves in time (task dynamic, SOFA's implicit Euler) instead of settling each
  /// period: `plant.dynamic: {dt, rayleighStiffness, rayleighMass}`, period / dt steps a period
  bool plant_dynamic = false;
  DynamicOptions plant_motion;
  double young_scale = 1;             ///< every Young's modulus times this
  double gravity_scale = 1;
  std::vector<LoadDef> payload;        ///< loads the model does not know
  double sensor_resolution = 0;        ///< quantization step of the measured lengths (0: none)
  double sensor_noise = 0;             ///< standard deviation of Gaussian noise on them
  uint64_t seed = 1;
  double dead_zone = 0;                ///< the plant ignores a command change smaller than this
  double lag = 0;                      ///< first-order actuator lag: time constant in periods (0: none)
  int disturbance_period = -1;         ///< from this period on, `disturbance` loads the plant too
  std::vector<LoadDef> disturbance;
};

/// `tendril cc-baseline` (docs/control.md): the constant-curvature model against the FEM over
/// sampled actuation, with and without extra loads.
struct CcBaselineDef {
  bool present = false;
  std::string where;
  std::vector<std::array<std::string, 3>> sections;  ///< three sensor names per section, base first
  int samples = 100;
  uint64_t seed = 1;
  double lo = 0, hi = 0;  ///< every actuator's value sampled uniformly in [lo, hi] (its valueType)
  struct Case {
    std::string name;
    std::vector<LoadDef> loads;
  };
  std::vector<Case> cases;  ///< load cases; "free" (no extra load) when none is given
};

struct SceneDef {
  std::string path;        ///< the scene file (or the name a scene parsed from text was given)
  std::string base_dir;    ///< the directory relative paths in the scene resolve against
  Units units = Units::SI;
  std::string units_name = "SI";  ///< the `units` key as written (echoed in result.json)
  std::string mesh_path;   ///< resolved relative to the scene file (empty with a generator)
  MeshGeneratorDef generator;  ///< mesh: {generator: ...}
  SurfaceMeshDef surface_mesh; ///< mesh: {surface: ..., size: ...} (mesh_path is then the cached mesh)
  TransformDef transform;
  MaterialDef material;
  std::vector<MaterialRegionDef> materials;
  std::array<double, 3> gravity{};
  std::vector<FixedDef> fixed;
  std::vector<LoadDef> loads;
  Formulation formulation = Formulation::Corotational;
  kernels::RotationMethod method = kernels::RotationMethod::Polar;
  SolverOptions solver;
  TaskKind task = TaskKind::Static;
  StaticMode mode = StaticMode::Converged;
  int steps = 1;
  DynamicOptions dynamic;                 ///< task: dynamic

  std::vector<EffectorDef> effectors;
  std::vector<ActuatorDef> actuators;
  std::vector<SensorDef> sensors;
  std::vector<ObstacleDef> obstacles;
  ContactDef contact;
  /// Whether the scene has contact rows: obstacles, or self-contact.
  bool any_contact() const { return !obstacles.empty() || contact.self; }
  std::vector<BodyDef> bodies;  ///< several bodies (mesh_path is then empty)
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
  ControlDef control;                 ///< `tendril control`
  CcBaselineDef cc_baseline;          ///< `tendril cc-baseline`

  /// The task and mode to hand to the tasks (the Model does not keep them).
  TaskSpec task_spec() const {
    TaskSpec t{task, mode};
    t.dynamic_inverse = task == TaskKind::Dynamic && dynamic.inverse;
    return t;
  }
};

/// Parses and validates a scene file; InputError naming "file:line: field" on any problem.
SceneDef load_scene(const std::string& path);

/// Parses and validates scene text (YAML; JSON is YAML too) as load_scene does a file: `path`
/// names it in messages, relative paths resolve against `base_dir`. With `mesh_given` the mesh
/// comes in memory (build_model(scene, mesh)) and the text must not have a `mesh` key.
SceneDef parse_scene(const std::string& text, const std::string& path, const std::string& base_dir, bool mesh_given);

}  // namespace tendril
