#include "engine/output/write_constrained.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "engine/model.hpp"
#include "engine/output/write_results.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"

namespace tendril {

namespace {

nlohmann::json block(const std::vector<double>& w, int k, int r0, int nr, int c0, int nc) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < nr; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < nc; ++j) row.push_back(w[std::size_t(c0 + j) * k + (r0 + i)]);
    rows.push_back(row);
  }
  return rows;
}

const char* value_type_name(const ActuatorModel& d) {
  switch (d.value_type) {
    case ValueType::Force: return vocabulary(d.type).force_value;
    case ValueType::Displacement: return vocabulary(d.type).delta_value;
    case ValueType::Free: break;
  }
  return "free";
}

}  // namespace

void add_constrained_json(nlohmann::json& j, const Model& m, const State& st, const ConstrainedResult& r) {
  using nlohmann::json;
  const ConstraintSet& c = m.constraints;
  if (r.samples.empty()) return;
  const ConstraintSample& s = r.samples.back();
  json acts = json::array();
  for (int i = 0; i < c.n_actuators(); ++i) {
    const ActuatorModel& d = c.actuators[i];
    const step::ActiveLimit l = i < int(s.limit.size()) ? s.limit[i] : step::ActiveLimit::None;
    json a = {{"name", d.name}, {"type", vocabulary(d.type).type},
              {"valueType", value_type_name(d)}, {"lambda", s.lambda[i]}, {"delta", s.delta[i]},
              {"limit", l == step::ActiveLimit::None ? json() : json(limit_key(m, i, l))}};
    a[vocabulary(d.type).measure] = s.measure[i];
    acts.push_back(a);
  }
  j["actuators"] = acts;
  json effs = json::array();
  for (std::size_t e = 0; e < c.effectors.size(); ++e) {
    double err = 0;
    for (int k = 0; k < 3; ++k)
      if (c.effectors[e].use[k]) err += std::pow(s.effector[e][k] - s.goals[e][k], 2);
    effs.push_back({{"name", c.effectors[e].name}, {"position", s.effector[e]}, {"goal", s.goals[e]},
                    {"error", std::sqrt(err)}, {"useDirections", c.effectors[e].use}});
  }
  j["effectors"] = effs;
  json sens = json::array();
  for (std::size_t i = 0; i < c.sensors.size(); ++i) sens.push_back({{"name", c.sensors[i].name}, {"length", s.sensor[i]}});
  j["sensors"] = sens;
  const int k = c.n_rows(), ne = c.n_effector_rows(), na = c.n_actuators(), ns = int(c.sensors.size());
  j["W"] = {{"note", r.spec.task == TaskKind::Dynamic
                         ? "W = H A^-1 H^T with A the last time step's matrix (stiffness, damping and the mass term "
                           "(1 + dt r_M) / dt^2 M): the per-step compliance, not the static H K^-1 H^T, and the "
                           "kinematic_jacobian below is that step's sensitivity; rows and columns: 3 per effector "
                           "(x, y, z), then actuators, then sensors"
                         : "W = H K^-1 H^T at the last step's x_free; rows and columns: 3 per effector (x, y, z), "
                           "then actuators, then sensors"},
            {"W_ee", block(r.w, k, 0, ne, 0, ne)},
            {"W_ea", block(r.w, k, 0, ne, ne, na)},
            {"W_aa", block(r.w, k, ne, na, ne, na)},
            {"W_sa", block(r.w, k, ne + na, ns, ne, na)}};
  if (ne > 0 && na > 0) {
    const std::vector<double> jac = kinematic_jacobian(m, st);
    json rows = json::array();
    for (int i = 0; i < ne; ++i) {
      json row = json::array();
      for (int a = 0; a < na; ++a) row.push_back(jac[std::size_t(a) * ne + i]);
      rows.push_back(row);
    }
    j["kinematic_jacobian"] = rows;
  }
  if (!r.iteration_history.empty()) {
    json h = json::array();
    for (const auto& it : r.iteration_history)
      h.push_back({{"goal", it.goal}, {"iteration", it.iteration}, {"residual", it.residual},
                   {"lambda_change", std::isfinite(it.lambda_change) ? json(it.lambda_change) : json()},
                   {"effector_change", std::isfinite(it.effector_change) ? json(it.effector_change) : json()}});
    j["history"] = h;
  }
  j["diverged"] = r.diverged;
  j["load_fraction"] = r.load_fraction;
  if (r.diverged)
    j["divergence"] = {{r.spec.steps() || r.spec.task == TaskKind::Dynamic ? "step" : "goal",
                        r.diverged_goal},
                       {"load_fraction", r.load_fraction},
                       {"reason", r.divergence},
                       {"note", r.spec.steps() || r.spec.task == TaskKind::Dynamic
                                    ? "the step failed: the results are those of the last step that held"
                                    : "the goal could not be followed even in increments of 1/1024 of it: the "
                                      "results are the last good state, at load_fraction of the way from the "
                                      "previous goal (or the start) to this one"}};
  {
    json closed = json::array();
    for (const ClosedSegment& cs : r.closed) {
      const int first = cs.first_point;
      closed.push_back({{cs.sensor ? "sensor" : "cable",
                         cs.sensor ? c.sensors[cs.index].name : c.actuators[cs.index].name},
                        {"points", {first < 0 ? json("pull point") : json(first), first + 1}},
                        {"length", cs.length},
                        {"rest_length", cs.rest_length}});
    }
    j["closed_segments"] = {
        {"segments", closed},
        {"note", "cable and sensor segments whose two points have met (shorter than 1% of their rest length): "
                 "the body between them has closed. The model has no contact, and below 1% of its rest length "
                 "a segment's length is smoothed (its kink at zero would stop Newton), so the answer there "
                 "depends on that smoothing; points are 0-based indices into the scene's points list"}};
  }
  if (c.contact.any()) {
    json obs = json::array();
    for (std::size_t o = 0; o < c.contact.obstacles.size(); ++o) {
      const auto& om = c.contact.obstacles[o];
      const std::array<double, 3> f = o < s.contact_force.size() ? s.contact_force[o] : std::array<double, 3>{NAN, NAN, NAN};
      json entry = {{"name", om.name}, {"type", om.type}, {"force", f},
                    {"force_norm", std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])},
                    {"touching_nodes", o < s.contact_touching.size() ? s.contact_touching[o] : 0},
                    {"translation", st.contact.offset[o]}};
      if (c.contact.friction()) {
        const std::array<double, 3> t = o < s.contact_tangential.size() ? s.contact_tangential[o] : std::array<double, 3>{NAN, NAN, NAN};
        entry["friction"] = om.friction;
        entry["tangential_force"] = t;
        entry["sliding_nodes"] = o < s.contact_sliding.size() ? s.contact_sliding[o] : 0;
      }
      if (!m.body_names.empty()) {  // each body's share
        json per = json::array();
        for (std::size_t b = 0; b < m.body_names.size(); ++b) {
          const std::size_t i = b * c.contact.obstacles.size() + o;
          const std::array<double, 3> bf = i < s.contact_body_force.size() ? s.contact_body_force[i] : std::array<double, 3>{NAN, NAN, NAN};
          per.push_back({{"body", m.body_names[b]}, {"force", bf},
                         {"force_norm", std::sqrt(bf[0] * bf[0] + bf[1] * bf[1] + bf[2] * bf[2])},
                         {"touching_nodes", i < s.contact_body_touching.size() ? s.contact_body_touching[i] : 0}});
        }
        entry["bodies"] = per;
      }
      obs.push_back(entry);
    }
    j["contact"] = {{"obstacles", obs},
                    {"rows", c.contact.slots},
                    {"rows_used", st.contact.n_assigned},
                    {"candidate_nodes", c.contact.candidates.size()},
                    {"distance", c.contact.distance},
                    {"tolerance", c.contact.tolerance},
                    {"smallest_gap", s.contact_gap},
                    {"smallest_gap_node", s.contact_gap_node},
                    {"penetrates", s.contact_penetrates},
                    {"pairs_without_row", s.contact_overflow},
                    {"friction_unsettled", st.contact.friction_unsettled},
                    {"friction_settled", s.friction_settled},
                    {"definition", "unilateral contact of the surface nodes (docs/contact.md): force is the sum of "
                                   "the forces the obstacle exerts on the body at the final state, normal (lambda n) "
                                   "and, with friction, tangential (tangential_force; sliding_nodes: touching nodes "
                                   "whose tangential force is on the Coulomb bound mu lambda_n; friction_unsettled: "
                                   "QP solves whose friction passes did not settle, friction_settled: whether the final state's did); smallest_gap the least signed distance of any surface node to any "
                                   "obstacle (negative: inside); penetrates: that gap is below -tolerance; "
                                   "pairs_without_row: node-obstacle pairs within distance that found no contact row "
                                   "(raise contact.maxContacts)"}};
  }
  j["load_increments"] = r.load_increments;
  j["pseudo_transient"] = {{"goals", r.pseudo_transient_goals}, {"steps", r.pseudo_transient_steps}};
  j["round_off_floor"] = {{"goals_converged_at_floor", r.floor_goals}, {"largest_measured_floor", r.floor_max}};
  if (m.options.solver.refactor_pcg_tolerance > 0) j["pcg_refinement_failures"] = r.pcg_refinement_failures;
  if (m.exact_jacobian) {
    const bool lu = m.options.solver.exact_solver == ExactSolverKind::Lu;
    j["exact_jacobian"] = {{"solves", r.exact_solves},
                           {"krylov_iterations", r.exact_krylov_iterations},
                           {"unconverged", r.exact_unconverged},
                           {"solver", lu ? "lu" : "gmres"},
                           {"lu_factor_failures", r.exact_lu_failures},
                           {"definition", std::string("Newton on the exact Jacobian of method large (solver.exactJacobian): ") +
                                              (lu ? "each solve is a direct one with its sparse LU factorization (UMFPACK, "
                                                    "solver.exactSolver: lu), for the free motion or an unknown actuator's "
                                                    "compliance column; lu_factor_failures: linearizations whose J could not "
                                                    "be factored (singular), whose solves ran GMRES instead; unconverged: "
                                                    "direct solves that gave a non-finite answer and kept the polar Hessian's "
                                                    "(or an unconverged GMRES solve of a failed linearization). "
                                                  : "each solve is GMRES on it, preconditioned by the factored polar "
                                                    "Hessian, for the free motion or an unknown actuator's compliance "
                                                    "column; unconverged solves ended above their forcing term "
                                                    "(clamp(relative residual, 1e-10, 1e-2)) and used their best iterate. ") +
                                              "In W, the unknown actuators' columns are the exact Jacobian's, the others "
                                              "the polar Hessian's"}};
  }
  if (r.spec.inverse()) {
    json goals = json::array();
    for (const ConstraintSample& g : r.samples) {
      json lim = json::array();
      for (std::size_t i = 0; i < g.limit.size(); ++i)
        if (g.limit[i] != step::ActiveLimit::None) lim.push_back(describe_limit(m, int(i), g.limit[i]));
      goals.push_back({{r.spec.mode == StaticMode::Steps ? "step" : "goal", g.index}, {"reached", g.reached},
                       {"error", g.goal_error}, {"limits_active", lim}, {"qp", step::qp_outcome_name(g.qp)}});
    }
    j["goals"] = goals;
    j["goal_tolerance"] = {{"value", goal_tolerance(m)},
                           {"definition", "a goal is reached when every controlled direction (useDirections) of "
                                          "every effector is within value of its goal; the error is the largest "
                                          "such |position - goal|"},
                           {"given", m.options.goal_tolerance_relative ? "relative to the body size" : "absolute"}};
  }
  j["goals_reached"] = r.goals_reached;
  j["qp_feasible"] = r.qp_feasible;
  j["qp_status"] = step::qp_outcome_name(r.worst_qp);
  j["epsilon"] = m.options.epsilon;
}

