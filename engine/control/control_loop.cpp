#include "engine/control/control_loop.hpp"
#include "engine/control/controller.hpp"

#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "solvers/qp.hpp"
#include "solvers/robustness.hpp"

namespace tendril {

namespace {

// The distance over the effector's controlled directions (useDirections).
double controlled_dist(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<bool, 3>& use) {
  double d = 0;
  for (int k = 0; k < 3; ++k)
    if (use[k]) d += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(d);
}

// The model's scene: every actuator unknown (the inverse and forward-kinematics tasks find them).
SceneDef model_scene(const SceneDef& s) {
  SceneDef m = s;
  for (ActuatorDef& a : m.actuators) {
    a.value_type = ValueType::Free;
    a.trajectory.clear();
  }
  for (EffectorDef& e : m.effectors) e.trajectory.clear();
  for (SensorDef& z : m.sensors) z.trajectory.clear(), z.target.reset();
  m.task = TaskKind::Inverse;
  m.mode = StaticMode::Converged;
  return m;
}

// The plant's scene: the scene with control.plant's differences, actuators taking the control input.
SceneDef plant_scene(const SceneDef& s, bool disturbed) {
  const ControlDef& c = s.control;
  SceneDef p = model_scene(s);
  for (ActuatorDef& a : p.actuators) {
    a.value_type = c.input;
    a.value = 0;
  }
  if (c.material) p.material = *c.material;
  if (p.material.mass_density) *p.material.mass_density *= c.mass_scale;
  if (p.material.total_mass) *p.material.total_mass *= c.mass_scale;
  if (c.young_scale != 1) {
    if (p.material.hyper) throw InputError(c.where + ".plant.youngModulusScale: applies to linear materials only (the scene's base material is hyperelastic)");
    p.material.young *= c.young_scale;
    for (MaterialRegionDef& r : p.materials) {
      if (r.hyper) throw InputError(c.where + ".plant.youngModulusScale: applies to linear materials only (a `materials` entry is hyperelastic)");
      r.young *= c.young_scale;
    }
  }
  for (double& g : p.gravity) g *= c.gravity_scale;
  p.loads.insert(p.loads.end(), c.payload.begin(), c.payload.end());
  if (disturbed) p.loads.insert(p.loads.end(), c.disturbance.begin(), c.disturbance.end());
  p.task = TaskKind::Forward;
  if (c.plant_dynamic) {
    p.task = TaskKind::Dynamic;
    p.dynamic = c.plant_motion;
    p.dynamic.steps = std::max(1, int(std::lround(c.period / c.plant_motion.dt)));
  }
  return p;
}

struct Solved {
  ConstrainedResult r;
  bool ok = false;
};

Solved solve_single(const Model& m, State& st, TaskKind task) {
  Solved s;
  s.r = solve_single_goal(m, st, task);
  s.ok = s.r.converged && !s.r.samples.empty();
  return s;
}

struct Limits {
  std::vector<double> lo, hi;
};
Limits input_limits(const SceneDef& s) {
  Limits l;
  for (const ActuatorDef& a : s.actuators) {
    const bool force = s.control.input == ValueType::Force;
    l.lo.push_back(force ? a.min_force : a.min_delta);
    l.hi.push_back(force ? a.max_force : a.max_delta);
  }
  return l;
}

// The plant with its actuators and sensors: dead zone, lag and limits on the way in,
// quantization and noise on the way out.
class Plant {
 public:
  Plant(const SceneDef& s, std::shared_ptr<const Model> calm, std::shared_ptr<const Model> disturbed)
      : c_(s.control), limits_(input_limits(s)), calm_(std::move(calm)), disturbed_(std::move(disturbed)),
        st_(calm_->make_state()), rng_(s.control.seed) {
    applied_.assign(s.actuators.size(), 0.0);
    held_.assign(s.actuators.size(), 0.0);
  }
  // Applies the command for this period and settles the plant; false when it did not converge
  // (the state stays the last converged one).
  bool step(int period, const std::vector<double>& command) {
    if (!switched_ && c_.disturbance_period >= 0 && period >= c_.disturbance_period && disturbed_) {
      State next = disturbed_->make_state();
      next.u = st_.u;  // same mesh and DOFs: a warm start
      st_ = std::move(next);
      switched_ = true;
    }
    const Model& m = switched_ ? *disturbed_ : *calm_;
    const double keep = c_.lag > 0 ? std::exp(-1.0 / c_.lag) : 0.0;
    for (std::size_t i = 0; i < command.size(); ++i) {
      if (std::abs(command[i] - held_[i]) > c_.dead_zone) held_[i] = command[i];
      const double target = std::clamp(held_[i], limits_.lo[i], limits_.hi[i]);
      applied_[i] = keep * applied_[i] + (1 - keep) * target;
      st_.imposed_override[i] = applied_[i];
    }
    if (c_.plant_dynamic) {  // one control period of motion, continuing from the last one's velocity
      const DynamicResult r = solve_dynamic(m, st_, {}, {}, &velocity_);
      const bool ok = !r.diverged && !r.samples.empty();
      if (!r.samples.empty() || last_.r.samples.empty()) last_.r = static_cast<const ConstrainedResult&>(r);
      last_.ok = ok;
      return ok;
    }
    Solved next = solve_single(m, st_, TaskKind::Forward);
    const bool ok = next.ok;
    if (!next.r.samples.empty() || last_.r.samples.empty()) last_ = std::move(next);  // else keep the last answer
    return ok;
  }
  std::vector<double> measure() {
    std::vector<double> s = last_.r.samples.back().sensor;
    std::normal_distribution<double> noise(0.0, 1.0);
    for (double& v : s) {
      if (c_.sensor_noise > 0) v += c_.sensor_noise * noise(rng_);
      if (c_.sensor_resolution > 0) v = std::round(v / c_.sensor_resolution) * c_.sensor_resolution;
    }
    return s;
  }
  std::array<double, 3> effector() const { return last_.r.samples.back().effector[0]; }
  const std::vector<double>& applied() const { return applied_; }

