#pragma once
// Model: everything about a robot that does not change while it is simulated. Immutable
// once built, shared read-only by any number of States (engine/state.hpp), across threads.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "engine/constraints/constraint_set.hpp"
#include "engine/options.hpp"
#include "engine/scene/scene_def.hpp"
#include "kernels/assemble.hpp"
#include "kernels/element_arrays.hpp"
#include "solvers/cholesky.hpp"
#include "solvers/sparse.hpp"

namespace tendril {

struct State;

/// A group of DOFs whose positions are imposed: target(s) = c + Rot(axis, s angle)(X + s d - c).
struct PrescribedGroup {
  std::vector<int32_t> nodes;
  std::array<bool, 3> axes{true, true, true};
  std::array<double, 3> displacement{};
  bool has_rotation = false;
  std::array<double, 3> center{}, axis{1, 0, 0};
  double angle_rad = 0;
};

/// The settings a Model runs with, resolved at build (enums and numbers; the strings are only the
/// provenance written to result.json). Copied from the scene by build_model; the task and mode
/// are not among them (TaskSpec: an argument of the tasks).
struct ModelOptions {
  Formulation formulation = Formulation::Corotational;
  kernels::RotationMethod method = kernels::RotationMethod::Polar;
  SolverOptions solver;
  DynamicOptions dynamic;            ///< task dynamic's scheme, time step and damping
  Units units = Units::SI;
  double epsilon = 1e-3;             ///< energy weight of the inverse QP (3.26)
  bool epsilon_trace_scaling = false;
  double lambda_tolerance = 1e-8;    ///< converged mode: relative change of lambda
  double effector_tolerance = 1e-9;  ///< converged mode: effector motion relative to the body size
  double goal_tolerance = 1e-4;      ///< as given (goalTolerance)
  bool goal_tolerance_relative = true;
  int steps = 1;                     ///< steps mode: steps of the static task
  int steps_per_goal = 1;            ///< steps mode: steps spent on each trajectory entry
  bool free_motion_keeps_actuation = false;
  TransformDef transform;            ///< the load-time placement (Model::place)
  // provenance, for output only
  std::string source;                ///< the scene file
  std::string mesh_source;           ///< the mesh file ("" for a generated mesh)
  std::string units_name = "SI";     ///< the `units` key as written
  bool linear() const { return formulation == Formulation::Linear; }
};

struct Model {
  // ---- mesh, in the placed frame ----
  int32_t n_nodes = 0;
  int32_t n_tets = 0;
  std::vector<double> rest;      ///< n_nodes x 3, rest positions X
  std::vector<int32_t> tets;     ///< n_tets x 4, positively oriented
  std::vector<int32_t> region;   ///< n_tets, region tags from the mesh file
  std::vector<int32_t> element_file_id;  ///< n_tets: the element's index in the mesh file. Elements are
                                         ///< stored in spatial (Morton) order so that assembly stays in cache
  int32_t n_reoriented = 0;      ///< inverted tetrahedra reoriented at load
  /// Several bodies (`bodies:`): their names and each node's body (empty with one body). The
  /// bodies are the disconnected parts of one mesh; nothing couples them but the constraints.
  std::vector<std::string> body_names;
  std::vector<int32_t> node_body;

  // ---- element data (precomputed once) ----
  std::vector<double> inv_dm;        ///< n_tets x 9, Dm^-1 (rows are shape gradients g_1..g_3)
  std::vector<double> volume;        ///< n_tets, rest volume
  std::vector<double> lambda, mu;    ///< n_tets, Lame parameters
  std::vector<double> young, poisson;///< n_tets, small-strain moduli (as given for linear; for output)
  /// hyperelastic parts: hyper_law[e] indexes hyper_laws, -1 for none (empty when no element has one)
  std::vector<kernels::HyperLaw> hyper_laws;
  std::vector<int32_t> hyper_law;
  std::vector<kernels::StableRange> hyper_stable;  ///< per law: the stretches where it is Drucker-stable
  std::vector<double> rest_frame_t;  ///< n_tets x 9, transposed rest edge frame (method large)
  kernels::ElementColoring coloring; ///< race-free parallel scatter order

  // ---- degrees of freedom ----
  std::vector<int32_t> free_index;   ///< n_nodes*3: free DOF id, or -1 when fixed/prescribed
  std::vector<int32_t> free_dofs;    ///< n_free: the DOF (node*3+axis) of each free id
  int32_t n_free = 0;
  std::vector<PrescribedGroup> prescribed;
  bool has_nonzero_prescribed = false;
  /// built for task: dynamic without the support checks (a free body is fine there: the mass is in
  /// every step's matrix); the quasi-static tasks refuse such a Model
  bool support_unchecked = false;

