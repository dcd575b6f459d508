#include "engine/server/session.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "engine/control/cc_baseline.hpp"
#include "engine/control/control_loop.hpp"
#include "engine/control/controller.hpp"
#include "engine/error.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

namespace {

using json = nlohmann::json;

// A request that cannot be served: its code and message go back in the error reply.
struct Refusal {
  std::string code, message;
};

[[noreturn]] void refuse(const std::string& code, const std::string& message) { throw Refusal{code, message}; }

std::vector<double> numbers(const json& req, const char* key, std::size_t n) {
  if (!req.contains(key)) refuse("bad_field", std::string("'") + key + "' is required");
  const json& v = req[key];
  if (!v.is_array() || v.size() != n)
    refuse("bad_field", std::string("'") + key + "' must be a list of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (const json& x : v) {
    if (!x.is_number()) refuse("bad_field", std::string("'") + key + "' must hold numbers only");
    const double d = x.get<double>();
    if (!std::isfinite(d)) refuse("bad_field", std::string("'") + key + "' must hold finite numbers");
    out.push_back(d);
  }
  return out;
}

double positive(const json& req, const char* key) {
  if (!req.contains(key) || !req[key].is_number()) refuse("bad_field", std::string("'") + key + "' must be a number");
  const double d = req[key].get<double>();
  if (!std::isfinite(d) || !(d > 0)) refuse("bad_field", std::string("'") + key + "' must be positive");
  return d;
}

json point(const std::array<double, 3>& p) { return json::array({p[0], p[1], p[2]}); }

}  // namespace

struct Session::Impl {
  std::string scene_path;
  SceneDef scene;
  std::unique_ptr<ControlModels> models;
  std::unique_ptr<SensorSpaceController> controller;
  long periods = 0;
  SensorSpaceController::Step last;
  std::vector<double> rest_length;  ///< per sensor, along its points in the scene

  void load(const std::string& path) {
    SceneDef s = load_scene(path);
    if (s.effectors.empty() || s.sensors.empty() || s.actuators.empty())
      throw InputError(path + ": the server controls in sensor space: the scene needs an effector, sensors and actuators");
    if (!s.control.present) {  // the controller's defaults, the actuators' limits
      s.control.present = true;
      s.control.where = path + ": control";
    }
    auto m = std::make_unique<ControlModels>(control_models(s));
    auto c = std::make_unique<SensorSpaceController>(m->model, m->estimator, m->settings);
    rest_length.clear();
    for (const SensorDef& z : s.sensors) rest_length.push_back(polyline_length(z.points));
    scene = std::move(s);
    models = std::move(m);
    controller = std::move(c);
    scene_path = path;
    periods = 0;
  }

  json names() const {
    json j;
    j["scene"] = scene_path;
    j["sensors"] = json::array();
    for (const SensorDef& z : scene.sensors) j["sensors"].push_back(z.name);
    j["actuators"] = json::array();
    for (const ActuatorDef& a : scene.actuators) j["actuators"].push_back(a.name);
    j["effectors"] = json::array();
    for (const EffectorDef& e : scene.effectors) j["effectors"].push_back(e.name);
    j["input"] = scene.control.input == ValueType::Force ? "force" : "displacement";
    j["kp"] = controller->settings().kp;
    j["ki"] = controller->settings().ki;
    return j;
  }

  void need_scene() const {
    if (!controller) refuse("out_of_order", "no scene is loaded: send 'load' first");
  }
};

Session::Session(const std::string& scene_path, std::size_t max_message)
    : impl_(std::make_unique<Impl>()), max_message_(max_message) {
  if (!scene_path.empty()) impl_->load(scene_path);  // InputError: the caller reports it
}

Session::~Session() = default;

std::string Session::reject(const std::string& code, const std::string& message) {
  ++requests_;
  ++errors_;
  json reply;
  reply["v"] = kProtocolVersion;
  reply["ok"] = false;
  reply["error"] = {{"code", code}, {"message", message}};
  return reply.dump();
}

