// Public Model and State (include/tendril/model.hpp): handles over the engine's compiled Model
// and its per-instance State.
#include <cmath>

#include "engine/api/guard.hpp"
#include "engine/api/scene_impl.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "tendril/model.hpp"

namespace tendril::api {

namespace {
int find_name(const std::vector<std::string>& names, const std::string& name, const char* what) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return int(i);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  detail::usage(std::string("no ") + what + " named '" + name + "' (the model has " + (list.empty() ? "none" : list) + ")");
}
void check_index(int i, int n, const char* what) {
  if (i < 0 || i >= n)
    detail::usage(std::string(what) + " index " + std::to_string(i) + " out of range (the model has " + std::to_string(n) + ")");
}
}  // namespace

Model::Model(const Scene& scene) {
  detail::guarded([&] {
    const Scene::Impl& s = scene.impl();
    model_ = s.mesh ? build_model(s.def, *s.mesh) : build_model(s.def);
    task_ = detail::api_task(s.def.task);
    mode_ = s.def.mode == StaticMode::Steps ? Mode::Steps : Mode::Converged;
    return 0;
  });
}

int Model::n_nodes() const { return model_->n_nodes; }
int Model::n_tets() const { return model_->n_tets; }
int Model::n_free() const { return model_->n_free; }
int Model::n_actuators() const { return model_->constraints.n_actuators(); }
int Model::n_effectors() const { return int(model_->constraints.effectors.size()); }
int Model::n_sensors() const { return int(model_->constraints.sensors.size()); }
std::vector<std::string> Model::actuator_names() const {
  std::vector<std::string> n;
  for (const auto& a : model_->constraints.actuators) n.push_back(a.name);
  return n;
}
std::vector<std::string> Model::effector_names() const {
  std::vector<std::string> n;
  for (const auto& e : model_->constraints.effectors) n.push_back(e.name);
  return n;
}
std::vector<std::string> Model::sensor_names() const {
  std::vector<std::string> n;
  for (const auto& s : model_->constraints.sensors) n.push_back(s.name);
  return n;
}
int Model::actuator(const std::string& name) const { return find_name(actuator_names(), name, "actuator"); }
int Model::effector(const std::string& name) const { return find_name(effector_names(), name, "effector"); }
int Model::sensor(const std::string& name) const { return find_name(sensor_names(), name, "sensor"); }
ConstRowsX3Map Model::rest_positions() const { return {model_->rest.data(), model_->n_nodes, 3}; }
ConstTetsX4Map Model::tets() const { return {model_->tets.data(), model_->n_tets, 4}; }
double Model::total_mass() const { return model_->total_mass; }
double Model::length_scale() const { return model_->length_scale; }
Task Model::task() const { return task_; }
Mode Model::mode() const { return mode_; }
State Model::make_state() const { return State(*this); }

State::State(const Model& model) : model_(model) {
  detail::guarded([&] {
    state_ = std::make_unique<tendril::State>(model.engine()->make_state());
    return 0;
  });
}
State::State(State&&) noexcept = default;
State& State::operator=(State&&) noexcept = default;
State::~State() = default;

ConstRowsX3Map State::displacement() const { return {state_->u.data(), model_.n_nodes(), 3}; }

RowsX3 State::positions() const { return model_.rest_positions() + displacement(); }

void State::set_displacement(const Eigen::Ref<const RowsX3>& u) {
  if (u.rows() != model_.n_nodes())
    detail::bad_argument("set_displacement: " + std::to_string(u.rows()) + " rows for a model of " +
                         std::to_string(model_.n_nodes()) + " nodes");
  if (!u.allFinite()) detail::bad_argument("set_displacement: the displacement has a non-finite entry");
  const tendril::Model& m = *model_.engine();
  for (int n = 0; n < m.n_nodes; ++n)
    for (int a = 0; a < 3; ++a)
      if (m.free_index[3 * n + a] < 0 && u(n, a) != state_->u[3 * n + a])
        detail::bad_argument("set_displacement: node " + std::to_string(n) + " is fixed along " + "xyz"[a] +
                             " (its displacement there is imposed, now " + std::to_string(state_->u[3 * n + a]) + ")");
  Eigen::Map<RowsX3>(state_->u.data(), model_.n_nodes(), 3) = u;
  // nothing factored holds for this u
  state_->factor_valid = false;
  state_->factor_contraction = INFINITY;
}

ConstVectorMap State::lambda() const { return {state_->lambda.data(), Eigen::Index(state_->lambda.size())}; }

void State::set_actuation(int actuator, double value) {
  check_index(actuator, model_.n_actuators(), "actuator");
  if (std::isinf(value)) detail::bad_argument("set_actuation: the value of actuator '" + model_.actuator_names()[actuator] + "' is infinite");
  state_->imposed_override[actuator] = value;
}

void State::set_goal(int effector, const Point& goal) {
  check_index(effector, model_.n_effectors(), "effector");
  for (double v : goal)
    if (!std::isfinite(v)) detail::bad_argument("set_goal: the goal of effector '" + model_.effector_names()[effector] + "' is not finite");
  if (state_->goal_override.empty()) state_->goal_override.assign(model_.n_effectors(), {NAN, NAN, NAN});
  state_->goal_override[effector] = goal;
}

void State::set_sensor_length(int sensor, double length) {
  check_index(sensor, model_.n_sensors(), "sensor");
  if (!(length > 0) || std::isinf(length))
    detail::bad_argument("set_sensor_length: the length of sensor '" + model_.sensor_names()[sensor] + "' must be finite and > 0");
  state_->sensor_override[sensor] = length;
}

void State::clear_inputs() {
  std::fill(state_->imposed_override.begin(), state_->imposed_override.end(), NAN);
  std::fill(state_->sensor_override.begin(), state_->sensor_override.end(), NAN);
  state_->goal_override.clear();
}

void State::reset() { state_->reset(); }

}  // namespace tendril::api