std::string trajectory_header(const Model& m, bool dynamic) {
  const ConstraintSet& c = m.constraints;
  std::string out = dynamic ? "index,time" : "index";
  for (const auto& e : c.effectors)
    for (const char* ax : {"x", "y", "z"}) out += "," + e.name + ".goal." + ax;
  for (const auto& e : c.effectors)
    for (const char* ax : {"x", "y", "z"}) out += "," + e.name + "." + ax;
  for (const auto& a : c.actuators)
    out += "," + a.name + ".lambda," + a.name + ".delta," + a.name +
           "." + vocabulary(a.type).measure;
  for (const auto& s : c.sensors) out += "," + s.name + ".length";
  out += ",iterations,residual,converged,qp_feasible,qp,goal_error,reached,limits";
  if (dynamic) out += ",kinetic_energy,elastic_energy,load_potential";
  // with obstacles: each one's contact force on the body and touching nodes, then the smallest gap
  for (const auto& o : c.contact.obstacles)
    out += "," + o.name + ".force.x," + o.name + ".force.y," + o.name + ".force.z," + o.name + ".touching";
  if (c.contact.any()) out += ",contact.smallest_gap";
  for (const auto& b : m.body_names)  // several bodies: each one's share
    for (const auto& o : c.contact.obstacles)
      for (const char* ax : {"x", "y", "z"}) out += "," + o.name + "." + b + ".force." + ax;
  out += "\n";
  return out;
}

