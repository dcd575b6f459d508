// Public scenes (include/tendril/scene.hpp): files, text and SceneBuilder all go through
// parse_scene, the loader `tendril run` uses.
#include <cmath>
#include <cstdlib>
#include <mutex>

#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "solvers/cholesky.hpp"

#include "engine/api/guard.hpp"
#include "engine/api/scene_impl.hpp"

namespace tendril::api {

namespace detail {
void init_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!std::getenv("TENDRIL_KEEP_BLAS_THREADS")) solvers::set_blas_threads(1);
    const auto current = spdlog::default_logger();
    if (current && current->name().empty()) {  // spdlog's own default (stdout): not set by the embedder
      // named "tendril.api", so that a logger "tendril" of the embedder's keeps its registry entry
      auto logger = std::make_shared<spdlog::logger>("tendril.api", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
      logger->set_pattern("tendril %^%l%$: %v");
      logger->set_level(spdlog::level::warn);
      spdlog::set_default_logger(logger);
    }
  });
}

TaskKind engine_task(Task t) {
  switch (t) {
    case Task::Static: return TaskKind::Static;
    case Task::Forward: return TaskKind::Forward;
    case Task::Inverse: return TaskKind::Inverse;
    case Task::ForwardKinematics: return TaskKind::ForwardKinematics;
    case Task::Dynamic: return TaskKind::Dynamic;
  }
  bad_argument("task: not one of Task's values");
}
Task api_task(TaskKind t) {
  switch (t) {
    case TaskKind::Static: return Task::Static;
    case TaskKind::Forward: return Task::Forward;
    case TaskKind::Inverse: return Task::Inverse;
    case TaskKind::ForwardKinematics: return Task::ForwardKinematics;
    case TaskKind::Dynamic: return Task::Dynamic;
  }
  return Task::Static;
}
}  // namespace detail

namespace {

// The mesh arrays, checked the way the mesh readers check a file: shapes, finite coordinates,
// indices in range.
std::shared_ptr<const TetMesh> mesh_from_arrays(const Eigen::Ref<const RowsX3>& nodes, const Eigen::Ref<const TetsX4>& tets,
                                                const std::vector<int32_t>& regions, const std::string& name) {
  const std::string where = name + ": mesh arrays: ";
  if (nodes.rows() < 4) detail::bad_argument(where + "nodes has " + std::to_string(nodes.rows()) + " rows; a tetrahedral mesh needs at least 4");
  if (tets.rows() < 1) detail::bad_argument(where + "tets has no rows; the mesh needs at least one tetrahedron");
  if (!regions.empty() && Eigen::Index(regions.size()) != tets.rows())
    detail::bad_argument(where + "regions has " + std::to_string(regions.size()) + " entries for " + std::to_string(tets.rows()) +
                         " tetrahedra (one tag per tetrahedron, or none)");
  auto mesh = std::make_shared<TetMesh>();
  mesh->source = name + " (mesh arrays)";
  mesh->nodes.resize(3 * nodes.rows());
  for (Eigen::Index i = 0; i < nodes.rows(); ++i)
    for (int a = 0; a < 3; ++a) {
      const double v = nodes(i, a);
      if (!std::isfinite(v)) detail::bad_argument(where + "nodes[" + std::to_string(i) + "][" + std::to_string(a) + "] is not finite");
      mesh->nodes[3 * i + a] = v;
    }
  mesh->tets.resize(4 * tets.rows());
  for (Eigen::Index t = 0; t < tets.rows(); ++t)
    for (int k = 0; k < 4; ++k) {
      const int32_t v = tets(t, k);
      if (v < 0 || v >= nodes.rows())
        detail::bad_argument(where + "tets[" + std::to_string(t) + "][" + std::to_string(k) + "] = " + std::to_string(v) +
                             " is not a node index (0 to " + std::to_string(nodes.rows() - 1) + ")");
      mesh->tets[4 * t + k] = v;
    }
  mesh->region = regions.empty() ? std::vector<int32_t>(tets.rows(), 0) : regions;
  return mesh;
}

}  // namespace