 private:
  const ControlDef& c_;
  Limits limits_;
  std::shared_ptr<const Model> calm_, disturbed_;
  State st_;
  std::mt19937_64 rng_;
  std::vector<double> applied_, held_, velocity_;
  Solved last_;
  bool switched_ = false;
};

ControllerSummary summarize(const std::string& name, const std::vector<ControlRow>& rows, const ControlDef& c,
                            const std::array<bool, 3>& use, const std::array<double, 3>& rest, double gamma) {
  ControllerSummary s;
  s.name = name;
  double sum2 = 0;
  for (const ControlRow& r : rows) {
    s.max_error = std::max(s.max_error, r.error);
    sum2 += r.error * r.error;
    s.saturated_periods += r.saturated;
    s.ratio_above_gamma += std::isfinite(r.inversion_ratio) && r.inversion_ratio > gamma;
    s.plant_failures += !r.plant_converged;
  }
  s.rms_error = rows.empty() ? 0 : std::sqrt(sum2 / double(rows.size()));
  s.final_error = rows.empty() ? 0 : rows.back().error;
  const int n = c.periods_per_target;
  double settle = 0;
  for (std::size_t t = 0; t < c.targets.size(); ++t) {
    const std::size_t b = t * n, e = std::min(rows.size(), b + n);
    if (b >= e) break;
    const ControlRow& last = rows[e - 1];
    s.steady_state_error = std::max(s.steady_state_error, last.error);
    for (std::size_t k = 0; k < last.measured.size(); ++k)
      s.steady_sensor_error = std::max(s.steady_sensor_error, std::abs(last.measured[k] - last.desired[k]));
    // the step from where the segment started to its target
    // the step from where the segment started (the rest position for the first) to its target
    const std::array<double, 3> from = b == 0 ? rest : rows[b - 1].effector, to = c.targets[t];
    const double step = controlled_dist(from, to, use);
    const double band = std::max(0.05 * step, last.error + std::max(c.sensor_resolution, 1e-12));
    std::size_t settled = b;
    for (std::size_t k = b; k < e; ++k)
      if (rows[k].error > band) settled = k + 1;
    settle = std::max(settle, double(settled - b) * c.period);
    if (step > 0) {
      std::array<double, 3> dir;
      for (int a = 0; a < 3; ++a) dir[a] = use[a] ? (to[a] - from[a]) / step : 0.0;
      for (std::size_t k = b; k < e; ++k) {
        double past = 0;
        for (int a = 0; a < 3; ++a) past += (rows[k].effector[a] - to[a]) * dir[a];
        s.overshoot = std::max(s.overshoot, past / step);
      }
    }
  }
  s.settling_time = settle;
  return s;
}

}  // namespace

ControlModels control_models(const SceneDef& scene) {
  const ControlDef& c = scene.control;
  if (!c.present) throw InputError(scene.path + ": the scene has no `control:` section (docs/control.md)");
  ControlModels cm;
  cm.model = build_model(model_scene(scene));
  SceneDef estimator_def = model_scene(scene);
  if (scene.sensors.size() >= scene.actuators.size()) estimator_def.epsilon = 0;
  cm.estimator = build_model(estimator_def);
  const Limits lim = input_limits(scene);
  cm.settings.kp = c.kp;
  cm.settings.ki = c.ki;
  cm.settings.input = c.input;
  cm.settings.lo = lim.lo;
  cm.settings.hi = lim.hi;
  cm.settings.max_variation = c.max_variation;
  return cm;
}

ControlOutcome run_control(const SceneDef& scene, const std::function<void(int, int)>& progress) {
  const ControlDef& c = scene.control;
  if (!c.present) throw InputError(scene.path + ": the scene has no `control:` section (docs/control.md)");
  const ControlModels cm = control_models(scene);
  const auto plant_calm = build_model(plant_scene(scene, false));
  const auto plant_disturbed = c.disturbance.empty() ? nullptr : build_model(plant_scene(scene, true));
  const int ns = int(scene.sensors.size());

  ControlOutcome o;
  for (const SensorDef& z : scene.sensors) o.sensors.push_back(z.name);
  for (const ActuatorDef& a : scene.actuators) o.actuators.push_back(a.name);
  const solvers::RobustnessResult bound = solvers::robustness_bound(c.kp, c.ki);
  o.max_gamma = bound.max_gamma;

  // The controller, and through its inverse model the reference for each target.
  SensorSpaceController controller(cm.model, cm.estimator, cm.settings);
  std::vector<Reference> refs;
  int unreached = 0;
  std::string unreached_list;
  for (const auto& t : c.targets) {
    refs.push_back(controller.reference(t));
    if (!refs.back().reached) {
      ++unreached;
      char b[120];
      std::snprintf(b, sizeof b, "%s%zu (%.3g away)", unreached_list.empty() ? "" : ", ", refs.size() - 1,
                    refs.back().goal_error);
      unreached_list += b;
    }
  }
  const int total = int(c.targets.size()) * c.periods_per_target;

  // Feedforward: the reference's actuation, open loop.
  {
    Plant plant(scene, plant_calm, plant_disturbed);
    for (int k = 0; k < total; ++k) {
      const int t = k / c.periods_per_target;
      ControlRow r;
      r.period = k;
      r.time = k * c.period;
      r.target_index = t;
      r.target = c.targets[t];
      r.command = refs[t].actuation;
      r.plant_converged = plant.step(k, r.command);
      r.applied = plant.applied();
      r.effector = plant.effector();
      r.estimate = refs[t].effector;
      r.error = controlled_dist(r.effector, r.target, scene.effectors[0].use);
      r.desired = refs[t].desired;
      r.measured = plant.measure();
      o.feedforward.push_back(std::move(r));
      if (progress) progress(k + 1, 2 * total);
    }
  }

  // Closed loop: feedforward of each target change plus the PI correction, allocated by the QP.
  {
    Plant plant(scene, plant_calm, plant_disturbed);
    Eigen::VectorXd predicted;
    std::vector<double> s_prev;
    for (int k = 0; k < total; ++k) {
      const int t = k / c.periods_per_target;
      if (k % c.periods_per_target == 0) controller.set_reference(refs[t]);
      ControlRow r;
      r.period = k;
      r.time = k * c.period;
      r.target_index = t;
      r.target = c.targets[t];
      r.command = controller.command();
      r.plant_converged = plant.step(k, r.command);
      r.applied = plant.applied();
      r.effector = plant.effector();
      r.error = controlled_dist(r.effector, r.target, scene.effectors[0].use);
      r.desired = refs[t].desired;
      r.measured = plant.measure();
      // the measured response to last period's correction (4.19): ds against the predicted J du,
      // only where the prediction stands well above what quantization and noise alone make of
      // ds (up to about sqrt(ns) times the resolution): they add at most ~0.25 to the ratio
      const double floor = 4 * std::sqrt(double(ns)) * std::max({c.sensor_resolution, c.sensor_noise, 1e-9});
      if (!s_prev.empty() && predicted.size() == ns && predicted.norm() > floor && k % c.periods_per_target != 0 &&
          k != c.disturbance_period) {
        Eigen::VectorXd ds(ns);
        for (int i = 0; i < ns; ++i) ds[i] = r.measured[i] - s_prev[i];
        r.inversion_ratio = (ds - predicted).norm() / predicted.norm();
      }
      const SensorSpaceController::Step st = controller.step(r.measured);
      r.estimate = st.estimate;
      r.saturated = st.saturated;
      predicted = st.predicted;
      s_prev = r.measured;
      o.closed_loop.push_back(std::move(r));
      if (progress) progress(total + k + 1, 2 * total);
    }
  }
  o.ff_summary = summarize("feedforward", o.feedforward, c, scene.effectors[0].use, scene.effectors[0].point, bound.max_gamma);
  o.cl_summary = summarize("closed_loop", o.closed_loop, c, scene.effectors[0].use, scene.effectors[0].point, bound.max_gamma);
  char buf[300];
  std::snprintf(buf, sizeof buf, "%d periods; final effector error feedforward %.4g, closed loop %.4g", total,
                o.ff_summary.final_error, o.cl_summary.final_error);
  o.status = buf;
  if (unreached)
    o.status += "; targets out of the model's reach (closest answers used): " + unreached_list;
  return o;
}

void write_control(const SceneDef& scene, const ControlOutcome& o, const std::string& out_dir) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  {
    const std::string tmp = out_dir + "/control.csv.tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) throw InputError(out_dir + ": cannot write control.csv");
    std::fprintf(f, "controller,period,time,target_index,target_x,target_y,target_z,effector_x,effector_y,effector_z,"
                    "error,estimate_x,estimate_y,estimate_z");
    for (const std::string& n : o.sensors) std::fprintf(f, ",desired_%s,measured_%s", n.c_str(), n.c_str());
    for (const std::string& n : o.actuators) std::fprintf(f, ",command_%s,applied_%s", n.c_str(), n.c_str());
    std::fprintf(f, ",inversion_ratio,ratio_above_gamma,saturated,plant_converged\n");
    for (const auto* rows : {&o.feedforward, &o.closed_loop})
      for (const ControlRow& r : *rows) {
        std::fprintf(f, "%s,%d,%.17g,%d", rows == &o.feedforward ? "feedforward" : "closed_loop", r.period, r.time,
                     r.target_index);
        for (double x : r.target) std::fprintf(f, ",%.17g", x);
        for (double x : r.effector) std::fprintf(f, ",%.17g", x);
        std::fprintf(f, ",%.17g", r.error);
        for (double x : r.estimate) std::fprintf(f, ",%.17g", x);
        for (std::size_t i = 0; i < r.measured.size(); ++i) std::fprintf(f, ",%.17g,%.17g", r.desired[i], r.measured[i]);
        for (std::size_t i = 0; i < r.command.size(); ++i) std::fprintf(f, ",%.17g,%.17g", r.command[i], r.applied[i]);
        std::fprintf(f, ",%.17g,%d,%d,%d\n", r.inversion_ratio,
                     std::isfinite(r.inversion_ratio) && r.inversion_ratio > o.max_gamma ? 1 : 0, r.saturated ? 1 : 0,
                     r.plant_converged ? 1 : 0);
      }
    if (std::fclose(f) != 0) throw InputError(out_dir + ": cannot write control.csv");
    fs::rename(tmp, out_dir + "/control.csv");
  }
  nlohmann::json j;
  j["scene"] = scene.path;
  j["status"] = o.status;
  const ControlDef& c = scene.control;
  j["controller"] = {{"kp", c.kp}, {"ki", c.ki}, {"period", c.period}, {"max_gamma", o.max_gamma}};
  j["plant"] = {{"youngModulusScale", c.young_scale}, {"gravityScale", c.gravity_scale},
                {"payload_loads", c.payload.size()}, {"sensorResolution", c.sensor_resolution},
                {"sensorNoise", c.sensor_noise}, {"seed", c.seed}, {"deadZone", c.dead_zone}, {"lag", c.lag},
                {"disturbance_period", c.disturbance_period}};
  for (const ControllerSummary* s : {&o.ff_summary, &o.cl_summary})
    j["controllers"][s->name] = {{"max_error", s->max_error},
                                 {"rms_error", s->rms_error},
                                 {"final_error", s->final_error},
                                 {"steady_state_error", s->steady_state_error},
                                 {"steady_sensor_error", s->steady_sensor_error},
                                 {"settling_time", s->settling_time},
                                 {"overshoot", s->overshoot},
                                 {"saturated_periods", s->saturated_periods},
                                 {"ratio_above_gamma_periods", s->ratio_above_gamma},
                                 {"plant_failures", s->plant_failures}};
  std::ofstream(out_dir + "/summary.json") << j.dump(2) << "\n";
}

}  // namespace tendril