std::string trajectory_row(const Model& m, const ConstraintSample& s, bool dynamic) {
  const ConstraintSet& c = m.constraints;
  std::string out;
  char buf[64];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    out += buf;
  };
  out += std::to_string(s.index);
  if (dynamic) num(s.time);
  for (const auto& g : s.goals)
    for (double v : g) num(v);
  for (const auto& p : s.effector)
    for (double v : p) num(v);
  for (std::size_t i = 0; i < s.lambda.size(); ++i) num(s.lambda[i]), num(s.delta[i]), num(s.measure[i]);
  for (double v : s.sensor) num(v);
  (out += ',') += std::to_string(s.iterations);
  num(s.residual);
  out += std::string(",") + (s.converged ? "1" : "0") + "," + (s.qp_feasible ? "1" : "0") + "," +
         step::qp_outcome_name(s.qp);
  num(s.goal_error);
  out += s.reached ? ",1," : ",0,";
  // "name:key" per active limit, separated by ';' (one CSV field)
  bool first = true;
  for (std::size_t i = 0; i < s.limit.size(); ++i)
    if (s.limit[i] != step::ActiveLimit::None) {
      if (!first) out += ';';
      first = false;
      (out += c.actuators[i].name) += ':';
      out += limit_key(m, int(i), s.limit[i]);
    }
  if (dynamic) num(s.kinetic_energy), num(s.elastic_energy), num(s.load_potential);
  for (std::size_t o = 0; o < c.contact.obstacles.size(); ++o) {
    const bool has = o < s.contact_force.size();
    for (int k = 0; k < 3; ++k) num(has ? s.contact_force[o][k] : NAN);
    (out += ',') += std::to_string(has ? s.contact_touching[o] : 0);
  }
  if (c.contact.any()) num(s.contact_gap);
  if (c.contact.any())
    for (std::size_t i = 0; i < m.body_names.size() * c.contact.obstacles.size(); ++i)
      for (int k = 0; k < 3; ++k) num(i < s.contact_body_force.size() ? s.contact_body_force[i][k] : NAN);
  out += '\n';
  return out;
}