std::string Session::handle(const std::string& text) {
  ++requests_;
  json reply;
  reply["v"] = kProtocolVersion;
  std::string type;
  try {
    if (text.size() > max_message_)
      refuse("too_large", "the request has " + std::to_string(text.size()) + " bytes; the limit is " +
                              std::to_string(max_message_));
    json req;
    try {
      req = json::parse(text);
    } catch (const json::exception& e) {  // a syntax error, or a number out of range (1e999)
      refuse("bad_json", std::string("not JSON: ") + e.what());
    }
    if (!req.is_object()) refuse("bad_message", "a request is a JSON object with 'v' and 'type'");
    if (!req.contains("v") || !req["v"].is_number_integer()) refuse("bad_message", "'v' (the protocol version) is required");
    if (req["v"].get<long>() != kProtocolVersion)
      refuse("bad_version", "protocol version " + req["v"].dump() + " is not served; this server speaks " +
                                std::to_string(kProtocolVersion));
    if (!req.contains("type") || !req["type"].is_string()) refuse("bad_message", "'type' (a string) is required");
    type = req["type"].get<std::string>();
    reply["type"] = type;
    Impl& s = *impl_;
    if (type == "hello") {
      reply["server"] = "tendril";
      reply["protocol"] = kProtocolVersion;
      reply["loaded"] = bool(s.controller);
      if (s.controller) reply.update(s.names());
    } else if (type == "load") {
      if (!req.contains("scene") || !req["scene"].is_string()) refuse("bad_field", "'scene' (a file path) is required");
      try {
        s.load(req["scene"].get<std::string>());
      } catch (const InputError& e) {
        refuse("bad_scene", e.what());
      }
      reply.update(s.names());
    } else if (type == "set_target") {
      s.need_scene();
      const std::vector<double> t = numbers(req, "target", 3);
      const Reference r = s.controller->reference({t[0], t[1], t[2]});
      s.controller->set_reference(r);
      reply["desired"] = r.desired;
      reply["feedforward"] = r.actuation;
      reply["command"] = s.controller->command();
      reply["reached"] = r.reached;
      reply["goal_error"] = r.goal_error;
      reply["model_effector"] = point(r.effector);
    } else if (type == "measure") {
      s.need_scene();
      if (!s.controller->has_reference()) refuse("out_of_order", "no target is set: send 'set_target' first");
      const std::vector<double> l = numbers(req, "lengths", s.scene.sensors.size());
      for (std::size_t i = 0; i < l.size(); ++i)
        if (!(l[i] > 0) || l[i] > 10 * s.rest_length[i])
          refuse("bad_field", "'lengths'[" + std::to_string(i) + "] = " + json(l[i]).dump() + " for sensor '" +
                                  s.scene.sensors[i].name + "' is not a length it can read (0 to 10 times its rest length " +
                                  json(s.rest_length[i]).dump() + ")");
      s.last = s.controller->step(l);
      ++s.periods;
      reply["command"] = s.last.command;
      reply["estimate"] = point(s.last.estimate);
      reply["saturated"] = s.last.saturated;
      reply["estimator_converged"] = s.last.estimator_converged;
      reply["period"] = s.periods;
    } else if (type == "get_state") {
      s.need_scene();
      reply["periods"] = s.periods;
      reply["command"] = s.controller->command();
      const Eigen::VectorXd& h = s.controller->integral();
      reply["integral"] = std::vector<double>(h.data(), h.data() + h.size());
      reply["has_target"] = s.controller->has_reference();
      if (s.controller->has_reference()) {
        reply["target"] = point(s.controller->current().target);
        reply["desired"] = s.controller->current().desired;
      }
      if (s.periods > 0) reply["estimate"] = point(s.last.estimate);
    } else if (type == "set_gains") {
      s.need_scene();
      const double kp = positive(req, "kp"), ki = positive(req, "ki");
      s.controller->set_gains(kp, ki);  // the command and the target stay, the integral restarts
      reply["kp"] = kp;
      reply["ki"] = ki;
    } else if (type == "shutdown") {
      shutdown_ = true;
    } else {
      refuse("unknown_type", "'" + type.substr(0, 64) +
                                 "' is not a request type (hello, load, set_target, measure, get_state, set_gains, shutdown)");
    }
    reply["ok"] = true;
  } catch (const Refusal& r) {
    ++errors_;
    reply["ok"] = false;
    reply["error"] = {{"code", r.code}, {"message", r.message.substr(0, 2000)}};
  } catch (const std::exception& e) {  // a solve that failed, an engine error: reported, the session goes on
    ++errors_;
    reply["ok"] = false;
    reply["error"] = {{"code", dynamic_cast<const InputError*>(&e) ? "bad_input" : "solve_failed"},
                      {"message", std::string(e.what()).substr(0, 2000)}};
  }
  return reply.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace tendril
