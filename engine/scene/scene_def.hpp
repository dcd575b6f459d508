#pragma once
// SceneDef: the plain data of a scene file, every key validated and every path resolved.
// Built by load_scene (scene/load_scene.cpp) and consumed by build_model (model.cpp).
// Key names follow SOFA's where SOFA has the parameter; docs/scene-format.md is the reference.
#include <array>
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
enum class TaskKind { Static };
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
};

/// Parses and validates a scene file; InputError naming "file:line: field" on any problem.
SceneDef load_scene(const std::string& path);

}  // namespace tendril
