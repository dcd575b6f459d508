#pragma once
// Model: the compiled robot (immutable, shared by any number of States and threads). State: one
// robot instance's configuration and the solver's per-instance data. Arrays come out as Eigen
// maps over the engine's own storage, valid while the State (or Model) lives and until the next
// solve changes them; copy them (RowsX3 x = state.displacement();) to keep a value.
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendril/scene.hpp"

namespace tendril {
struct Model;
struct State;
}  // namespace tendril

namespace tendril::api {

using ConstRowsX3Map = Eigen::Map<const RowsX3>;
using ConstTetsX4Map = Eigen::Map<const TetsX4>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXd>;

class State;

class Model {
 public:
  /// Compiles a scene: reads its mesh, maps its points, builds the tangent's pattern and analysis.
  explicit Model(const Scene& scene);

  int n_nodes() const;
  int n_tets() const;
  int n_free() const;  ///< free degrees of freedom
  int n_actuators() const;
  int n_effectors() const;
  int n_sensors() const;
  std::vector<std::string> actuator_names() const;
  std::vector<std::string> effector_names() const;
  std::vector<std::string> sensor_names() const;
  /// The index of an actuator, effector or sensor by name; Error (Usage) naming it when there is none.
  int actuator(const std::string& name) const;
  int effector(const std::string& name) const;
  int sensor(const std::string& name) const;
  /// Rest positions in the placed frame (n_nodes x 3) and the tetrahedra (n_tets x 4) in the
  /// engine's element order (positively oriented; Morton order, not the file's).
  ConstRowsX3Map rest_positions() const;
  ConstTetsX4Map tets() const;
  double total_mass() const;
  double length_scale() const;  ///< the bounding-box diagonal (relative tolerances use it)
  Task task() const;  ///< the scene's task and mode
  Mode mode() const;

  /// A fresh State at rest.
  State make_state() const;

  const std::shared_ptr<const tendril::Model>& engine() const { return model_; }
  // handles: copies share the compiled model; there is no move, which would leave an empty handle
  Model(const Model&) = default;
  Model& operator=(const Model&) = default;

 private:
  Model() = default;
  std::shared_ptr<const tendril::Model> model_;
  Task task_ = Task::Static;
  Mode mode_ = Mode::Converged;
  friend class State;
};

/// One robot instance. A State serves one thread at a time: a call on a State while another call
/// is using it is refused (Error, Usage).
class State {
 public:
  explicit State(const Model& model);
  /// A State moves (into a container, out of a function); the State moved from is empty: any call
  /// on it is a Usage error. Moving onto a State in use by another call is a Usage error too.
  State(State&&) noexcept;
  State& operator=(State&&);
  ~State();

  const Model& model() const { return model_; }

  /// Displacement from rest u (n_nodes x 3): a view of the engine's unknown, no copy.
  ConstRowsX3Map displacement() const;
  /// Positions rest + u (n_nodes x 3, computed).
  RowsX3 positions() const;
  /// Sets the displacement (a warm start, or a configuration to evaluate): n_nodes x 3, finite.
  void set_displacement(const Eigen::Ref<const RowsX3>& u);
  /// Actuator multipliers (tension, pressure) of the last solve: a view, no copy.
  ConstVectorMap lambda() const;

  /// Per-call inputs of the next solves, kept until changed or cleared: an imposed actuator value
  /// (force, displacement, pressure or volume growth: the actuator's valueType in the scene; an
  /// actuator without one is found by the inverse task and takes no value; NaN gives back the
  /// scene's), an effector goal, a sensor's measured length. They replace the scene's values, for
  /// every entry of a scene trajectory in solve(state, task, mode).
  void set_actuation(int actuator, double value);
  void set_goal(int effector, const Point& goal);
  void set_sensor_length(int sensor, double length);
  void clear_inputs();

  /// Back to a fresh State at rest (no inputs, no factor, no warm start), without reallocating.
  void reset();

  tendril::State& engine() { return *live(); }
  const tendril::State& engine() const { return *live(); }
  struct Tracking;  ///< what the API tracks about this State (engine/api/tracking.hpp)
  Tracking& tracking() const {
    live();
    return *tracking_;
  }

 private:
  tendril::State* live() const {
    if (!state_) throw Error(Error::Kind::Usage, "this State was moved from: use the State it was moved into");
    return state_.get();
  }
  Model model_;
  std::unique_ptr<tendril::State> state_;
  std::unique_ptr<Tracking> tracking_;
};

}  // namespace tendril::api
