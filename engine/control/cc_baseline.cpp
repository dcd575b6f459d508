#include "engine/control/cc_baseline.hpp"

#include <nlohmann/json.hpp>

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

namespace tendril {

namespace {

int sensor_index(const SceneDef& s, const std::string& name) {
  for (std::size_t i = 0; i < s.sensors.size(); ++i)
    if (s.sensors[i].name == name) return int(i);
  throw InputError(s.cc_baseline.where + ": no sensor is named '" + name + "'");
}


}  // namespace

double polyline_length(const std::vector<std::array<double, 3>>& p) {
  double len = 0;
  for (std::size_t k = 1; k < p.size(); ++k)
    len += std::sqrt((p[k][0] - p[k - 1][0]) * (p[k][0] - p[k - 1][0]) + (p[k][1] - p[k - 1][1]) * (p[k][1] - p[k - 1][1]) +
                     (p[k][2] - p[k - 1][2]) * (p[k][2] - p[k - 1][2]));
  return len;
}

std::vector<CcSection> cc_sections(const SceneDef& s, std::array<double, 3>& base, double& length) {
  const CcBaselineDef& c = s.cc_baseline;
  std::vector<CcSection> out;
  length = 0;
  for (std::size_t i = 0; i < c.sections.size(); ++i) {
    CcSection sec;
    double d = 0, len = 0;
    for (int k = 0; k < 3; ++k) {
      const SensorDef& z = s.sensors[sensor_index(s, c.sections[i][k])];
      const auto& p0 = z.points.front();
      const double r = std::hypot(p0[0], p0[1]);
      if (!(r > 0)) throw InputError(c.where + ".sections: sensor '" + z.name + "' starts on the backbone (x = y = 0): it measures no bending");
      sec.sigma[k] = std::atan2(p0[1], p0[0]);
      d += r / 3;
      len += polyline_length(z.points) / 3;
      if (i == 0 && k == 0) base = {0, 0, p0[2]};
    }
    // the model's formulas hold for three lines equally spaced (120 degrees) at one distance
    for (int k = 0; k < 3; ++k) {
      const double r = std::hypot(s.sensors[sensor_index(s, c.sections[i][k])].points.front()[0],
                                  s.sensors[sensor_index(s, c.sections[i][k])].points.front()[1]);
      if (std::abs(r - d) > 0.02 * d)
        throw InputError(c.where + ".sections[" + std::to_string(i) + "]: the three sensors must start at one distance from the backbone (within 2%)");
      double gap = std::remainder(sec.sigma[(k + 1) % 3] - sec.sigma[k], 2 * M_PI);
      if (std::abs(std::abs(gap) - 2 * M_PI / 3) > 2 * M_PI / 180)
        throw InputError(c.where + ".sections[" + std::to_string(i) + "]: the three sensors must be 120 degrees apart about the backbone (within 2 degrees)");
    }
    sec.d = d;
    length += len;
    out.push_back(sec);
  }
  return out;
}

CcBaselineOutcome run_cc_baseline(const SceneDef& scene) {
  const CcBaselineDef& c = scene.cc_baseline;
  if (!c.present) throw InputError(scene.path + ": the scene has no `ccBaseline:` section (docs/control.md)");
  if (scene.effectors.empty()) throw InputError(c.where + ": the study compares an effector's position: the scene needs one");
  CcBaselineOutcome o;
  o.sections = cc_sections(scene, o.base, o.length);
  std::vector<std::array<int, 3>> idx;
  for (const auto& names : c.sections)
    idx.push_back({sensor_index(scene, names[0]), sensor_index(scene, names[1]), sensor_index(scene, names[2])});
  // the same samples for every case
  std::mt19937_64 rng(c.seed);
  std::uniform_real_distribution<double> u(c.lo, c.hi);
  std::vector<std::vector<double>> values(c.samples, std::vector<double>(scene.actuators.size()));
  for (auto& v : values)
    for (double& x : v) x = u(rng);
  for (const CcBaselineDef::Case& lc : c.cases) {
    SceneDef s = scene;
    s.task = TaskKind::Forward;
    s.mode = StaticMode::Converged;
    for (ActuatorDef& a : s.actuators) a.trajectory.clear();
    s.loads.insert(s.loads.end(), lc.loads.begin(), lc.loads.end());
    const auto m = build_model(s);
    State st = m->make_state();
    TaskSpec spec{TaskKind::Forward, StaticMode::Converged};
    spec.single_goal = true;
    CcCaseSummary sum;
    sum.name = lc.name;
    double sq = 0;
    for (int k = 0; k < c.samples; ++k) {
      for (std::size_t i = 0; i < values[k].size(); ++i) st.imposed_override[i] = values[k][i];
      const ConstrainedResult r = solve_constrained(*m, st, spec);
      CcSample smp;
      smp.load_case = lc.name;
      smp.index = k;
      smp.values = values[k];
      smp.converged = r.converged && !r.samples.empty();
      ++sum.samples;
      if (smp.converged) {
        const ConstraintSample& last = r.samples.back();
        smp.fem = last.effector[0];
        std::vector<std::array<double, 3>> lengths;
        for (const auto& three : idx) lengths.push_back({last.sensor[three[0]], last.sensor[three[1]], last.sensor[three[2]]});
        smp.cc = cc_tip(lengths, o.sections, o.base);
        smp.error = std::sqrt((smp.cc[0] - smp.fem[0]) * (smp.cc[0] - smp.fem[0]) + (smp.cc[1] - smp.fem[1]) * (smp.cc[1] - smp.fem[1]) +
                              (smp.cc[2] - smp.fem[2]) * (smp.cc[2] - smp.fem[2]));
        ++sum.converged;
        sq += smp.error * smp.error;
        sum.max = std::max(sum.max, smp.error);
      } else {
        st = m->make_state();  // start the next sample from rest
      }
      o.samples.push_back(smp);
    }
    sum.rms = sum.converged ? std::sqrt(sq / sum.converged) : NAN;
    o.cases.push_back(sum);
  }
  return o;
}

void write_cc_baseline(const CcBaselineOutcome& o, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  {
    std::ofstream f(out_dir + "/cc_baseline.csv");
    f << "case,sample,converged,fem_x,fem_y,fem_z,cc_x,cc_y,cc_z,error";
    for (std::size_t i = 0; !o.samples.empty() && i < o.samples[0].values.size(); ++i) f << ",value_" << i;
    f << "\n";
    char buf[64];
    auto num = [&](double v) {
      std::snprintf(buf, sizeof buf, "%.17g", v);
      return std::string(buf);
    };
    for (const CcSample& s : o.samples) {
      f << s.load_case << "," << s.index << "," << (s.converged ? 1 : 0);
      for (double v : s.fem) f << "," << num(v);
      for (double v : s.cc) f << "," << num(v);
      f << "," << num(s.error);
      for (double v : s.values) f << "," << num(v);
      f << "\n";
    }
  }
  nlohmann::json j;
  j["length"] = o.length;
  j["sections"] = nlohmann::json::array();
  for (const CcSection& s : o.sections) j["sections"].push_back({{"d", s.d}, {"sigma_deg", {s.sigma[0] * 180 / M_PI, s.sigma[1] * 180 / M_PI, s.sigma[2] * 180 / M_PI}}});
  for (const CcCaseSummary& c : o.cases)
    j["cases"].push_back({{"name", c.name}, {"samples", c.samples}, {"converged", c.converged}, {"rms_error", c.rms},
                          {"max_error", c.max}, {"rms_error_of_length", c.rms / o.length}});
  std::ofstream(out_dir + "/cc_baseline.json") << j.dump(2) << "\n";
}

}  // namespace tendril