Scene Scene::load(const std::string& path) {
  return detail::guarded([&] {
    auto impl = std::make_shared<Impl>();
    impl->def = load_scene(path);
    return Scene(impl);
  });
}

Scene Scene::parse(const std::string& text, const std::string& base_dir, const std::string& name) {
  return detail::guarded([&] {
    auto impl = std::make_shared<Impl>();
    impl->def = parse_scene(text, name, base_dir, false);
    return Scene(impl);
  });
}

Scene Scene::parse(const std::string& text, const Eigen::Ref<const RowsX3>& nodes, const Eigen::Ref<const TetsX4>& tets,
                   const std::vector<int32_t>& regions, const std::string& base_dir, const std::string& name) {
  return detail::guarded([&] {
    auto impl = std::make_shared<Impl>();
    impl->mesh = mesh_from_arrays(nodes, tets, regions, name);
    impl->def = parse_scene(text, name, base_dir, true);
    return Scene(impl);
  });
}

const std::string& Scene::name() const { return impl_->def.path; }
Task Scene::task() const { return detail::api_task(impl_->def.task); }
Mode Scene::mode() const { return impl_->def.mode == StaticMode::Steps ? Mode::Steps : Mode::Converged; }
std::vector<std::string> Scene::actuator_names() const {
  std::vector<std::string> n;
  for (const auto& a : impl_->def.actuators) n.push_back(a.name);
  return n;
}
std::vector<std::string> Scene::effector_names() const {
  std::vector<std::string> n;
  for (const auto& e : impl_->def.effectors) n.push_back(e.name);
  return n;
}
std::vector<std::string> Scene::sensor_names() const {
  std::vector<std::string> n;
  for (const auto& s : impl_->def.sensors) n.push_back(s.name);
  return n;
}

// ---- SceneBuilder ----

struct SceneBuilder::Impl {
  nlohmann::json doc = nlohmann::json::object();
  bool has_arrays = false;
  RowsX3 nodes;
  TetsX4 tets;
  std::vector<int32_t> regions;
};