void write_trajectory_csv(const std::string& path, const Model& m, const ConstrainedResult& r) {
  const bool dynamic = r.spec.task == TaskKind::Dynamic;
  std::string out = trajectory_header(m, dynamic);
  for (const ConstraintSample& s : r.samples) out += trajectory_row(m, s, dynamic);
  write_file_atomic(path, out);
}

TrajectoryAppender::TrajectoryAppender(const std::string& path, const Model& m, bool dynamic)
    : m_(m), dynamic_(dynamic), path_(path) {}

TrajectoryAppender::~TrajectoryAppender() {
  if (file_) std::fclose(file_);
}

void TrajectoryAppender::append(const ConstraintSample& s) {
  if (failed_) return;
  if (!file_) {
    // opened with the first finished row, so a run that fails before it leaves an earlier
    // trajectory.csv as it was
    file_ = std::fopen(path_.c_str(), "w");
    const std::string h = trajectory_header(m_, dynamic_);
    if (!file_ || std::fwrite(h.data(), 1, h.size(), file_) != h.size()) {
      if (file_) std::fclose(file_);
      file_ = nullptr;
      failed_ = true;  // the final atomic write reports the folder's problem
      return;
    }
  }
  const std::string row = trajectory_row(m_, s, dynamic_);
  if (std::fwrite(row.data(), 1, row.size(), file_) != row.size() || std::fflush(file_) != 0) {
    std::fclose(file_);  // a full disk: the final atomic write reports it
    file_ = nullptr;
    failed_ = true;
  }
}

}  // namespace tendril