  // ---- tangent: pattern and scatter map (built once), symbolic factorization ----
  solvers::CscPattern pattern;       ///< upper triangle over the free DOFs
  std::vector<int32_t> scatter;      ///< n_tets x 78 slots into the values (-1: fixed DOF)
  std::vector<int32_t> diag_slot;    ///< n_free, slot of each diagonal entry
  std::shared_ptr<const solvers::CholeskySymbolic> symbolic;  ///< null unless needed
  kernels::TangentSpec tangent;      ///< the element tangent (solver.tangent, resolved)
  /// Method large with the consistent tangent and a direct solver (solver.exactJacobian): the
  /// converged constrained tasks take the exact Newton step of SOFA's large forces, whose
  /// Jacobian is not symmetric, by GMRES preconditioned by the factored polar Hessian
  /// (engine/step/exact_jacobian.hpp) instead of the quasi-Newton step on the polar Hessian.
  bool exact_jacobian = false;
  // cable tension curvature lambda d2L/dx2 in the tangent (solver.cableStiffness, on with the
  // consistent tangent); the pattern then also couples the nodes of consecutive cable points
  bool cable_stiffness = false;
  std::vector<int32_t> cable_segment_begin;  ///< n_actuators + 1: first segment of each actuator (cavities: none)
  std::vector<int32_t> cable_slots;          ///< n_segments x 24 x 24: value slot of each entry of the segment's
                                             ///< block over its two points' 8 nodes (-1: fixed DOF or lower triangle)
  // cavity pressure stiffness -p d2V/dx2 (consistent tangent): the pattern couples the nodes of
  // the two mapped ends of each cavity edge (ActuatorModel::edges)
  bool pressure_stiffness = false;
  std::vector<int32_t> cavity_edge_begin;  ///< n_actuators + 1: first edge of each actuator (cables: none)
  std::vector<int32_t> cavity_slots;       ///< n_edges x 144: slot of entry (node k of a, node l of b, axes r, s) at
                                           ///< 36 k + 9 l + 3 r + s, in the upper triangle (-1: a fixed DOF)
  std::vector<uint8_t> cavity_times;       ///< n_edges x 144: 1, or 2 where the entry is on the diagonal (its
                                           ///< mirror lands on the same slot)

  // ---- loads ----
  std::vector<double> node_mass;     ///< n_nodes
  std::vector<double> f_ext;         ///< n_nodes x 3, external force at load scale 1
  double total_mass = 0;

  // ---- constraints: effectors, actuators, sensors with their barycentric maps ----
  ConstraintSet constraints;

  // ---- settings ----
  ModelOptions options;
  double length_scale = 1;           ///< bounding-box diagonal, for relative tolerances
  double force_scale = 0;            ///< largest small-strain Young's modulus times length_scale^2 (step::ResidualNorms::stiffness_floor)

  kernels::ElementArrays elements() const;
  bool has_hyperelastic() const { return !hyper_laws.empty(); }
  /// A fresh State at the rest configuration, sized for this Model.
  State make_state() const;
  /// True when the Model uses a Cholesky factorization (direct solve or stale preconditioner).
  bool uses_cholesky() const;
  /// Applies the scene's load-time transform to points given in the mesh file's frame.
  std::vector<std::array<double, 3>> place(const std::vector<std::array<double, 3>>& points) const;
};

/// Points placed by a transform (x' = R (s x) + t, as the scene's `transform`).
std::vector<std::array<double, 3>> place(const TransformDef& t, const std::vector<std::array<double, 3>>& points);

/// Builds a Model from a validated scene (reads the mesh, places it, precomputes everything).
std::shared_ptr<const Model> build_model(const SceneDef& scene);

/// Builds a Model from an in-memory mesh (for tests, generators and embedding).
struct TetMesh;
std::shared_ptr<const Model> build_model(const SceneDef& scene, TetMesh mesh);

/// A Model equal to `base` (built from `scene`) but for the base material (youngModulus,
/// poissonRatio, massDensity or totalMass): Lame parameters, masses and weights are recomputed
/// from the scene's material regions and loads; the mesh, DOF map, pattern, scatter map and
/// constraints are copied and the symbolic factorization is shared (the same pointer: no new
/// analysis). For design sweeps over material only.
std::shared_ptr<const Model> with_material(const Model& base, const SceneDef& scene, const MaterialDef& material);

/// How many symbolic Cholesky analyses build_model has run in this process (for tests).
long symbolic_analysis_count();

}  // namespace tendril
