#include "engine/batch/sweep_detail.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>
#include <memory>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>

#include "engine/batch/batch.hpp"
#include "engine/batch/sobol.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/output/svg_plot.hpp"
#include "engine/output/write_results.hpp"
#include "engine/mesh_gen/generate.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/constraints/point_map.hpp"
#include "engine/tasks/point_compliance.hpp"

namespace tendril::sweep_detail {

std::string fmt_num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string constraint_columns(const SceneDef& s) {
  std::string h;
  for (const auto& e : s.effectors) h += "," + e.name + ".x," + e.name + ".y," + e.name + ".z";
  for (const auto& a : s.actuators)
    h += "," + a.name + ".lambda," + a.name + ".delta," + a.name + "." + vocabulary(a.type).measure;
  for (const auto& d : s.sensors) h += "," + d.name + ".length";
  for (const auto& o : s.obstacles) h += "," + o.name + ".force.x," + o.name + ".force.y," + o.name + ".force.z," + o.name + ".touching";
  if (s.contact.self) h += ",self.force.x,self.force.y,self.force.z,self.touching";  // the last obstacle (contact.cpp)
  if (s.any_contact()) h += ",contact.smallest_gap";
  return h;
}

void add_constraint_values(std::string& s, const ConstraintSample& last) {
  for (const auto& e : last.effector)
    for (double v : e) (s += ',') += fmt_num(v);
  for (std::size_t i = 0; i < last.lambda.size(); ++i)
    for (double v : {last.lambda[i], last.delta[i], last.measure[i]}) (s += ',') += fmt_num(v);
  for (double v : last.sensor) (s += ',') += fmt_num(v);
  for (std::size_t o = 0; o < last.contact_force.size(); ++o) {
    for (double v : last.contact_force[o]) (s += ',') += fmt_num(v);
    (s += ',') += std::to_string(o < last.contact_touching.size() ? last.contact_touching[o] : 0);
  }
  if (!last.contact_force.empty()) (s += ',') += fmt_num(last.contact_gap);
}

void add_tail(std::string& s, const BatchResult& r) {
  (s += ',') += fmt_num(r.energy);
  s += r.converged ? ",1," : ",0,";
  s += std::to_string(r.iterations);
  (s += ',') += fmt_num(r.residual);
  (s += ',') += step::qp_outcome_name(r.last.qp);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cols;
  std::stringstream ls(line);
  for (std::string col; std::getline(ls, col, ',');) cols.push_back(col);
  return cols;
}

// Column index by name in a CSV header (-1 when absent).
int column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : int(it - header.begin());
}

int ResultTable::column(const std::string& name) const { return sweep_detail::column(columns, name); }

ResultTable result_table(const std::string& header, const std::map<int, Row>& rows) {
  ResultTable t;
  t.columns = split(header);
  t.records.reserve(rows.size());
  for (const auto& [id, line] : rows) {
    ResultTable::Record r;
    r.id = id;
    const std::vector<std::string> fields = split(line);
    r.fields = int(fields.size());
    r.v.reserve(fields.size());
    for (const std::string& f : fields) r.v.push_back(std::strtod(f.c_str(), nullptr));
    t.records.push_back(std::move(r));
  }
  return t;
}

// Up to n samples for the cold-start check, fixed by the chains alone: the middle sample of
// evenly spaced chains that have at least two samples (so the sample itself was warm-started).
std::vector<int> cold_samples(const std::vector<std::vector<int>>& chains, int n) {
  std::vector<int> eligible;
  for (std::size_t c = 0; c < chains.size(); ++c)
    if (chains[c].size() >= 2) eligible.push_back(int(c));
  std::vector<int> out;
  const int k = std::min<int>(n, int(eligible.size()));
  for (int i = 0; i < k; ++i) {
    const auto& ch = chains[eligible[std::size_t(i) * eligible.size() / k]];
    out.push_back(ch[ch.size() / 2]);
  }
  return out;
}

std::vector<std::pair<int, bool>> cold_runs(const Model& m, const BatchRequest& base, const std::vector<int>& samples) {
  BatchRequest req = base;
  req.observe = nullptr;
  req.chains.clear();
  for (int s : samples) req.chains.push_back({s});
  const auto rs = run_batch(m, req);
  std::map<int, std::pair<int, bool>> by_id;
  for (const auto& r : rs) by_id[r.id] = {r.iterations, r.converged};
  std::vector<std::pair<int, bool>> out;
  for (int s : samples) out.push_back(by_id.at(s));
  return out;
}

}  // namespace tendril::sweep_detail
