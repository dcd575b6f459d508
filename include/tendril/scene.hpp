#pragma once
// Scenes: what a robot is made of, loaded from a YAML scene file (docs/scene-format.md), parsed
// from text, or built in code with SceneBuilder. Every path goes through the same validation as
// `tendril run`, so a scene built in code is refused with the same messages (naming the field:
// "actuators[0].maxForce: ...") as the file it would be.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "tendril/error.hpp"

namespace tendril::api {

/// n x 3 arrays (node positions, displacements, effector points): row-major, like the engine's.
using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// m x 4 tetrahedra (0-based node indices), row-major.
using TetsX4 = Eigen::Matrix<int32_t, Eigen::Dynamic, 4, Eigen::RowMajor>;

/// The tasks (docs/scene-format.md `task`) and how they iterate (`mode`).
enum class Task { Static, Forward, Inverse, ForwardKinematics, Dynamic };
enum class Mode { Converged, Steps };

class Scene {
 public:
  /// A YAML scene file; relative paths in it resolve against its directory.
  static Scene load(const std::string& path);
  /// Scene text (YAML, or JSON, which is YAML): `name` names it in messages, relative paths
  /// (mesh, cavity surfaces) resolve against `base_dir`.
  static Scene parse(const std::string& text, const std::string& base_dir = ".", const std::string& name = "<scene>");
  /// Scene text without a `mesh` key and the volume mesh from arrays: nodes (n x 3), tetrahedra
  /// (m x 4, 0-based; either orientation), optional region tags per tetrahedron (for `region:`
  /// selectors and materials).
  static Scene parse(const std::string& text, const Eigen::Ref<const RowsX3>& nodes, const Eigen::Ref<const TetsX4>& tets,
                     const std::vector<int32_t>& regions = {}, const std::string& base_dir = ".",
                     const std::string& name = "<scene>");

  const std::string& name() const;
  Task task() const;  ///< the scene's own task and mode (a Model serves any task)
  Mode mode() const;
  std::vector<std::string> actuator_names() const;
  std::vector<std::string> effector_names() const;
  std::vector<std::string> sensor_names() const;

  struct Impl;
  const Impl& impl() const { return *impl_; }
  explicit Scene(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  // handles: copies share the scene; there is no move, which would leave an empty handle behind
  Scene(const Scene&) = default;
  Scene& operator=(const Scene&) = default;

 private:
  std::shared_ptr<const Impl> impl_;
};

using Point = std::array<double, 3>;

/// A cable (docs/scene-format.md "actuators entries, type: cable"). Limits left empty take the
/// scene format's defaults (minForce 0: tension only).
struct Cable {
  enum class Value { Free, Force, Displacement };  ///< Free: found by the inverse task
  std::string name;
  std::optional<Point> pull_point;  ///< none: the first point is on the body (hasPullPoint: false)
  std::vector<Point> points;        ///< guides, then the attachment (the last point)
  Value value_type = Value::Free;
  double value = 0;                 ///< the imposed tension or shortening
  std::optional<double> min_force, max_force, max_positive_disp, max_negative_disp;
};

/// A pneumatic cavity, its wall an STL file (`surface`) or a physical surface of the mesh
/// (`surface_region`, its tag or name): give exactly one.
struct Cavity {
  enum class Value { Free, Pressure, VolumeGrowth };
  std::string name;
  std::string surface, surface_region;
  Value value_type = Value::Free;
  double value = 0;
  std::optional<double> min_pressure, max_pressure, min_volume_growth, max_volume_growth;
};

/// An end-effector point, its goal for the inverse task (none: the point itself).
struct Effector {
  std::string name;
  Point point{};
  std::optional<Point> goal;
  std::array<bool, 3> use_directions{true, true, true};
};

/// A string-length sensor through `points`; `target_length` for the forward-kinematics task.
struct Sensor {
  std::string name;
  std::vector<Point> points;
  std::optional<double> target_length;
};

/// Builds a scene in code. It writes the scene document the file would hold (text() shows it)
/// and build() validates it as a file is validated; set() and append() reach every key of the
/// format, the typed calls cover the usual ones.
class SceneBuilder {
 public:
  using Value = std::variant<bool, int64_t, double, std::string, std::vector<double>>;
  SceneBuilder();
  SceneBuilder(const SceneBuilder&);
  SceneBuilder& operator=(const SceneBuilder&);
  ~SceneBuilder();

  /// Any key, as a dotted path into the document: set("solver.tolerance", 1e-10), set("method", "large").
  SceneBuilder& set(const std::string& key, const Value& value);
  /// Appends one entry, given as a JSON mapping, to a list key:
  /// append("materials", R"({"box": [0,0,0,1,1,1], "youngModulus": 900})").
  SceneBuilder& append(const std::string& list, const std::string& json_mapping);

  SceneBuilder& mesh_file(const std::string& path);
  /// The volume mesh from arrays (copied): see Scene::parse.
  SceneBuilder& mesh(const Eigen::Ref<const RowsX3>& nodes, const Eigen::Ref<const TetsX4>& tets,
                     const std::vector<int32_t>& regions = {});
  SceneBuilder& units(const std::string& units);  ///< "SI", "mm-kg-s" (informational but for presets)
  /// A linear material; mass_density <= 0 leaves the body without mass.
  SceneBuilder& material(double young_modulus, double poisson_ratio, double mass_density = 0);
  SceneBuilder& gravity(const Point& g);
  SceneBuilder& fix_box(const std::array<double, 6>& box, const std::array<bool, 3>& axes = {true, true, true});
  SceneBuilder& fix_nodes(const std::vector<int>& nodes, const std::array<bool, 3>& axes = {true, true, true});
  SceneBuilder& add(const Cable& cable);
  SceneBuilder& add(const Cavity& cavity);
  SceneBuilder& add(const Effector& effector);
  SceneBuilder& add(const Sensor& sensor);
  SceneBuilder& task(Task task, Mode mode = Mode::Converged);

  /// The scene document as JSON text (a valid scene file without the mesh arrays).
  std::string text() const;
  /// Validates and returns the scene; Error naming the field on anything a file would be refused for.
  Scene build(const std::string& base_dir = ".", const std::string& name = "<scene built in code>") const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tendril::api
