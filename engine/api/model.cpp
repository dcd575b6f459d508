// Public Model and State (include/tendril/model.hpp): handles over the engine's compiled Model
// and its per-instance State.
#include <cmath>

#include "engine/api/guard.hpp"
#include "engine/api/tracking.hpp"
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
}  // namespace

namespace detail {
void check_index(int i, int n, const char* what) {
  if (i < 0 || i >= n)
    usage(std::string(what) + " index " + std::to_string(i) + " out of range (the model has " + std::to_string(n) + ")");
}
}  // namespace detail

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
    tracking_ = std::make_unique<Tracking>();
    state_ = std::make_unique<tendril::State>(model.engine()->make_state());
    return 0;
  });
}
State::State(State&&) noexcept = default;
State& State::operator=(State&& o) {
  if (this == &o) return *this;
  if ((tracking_ && tracking_->busy) || (o.tracking_ && o.tracking_->busy))
    detail::usage("a State in use by another call cannot be moved onto or from");
  model_ = o.model_;
  state_ = std::move(o.state_);
  tracking_ = std::move(o.tracking_);
  return *this;
}
State::~State() = default;

ConstRowsX3Map State::displacement() const { return {live()->u.data(), model_.n_nodes(), 3}; }

RowsX3 State::positions() const {
  return detail::guarded([&] {
    const detail::InUse in_use(const_cast<State&>(*this));  // a copy: not while a solve writes u
    return RowsX3(model_.rest_positions() + displacement());
  });
}

void State::set_displacement(const Eigen::Ref<const RowsX3>& u) {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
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
    // nothing factored or linearized holds for this u
    state_->factor_valid = false;
    state_->factor_contraction = INFINITY;
    tracking_->compliance_valid = false;
    return 0;
  });
}

ConstVectorMap State::lambda() const { return {live()->lambda.data(), Eigen::Index(live()->lambda.size())}; }

namespace detail {

// The checks of the per-call inputs, apart from setting them (a call validates all its inputs
// before it changes any).
void check_actuation(const Model& model, int actuator, double value) {
  check_index(actuator, model.n_actuators(), "actuator");
  const ActuatorModel& a = model.engine()->constraints.actuators[actuator];
  if (std::isinf(value)) bad_argument("the value of actuator '" + a.name + "' is infinite");
  if (!std::isnan(value) && a.value_type == ValueType::Free)
    bad_argument("actuator '" + a.name + "' has no valueType in the scene: the inverse task finds its value, and a value "
                 "imposed on it would be ignored (give it a valueType to impose values)");
}
void check_goal(const Model& model, int effector, const Point& goal) {
  check_index(effector, model.n_effectors(), "effector");
  for (double v : goal)
    if (!std::isfinite(v)) bad_argument("the goal of effector '" + model.effector_names()[effector] + "' is not finite");
}
void check_sensor_length(const Model& model, int sensor, double length) {
  check_index(sensor, model.n_sensors(), "sensor");
  if (!(length > 0) || std::isinf(length))
    bad_argument("the length of sensor '" + model.sensor_names()[sensor] + "' must be finite and > 0");
}
void put_actuation(State& s, int actuator, double value) { s.engine().imposed_override[actuator] = value; }
void put_goal(State& s, int effector, const Point& goal) {
  tendril::State& st = s.engine();
  if (st.goal_override.empty()) st.goal_override.assign(s.model().n_effectors(), {NAN, NAN, NAN});
  st.goal_override[effector] = goal;
}
void put_sensor_length(State& s, int sensor, double length) { s.engine().sensor_override[sensor] = length; }

}  // namespace detail

void State::set_actuation(int actuator, double value) {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
    detail::check_actuation(model_, actuator, value);
    detail::put_actuation(*this, actuator, value);
    return 0;
  });
}

void State::set_goal(int effector, const Point& goal) {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
    detail::check_goal(model_, effector, goal);
    detail::put_goal(*this, effector, goal);
    return 0;
  });
}

void State::set_sensor_length(int sensor, double length) {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
    detail::check_sensor_length(model_, sensor, length);
    detail::put_sensor_length(*this, sensor, length);
    return 0;
  });
}

void State::clear_inputs() {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
    std::fill(state_->imposed_override.begin(), state_->imposed_override.end(), NAN);
    std::fill(state_->sensor_override.begin(), state_->sensor_override.end(), NAN);
    state_->goal_override.clear();
    return 0;
  });
}

void State::reset() {
  detail::guarded([&] {
    const detail::InUse in_use(*this);
    state_->reset();
    tracking_->stage = Tracking::Stage::NotBegun;
    tracking_->compliance_valid = false;
    return 0;
  });
}

}  // namespace tendril::api