SceneBuilder::SceneBuilder() : impl_(std::make_unique<Impl>()) {}
SceneBuilder::SceneBuilder(const SceneBuilder& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
SceneBuilder& SceneBuilder::operator=(const SceneBuilder& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
SceneBuilder::~SceneBuilder() = default;

namespace {
// JSON has no NaN or infinity (nlohmann would write null, which the loader reads as an absent key):
// a non-finite number is refused by name instead of falling back to a default unseen.
double finite(double v, const std::string& what) {
  if (!std::isfinite(v))
    detail::bad_argument("SceneBuilder: " + what + " is not finite (" + std::to_string(v) +
                         "); leave an optional limit empty for none");
  return v;
}
nlohmann::json to_json(const SceneBuilder::Value& v, const std::string& key) {
  if (const double* d = std::get_if<double>(&v)) finite(*d, key);
  if (const auto* l = std::get_if<std::vector<double>>(&v))
    for (double x : *l) finite(x, key);
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}
nlohmann::json point_json(const Point& p, const std::string& what) {
  return nlohmann::json::array({finite(p[0], what), finite(p[1], what), finite(p[2], what)});
}
nlohmann::json points_json(const std::vector<Point>& ps, const std::string& what) {
  nlohmann::json a = nlohmann::json::array();
  for (std::size_t i = 0; i < ps.size(); ++i) a.push_back(point_json(ps[i], what + "[" + std::to_string(i) + "]"));
  return a;
}
// The list `key` of the document, made one if absent; Error if the key holds something else.
nlohmann::json& list(nlohmann::json& doc, const std::string& key) {
  nlohmann::json& l = doc[key];
  if (l.is_null()) l = nlohmann::json::array();
  if (!l.is_array()) detail::bad_argument("SceneBuilder: '" + key + "' was set to a value that is not a list");
  return l;
}
nlohmann::json axes_json(const std::array<bool, 3>& axes) {
  nlohmann::json a = nlohmann::json::array();
  const char* names[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i)
    if (axes[i]) a.push_back(names[i]);
  return a;
}
}  // namespace

SceneBuilder& SceneBuilder::set(const std::string& key, const Value& value) {
  if (key.empty()) detail::bad_argument("SceneBuilder::set: the key is empty");
  nlohmann::json* at = &impl_->doc;
  std::size_t from = 0;
  for (;;) {
    const std::size_t dot = key.find('.', from);
    const std::string part = key.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (part.empty()) detail::bad_argument("SceneBuilder::set: '" + key + "' has an empty part");
    if (!at->is_object()) detail::bad_argument("SceneBuilder::set: '" + key + "': '" + part + "' is inside a value that is not a mapping");
    if (dot == std::string::npos) {
      (*at)[part] = to_json(value, key);
      return *this;
    }
    at = &(*at)[part];
    if (at->is_null()) *at = nlohmann::json::object();
    from = dot + 1;
  }
}

SceneBuilder& SceneBuilder::append(const std::string& list, const std::string& json_mapping) {
  nlohmann::json entry;
  try {
    entry = nlohmann::json::parse(json_mapping);
  } catch (const nlohmann::json::exception& e) {
    detail::bad_argument("SceneBuilder::append('" + list + "'): not JSON: " + e.what());
  }
  if (!entry.is_object()) detail::bad_argument("SceneBuilder::append('" + list + "'): an entry is a JSON mapping {...}");
  detail::guarded([&] {
    tendril::api::list(impl_->doc, list).push_back(std::move(entry));
    return 0;
  });
  return *this;
}

SceneBuilder& SceneBuilder::mesh_file(const std::string& path) {
  impl_->has_arrays = false;
  impl_->doc["mesh"] = path;
  return *this;
}

SceneBuilder& SceneBuilder::mesh(const Eigen::Ref<const RowsX3>& nodes, const Eigen::Ref<const TetsX4>& tets,
                                 const std::vector<int32_t>& regions) {
  impl_->doc.erase("mesh");
  impl_->has_arrays = true;
  impl_->nodes = nodes;
  impl_->tets = tets;
  impl_->regions = regions;
  return *this;
}

SceneBuilder& SceneBuilder::units(const std::string& units) {
  impl_->doc["units"] = units;
  return *this;
}

SceneBuilder& SceneBuilder::material(double young_modulus, double poisson_ratio, double mass_density) {
  nlohmann::json m = {{"youngModulus", finite(young_modulus, "material youngModulus")},
                      {"poissonRatio", finite(poisson_ratio, "material poissonRatio")}};
  if (finite(mass_density, "material massDensity") > 0) m["massDensity"] = mass_density;
  impl_->doc["material"] = m;
  return *this;
}

SceneBuilder& SceneBuilder::gravity(const Point& g) {
  impl_->doc["gravity"] = point_json(g, "gravity");
  return *this;
}

SceneBuilder& SceneBuilder::fix_box(const std::array<double, 6>& box, const std::array<bool, 3>& axes) {
  for (double v : box) finite(v, "fix_box box");
  nlohmann::json f = {{"box", box}};
  if (!(axes[0] && axes[1] && axes[2])) f["axes"] = axes_json(axes);
  list(impl_->doc, "fixed").push_back(f);
  return *this;
}

SceneBuilder& SceneBuilder::fix_nodes(const std::vector<int>& nodes, const std::array<bool, 3>& axes) {
  nlohmann::json f = {{"nodes", nodes}};
  if (!(axes[0] && axes[1] && axes[2])) f["axes"] = axes_json(axes);
  list(impl_->doc, "fixed").push_back(f);
  return *this;
}

SceneBuilder& SceneBuilder::add(const Cable& c) {
  const std::string what = "cable '" + c.name + "' ";
  nlohmann::json a = {{"type", "cable"}, {"points", points_json(c.points, what + "points")}};
  if (!c.name.empty()) a["name"] = c.name;
  if (c.pull_point)
    a["pullPoint"] = point_json(*c.pull_point, what + "pull_point");
  else
    a["hasPullPoint"] = false;
  if (c.value_type != Cable::Value::Free) {
    a["valueType"] = c.value_type == Cable::Value::Force ? "force" : "displacement";
    a["value"] = finite(c.value, what + "value");
  }
  if (c.min_force) a["minForce"] = finite(*c.min_force, what + "min_force");
  if (c.max_force) a["maxForce"] = finite(*c.max_force, what + "max_force");
  if (c.max_positive_disp) a["maxPositiveDisp"] = finite(*c.max_positive_disp, what + "max_positive_disp");
  if (c.max_negative_disp) a["maxNegativeDisp"] = finite(*c.max_negative_disp, what + "max_negative_disp");
  list(impl_->doc, "actuators").push_back(a);
  return *this;
}

SceneBuilder& SceneBuilder::add(const Cavity& c) {
  const std::string what = "cavity '" + c.name + "' ";
  nlohmann::json a = {{"type", "cavity"}};
  if (!c.name.empty()) a["name"] = c.name;
  if (!c.surface.empty()) a["surface"] = c.surface;
  if (!c.surface_region.empty()) a["surfaceRegion"] = c.surface_region;
  if (c.value_type != Cavity::Value::Free) {
    a["valueType"] = c.value_type == Cavity::Value::Pressure ? "pressure" : "volumeGrowth";
    a["value"] = finite(c.value, what + "value");
  }
  if (c.min_pressure) a["minPressure"] = finite(*c.min_pressure, what + "min_pressure");
  if (c.max_pressure) a["maxPressure"] = finite(*c.max_pressure, what + "max_pressure");
  if (c.min_volume_growth) a["minVolumeGrowth"] = finite(*c.min_volume_growth, what + "min_volume_growth");
  if (c.max_volume_growth) a["maxVolumeGrowth"] = finite(*c.max_volume_growth, what + "max_volume_growth");
  list(impl_->doc, "actuators").push_back(a);
  return *this;
}

SceneBuilder& SceneBuilder::add(const Effector& e) {
  const std::string what = "effector '" + e.name + "' ";
  nlohmann::json a = {{"point", point_json(e.point, what + "point")}};
  if (!e.name.empty()) a["name"] = e.name;
  if (e.goal) a["effectorGoal"] = point_json(*e.goal, what + "goal");
  if (!(e.use_directions[0] && e.use_directions[1] && e.use_directions[2]))
    a["useDirections"] = {int(e.use_directions[0]), int(e.use_directions[1]), int(e.use_directions[2])};
  list(impl_->doc, "effectors").push_back(a);
  return *this;
}

SceneBuilder& SceneBuilder::add(const Sensor& s) {
  const std::string what = "sensor '" + s.name + "' ";
  nlohmann::json a = {{"type", "length"}, {"points", points_json(s.points, what + "points")}};
  if (!s.name.empty()) a["name"] = s.name;
  if (s.target_length) a["targetLength"] = finite(*s.target_length, what + "target_length");
  list(impl_->doc, "sensors").push_back(a);
  return *this;
}

SceneBuilder& SceneBuilder::task(Task task, Mode mode) {
  static const char* names[] = {"static", "forward", "inverse", "forward_kinematics", "dynamic"};
  impl_->doc["task"] = names[int(task)];
  impl_->doc["mode"] = mode == Mode::Steps ? "steps" : "converged";
  return *this;
}

std::string SceneBuilder::text() const {
  return detail::guarded([&] {
    try {
      return impl_->doc.dump(2, ' ', false, nlohmann::json::error_handler_t::strict);
    } catch (const nlohmann::json::exception& e) {
      detail::bad_argument(std::string("SceneBuilder: a name or text in the scene is not UTF-8 (") + e.what() + ")");
    }
  });
}

Scene SceneBuilder::build(const std::string& base_dir, const std::string& name) const {
  if (impl_->has_arrays) return Scene::parse(text(), impl_->nodes, impl_->tets, impl_->regions, base_dir, name);
  return Scene::parse(text(), base_dir, name);
}

}  // namespace tendril::api
