#include "engine/batch/sweep.hpp"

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

namespace tendril {

namespace fs = std::filesystem;

std::vector<std::vector<double>> sweep_samples(const SweepDef& w) {
  const std::size_t d = w.inputs.size();
  std::vector<std::vector<double>> out;
  if (w.sampling == Sampling::Grid) {
    std::vector<int> idx(d, 0), dir(d, 1);
    std::size_t total = 1;
    for (const auto& in : w.inputs) total *= std::size_t(in.count);
    if (total > 50'000'000) throw InputError(w.where + ": the grid has more than 50 million samples");
    for (std::size_t s = 0; s < total; ++s) {
      std::vector<double> v(d);
      for (std::size_t k = 0; k < d; ++k) {
        const auto& in = w.inputs[k];
        v[k] = in.count == 1 ? 0.5 * (in.lo + in.hi) : in.lo + (in.hi - in.lo) * idx[k] / double(in.count - 1);
      }
      out.push_back(v);
      // serpentine increment: the first input runs fastest and turns back at each end
      for (std::size_t k = 0; k < d; ++k) {
        const int next = idx[k] + dir[k];
        if (next >= 0 && next < w.inputs[k].count) {
          idx[k] = next;
          break;
        }
        dir[k] = -dir[k];
      }
    }
    return out;
  }
  std::mt19937_64 rng(w.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = w.samples;
  out.assign(n, std::vector<double>(d));
  if (w.sampling == Sampling::Sobol) {
    const std::vector<double> u = sobol_points(n, int(d), w.scramble, w.seed);
    for (int s = 0; s < n; ++s)
      for (std::size_t k = 0; k < d; ++k) out[s][k] = w.inputs[k].lo + (w.inputs[k].hi - w.inputs[k].lo) * u[s * d + k];
  } else if (w.sampling == Sampling::Random) {
    for (int s = 0; s < n; ++s)
      for (std::size_t k = 0; k < d; ++k) out[s][k] = w.inputs[k].lo + (w.inputs[k].hi - w.inputs[k].lo) * unit(rng);
  } else {  // lhs: one sample per stratum and input, strata shuffled per input
    for (std::size_t k = 0; k < d; ++k) {
      std::vector<int> perm(n);
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), rng);
      for (int s = 0; s < n; ++s)
        out[s][k] = w.inputs[k].lo + (w.inputs[k].hi - w.inputs[k].lo) * (perm[s] + unit(rng)) / n;
    }
  }
  return out;
}

std::vector<std::vector<int>> sweep_chains(const SweepDef& w, const std::vector<std::vector<double>>& samples) {
  std::vector<int> order(samples.size());
  std::iota(order.begin(), order.end(), 0);
  if (w.sampling != Sampling::Grid) {
    const std::size_t d = w.inputs.size();
    const int bits = int(std::min<std::size_t>(63 / std::max<std::size_t>(d, 1), 21));
    std::vector<uint64_t> key(samples.size(), 0);
    for (std::size_t s = 0; s < samples.size(); ++s)
      for (std::size_t k = 0; k < d; ++k) {
        const auto& in = w.inputs[k];
        const uint64_t q = uint64_t(std::clamp((samples[s][k] - in.lo) / (in.hi - in.lo), 0.0, 1.0) * ((1u << bits) - 1));
        for (int b = 0; b < bits; ++b) key[s] |= ((q >> b) & 1u) << (b * d + k);
      }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key[a] < key[b]; });
  }
  std::vector<std::vector<int>> chains;
  for (std::size_t i = 0; i < order.size(); i += std::size_t(w.chain_length))
    chains.emplace_back(order.begin() + i, order.begin() + std::min(order.size(), i + std::size_t(w.chain_length)));
  return chains;
}

namespace {

using Row = std::string;
using Sink = std::function<void(int chain, const std::vector<Row>& rows)>;

// What a sweep kind hands the shared driver (resume, ranks, durable appends, merge).
struct Plan {
  std::string header;
  int n_samples = 0;
  std::vector<std::vector<int>> chains;
  /// runs every chain c with !skip[c]; sink(c, rows) is called serialized, once per chain
  std::function<void(const std::vector<char>& skip, const Sink& sink)> run;
  /// runs each sample alone from rest (the cold-start check): iterations and convergence
  std::function<std::vector<std::pair<int, bool>>(const std::vector<int>& samples)> run_cold;
  nlohmann::json info;  ///< kind-specific entries of sweep.json
};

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
  return h;
}

void add_constraint_values(std::string& s, const ConstraintSample& last) {
  for (const auto& e : last.effector)
    for (double v : e) (s += ',') += fmt_num(v);
  for (std::size_t i = 0; i < last.lambda.size(); ++i)
    for (double v : {last.lambda[i], last.delta[i], last.measure[i]}) (s += ',') += fmt_num(v);
  for (double v : last.sensor) (s += ',') += fmt_num(v);
}

void add_tail(std::string& s, const BatchResult& r) {
  s += "," + fmt_num(r.energy) + (r.converged ? ",1," : ",0,") + std::to_string(r.iterations) + "," + fmt_num(r.residual);
  (s += ',') += step::qp_outcome_name(r.last.qp);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cols;
  std::stringstream ls(line);
  for (std::string col; std::getline(ls, col, ',');) cols.push_back(col);
  return cols;
}

// Appends complete lines and makes them durable before returning.
void append_durable(const fs::path& p, const std::string& lines) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) throw InputError(p.string() + ": cannot write");
  std::size_t done = 0;
  while (done < lines.size()) {
    const ssize_t k = ::write(fd, lines.data() + done, lines.size() - done);
    if (k <= 0) {
      ::close(fd);
      throw InputError(p.string() + ": write failed");
    }
    done += std::size_t(k);
  }
  ::fsync(fd);
  ::close(fd);
}

// FNV-1a, 64 bits: a content hash that stays the same across builds and platforms (std::hash
// need not), so a sweep folder can be resumed by another Tendril binary.
uint64_t fnv1a(const std::string& text, uint64_t h = 14695981039346656037ull) {
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// The files a scene reads besides itself (mesh, cavity surfaces), with their roles for messages.
std::vector<std::pair<std::string, std::string>> input_files(const SceneDef& s) {
  std::vector<std::pair<std::string, std::string>> files;
  if (!s.mesh_path.empty()) files.push_back({"mesh", s.mesh_path});
  for (const ActuatorDef& a : s.actuators)
    if (!a.surface_path.empty()) files.push_back({"cavity surface of actuator '" + a.name + "'", a.surface_path});
  return files;
}

// One writer per sweep folder: an advisory lock (flock) on DIR/sweep.lock, which holds the owner's
// pid and host. The kernel drops the lock when its process ends, kill -9 included, so a lock file
// whose lock nobody holds is stale and is taken over. The file is removed when the sweep ends;
// after locking, the path is checked to still name the locked file (another writer may have
// removed it in between), else locking starts again.
class SweepLock {
 public:
  explicit SweepLock(const fs::path& dir) : path_(dir / "sweep.lock") {
    for (int attempt = 0; attempt < 100; ++attempt) {
      fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (fd_ < 0) throw InputError(path_.string() + ": cannot create the sweep's lock file");
      if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
        std::string owner = read_text(path_);
        while (!owner.empty() && (owner.back() == '\n' || owner.back() == ' ')) owner.pop_back();
        ::close(fd_);
        fd_ = -1;
        throw InputError(dir.string() + ": another sweep is writing into this folder (" +
                         (owner.empty() ? std::string("lock held") : owner) +
                         "); wait for it to finish or choose another --out folder");
      }
      struct stat held {}, named {};
      if (::fstat(fd_, &held) == 0 && ::stat(path_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
          held.st_dev == named.st_dev)
        break;
      ::close(fd_);  // the file was removed (its last owner finished) after we opened it: again
      fd_ = -1;
    }
    if (fd_ < 0) throw InputError(path_.string() + ": cannot take the sweep's lock");
    const std::string previous = read_text(path_);
    if (!previous.empty()) stale_ = previous;
    char host[256] = "?";
    ::gethostname(host, sizeof host - 1);
    const std::string me = "pid " + std::to_string(::getpid()) + " on " + host + "\n";
    if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != ssize_t(me.size()))
      throw InputError(path_.string() + ": cannot write the sweep's lock file");
  }
  ~SweepLock() {
    if (fd_ < 0) return;
    ::unlink(path_.c_str());  // while still locked: a waiting writer then sees a removed file
    ::close(fd_);
  }
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;
  /// the owner line of a stale lock file taken over ("" if there was none)
  const std::string& stale() const { return stale_; }

 private:
  fs::path path_;
  int fd_ = -1;
  std::string stale_;
};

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

// ---- workspace: forward equilibria over imposed actuator values ----
Plan workspace_plan(const SceneDef& scene) {
  auto model = build_model(scene);
  auto samples = std::make_shared<std::vector<std::vector<double>>>(sweep_samples(scene.sweep));
  Plan p;
  p.n_samples = int(samples->size());
  p.chains = sweep_chains(scene.sweep, *samples);
  p.header = "sample";
  for (const auto& in : scene.sweep.inputs) p.header += "," + in.actuator + ".input";
  p.header += constraint_columns(scene) + ",energy,converged,iterations,residual,qp";
  auto req = std::make_shared<BatchRequest>();
  req->task = scene.task_spec();
  for (const auto& in : scene.sweep.inputs)
    for (int i = 0; i < model->constraints.n_actuators(); ++i)
      if (model->constraints.actuators[i].name == in.actuator) req->actuators.push_back(i);
  req->values = *samples;
  req->chains = p.chains;
  p.run = [model, samples, req](const std::vector<char>& skip, const Sink& sink) {
    run_batch(*model, *req, skip, [&](int c, const std::vector<BatchResult>& rs) {
      std::vector<Row> rows;
      for (const BatchResult& r : rs) {
        std::string s = std::to_string(r.id);
        for (double v : (*samples)[r.id]) (s += ',') += fmt_num(v);
        add_constraint_values(s, r.last);
        add_tail(s, r);
        rows.push_back(std::move(s));
      }
      sink(c, rows);
    });
  };
  p.run_cold = [model, req](const std::vector<int>& ids) { return cold_runs(*model, *req, ids); };
  return p;
}

// Which limit holds actuator i at the QP's answer (the one the QP's working set says, as the
// status line and result.json report it): 0 none, -1/+1 force (tension, pressure) at its
// minimum/maximum, -2/+2 displacement (stroke, volume growth) at its minimum/maximum; 0 for a
// per-step variation limit (steps mode only).
int active_code(const ConstraintSample& s, int i) {
  if (i >= int(s.limit.size())) return 0;
  switch (s.limit[i]) {
    case step::ActiveLimit::MinForce: return -1;
    case step::ActiveLimit::MaxForce: return 1;
    case step::ActiveLimit::MinDelta: return -2;
    case step::ActiveLimit::MaxDelta: return 2;
    case step::ActiveLimit::None:
    case step::ActiveLimit::ForceVariation:
    case step::ActiveLimit::DeltaVariation: return 0;
  }
  return 0;
}

// ---- reachability: inverse solves over effector targets ----
Plan reachability_plan(const SceneDef& scene) {
  auto model = build_model(scene);
  auto samples = std::make_shared<std::vector<std::vector<double>>>(sweep_samples(scene.sweep));
  const ConstraintSet& cs = model->constraints;
  Plan p;
  p.n_samples = int(samples->size());
  p.chains = sweep_chains(scene.sweep, *samples);
  p.header = "sample";
  for (const auto& in : scene.sweep.inputs) p.header += "," + in.name + ".target";
  p.header += constraint_columns(scene);
  for (const auto& e : scene.effectors) p.header += "," + e.name + ".error";
  for (const auto& a : scene.actuators) p.header += "," + a.name + ".active";
  p.header += ",reached,energy,converged,iterations,residual,qp";
  auto req = std::make_shared<BatchRequest>();
  req->task = scene.task_spec();
  req->chains = p.chains;
  req->values.assign(samples->size(), {});
  for (std::size_t s = 0; s < samples->size(); ++s) {
    std::vector<std::array<double, 3>> g;
    for (const auto& e : cs.effectors) g.push_back(e.goal);
    for (std::size_t k = 0; k < scene.sweep.inputs.size(); ++k)
      g[scene.sweep.inputs[k].effector][scene.sweep.inputs[k].axis] = (*samples)[s][k];
    req->goals.push_back(g);
  }
  p.run = [model, samples, req](const std::vector<char>& skip, const Sink& sink) {
    const ConstraintSet& c = model->constraints;
    run_batch(*model, *req, skip, [&](int ch, const std::vector<BatchResult>& rs) {
      std::vector<Row> rows;
      for (const BatchResult& r : rs) {
        std::string s = std::to_string(r.id);
        for (double v : (*samples)[r.id]) (s += ',') += fmt_num(v);
        add_constraint_values(s, r.last);
        for (std::size_t e = 0; e < c.effectors.size(); ++e) {
          double d2 = 0;
          for (int a = 0; a < 3; ++a)
            if (c.effectors[e].use[a]) d2 += std::pow(r.last.effector[e][a] - req->goals[r.id][e][a], 2);
          (s += ',') += fmt_num(std::sqrt(d2));
        }
        for (int i = 0; i < c.n_actuators(); ++i)
          (s += ',') += std::to_string(active_code(r.last, i));
        s += r.goals_reached && r.converged ? ",1" : ",0";
        add_tail(s, r);
        rows.push_back(std::move(s));
      }
      sink(ch, rows);
    });
  };
  p.run_cold = [model, req](const std::vector<int>& ids) { return cold_runs(*model, *req, ids); };
  p.info["active_codes"] = "0 free, -1/+1 force (tension, pressure) at its min/max, -2/+2 displacement (stroke, volume growth) at its min/max";
  p.info["error"] = "distance from the effector to its target over the controlled directions (useDirections)";
  return p;
}

// ---- design: a grid of model parameters, a load sweep per design ----
struct DesignGrid {
  std::vector<std::vector<double>> values;  ///< per input, its values
  std::vector<std::vector<double>> designs; ///< n_designs x n_inputs (first input fastest)
  std::vector<int> geometry;                ///< design -> geometry group
  std::vector<std::size_t> geo_inputs, mat_inputs;
};

DesignGrid design_grid(const SweepDef& w) {
  DesignGrid g;
  for (std::size_t i = 0; i < w.inputs.size(); ++i) {
    const auto& in = w.inputs[i];
    std::vector<double> v = in.values;
    if (v.empty())
      for (int k = 0; k < in.count; ++k) v.push_back(in.count == 1 ? 0.5 * (in.lo + in.hi) : in.lo + (in.hi - in.lo) * k / double(in.count - 1));
    g.values.push_back(v);
    (in.name.rfind("mesh.", 0) == 0 ? g.geo_inputs : g.mat_inputs).push_back(i);
  }
  std::size_t total = 1;
  for (const auto& v : g.values) total *= v.size();
  if (total > 100000) throw InputError(w.where + ": more than 100,000 designs");
  std::vector<std::size_t> idx(g.values.size(), 0);
  std::map<std::vector<std::size_t>, int> geo_id;
  for (std::size_t d = 0; d < total; ++d) {
    std::vector<double> x;
    for (std::size_t i = 0; i < idx.size(); ++i) x.push_back(g.values[i][idx[i]]);
    g.designs.push_back(x);
    std::vector<std::size_t> key;
    for (std::size_t i : g.geo_inputs) key.push_back(idx[i]);
    g.geometry.push_back(geo_id.emplace(key, int(geo_id.size())).first->second);
    for (std::size_t i = 0; i < idx.size(); ++i) {
      if (++idx[i] < g.values[i].size()) break;
      idx[i] = 0;
    }
  }
  return g;
}

// Largest principal strain over the elements.
double peak_principal_strain(const Model& m, const State& st) {
  std::vector<double> stress, strain;
  element_stress_strain(m, st, stress, strain);
  double peak = -INFINITY;
  for (int32_t e = 0; e < m.n_tets; ++e) {
    const double* s = &strain[6 * std::size_t(e)];
    Eigen::Matrix3d eps;
    eps << s[0], s[3], s[5], s[3], s[1], s[4], s[5], s[4], s[2];
    peak = std::max(peak, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(eps, Eigen::EigenvaluesOnly).eigenvalues()[2]);
  }
  return peak;
}

Plan design_plan(const SceneDef& scene) {
  const SweepDef& w = scene.sweep;
  auto grid = std::make_shared<DesignGrid>(design_grid(w));
  const int nd = int(grid->designs.size()), nl = int(w.loads.size());
  Plan p;
  p.n_samples = nd * nl;
  for (int d = 0; d < nd; ++d) {
    std::vector<int> c;
    for (int k = 0; k < nl; ++k) c.push_back(d * nl + k);
    p.chains.push_back(c);
  }
  p.header = "sample,design";
  for (const auto& in : w.inputs) p.header += "," + in.name;
  p.header += "," + w.load_actuator + ".input" + constraint_columns(scene) +
              ",tip.dx,tip.dy,tip.dz,elongation,peak_strain,tip.kx,tip.ky,tip.kz,energy,converged,iterations,residual,qp";
  int load_index = 0;
  for (std::size_t i = 0; i < scene.actuators.size(); ++i)
    if (scene.actuators[i].name == w.load_actuator) load_index = int(i);

  // one Model per geometry, built on first use and kept for the cold-start check; material
  // variants share its pattern and symbolic factorization (with_material)
  struct Geometry {
    std::shared_ptr<const Model> model;
    std::vector<int32_t> tip_nodes;  ///< generator's tip face (empty: the first effector)
    double length = 0;
  };
  auto cache = std::make_shared<std::map<int, Geometry>>();
  auto scene_copy = std::make_shared<SceneDef>(scene);
  auto geometry = [grid, cache, scene_copy](int d) -> Geometry& {
    const int g = grid->geometry[d];
    auto it = cache->find(g);
    if (it != cache->end()) return it->second;
    Geometry geo;
    const SceneDef& s = *scene_copy;
    if (!s.generator.kind.empty()) {
      std::vector<std::pair<std::string, double>> over;
      for (std::size_t i : grid->geo_inputs) over.emplace_back(s.sweep.inputs[i].name.substr(5), grid->designs[d][i]);
      GeneratedMesh gm = generate_mesh(s.generator, over);
      geo.tip_nodes = gm.tip_nodes;
      geo.length = gm.length;
      geo.model = build_model(s, std::move(gm.mesh));
    } else {
      geo.model = build_model(s);
      double lo = INFINITY, hi = -INFINITY;
      for (int32_t n = 0; n < geo.model->n_nodes; ++n) lo = std::min(lo, geo.model->rest[3 * n + 2]), hi = std::max(hi, geo.model->rest[3 * n + 2]);
      geo.length = hi - lo;
    }
    return cache->emplace(g, std::move(geo)).first->second;
  };
  auto design_model = [grid, scene_copy](const Geometry& geo, int d) {
    if (grid->mat_inputs.empty()) return geo.model;
    MaterialDef mat = scene_copy->material;
    for (std::size_t i : grid->mat_inputs) {
      const std::string& n = scene_copy->sweep.inputs[i].name;
      const double v = grid->designs[d][i];
      if (n == "material.youngModulus") mat.young = v;
      else if (n == "material.poissonRatio") mat.poisson = v;
      else mat.mass_density = v;
    }
    return with_material(*geo.model, *scene_copy, mat);
  };
  auto request = [nl, load_index, scene_copy](int d, const Geometry& geo) {
    BatchRequest req;
    req.task = scene_copy->task_spec();
    req.actuators = {load_index};
    req.values.assign(std::size_t(d + 1) * nl, {0.0});
    std::vector<int> chain;
    for (int k = 0; k < nl; ++k) {
      req.values[std::size_t(d) * nl + k] = {scene_copy->sweep.loads[k]};
      chain.push_back(d * nl + k);
    }
    req.chains = {chain};
    req.stop_chain_on_failure = true;  // a design that fails at a load is not pushed further
    const std::vector<int32_t> tip = geo.tip_nodes;
    const double length = geo.length;
    req.observe = [tip, length](const Model& m, State& st, BatchResult& b) {
      std::array<double, 3> du{0, 0, 0};
      std::vector<int32_t> probe = tip;
      std::vector<double> weights;
      if (tip.empty()) {
        const MappedPoint& p = m.constraints.effectors[0].point;
        for (int k = 0; k < 4; ++k) probe.push_back(m.tets[4 * p.tet + k]), weights.push_back(p.w[k]);
      }
      const std::array<double, 9> c = point_compliance(m, st, TaskSpec{TaskKind::Forward}, probe, weights);
      if (!tip.empty()) {
        for (int32_t n : tip)
          for (int a = 0; a < 3; ++a) du[a] += st.u[3 * n + a] / double(tip.size());
      } else {
        const auto x = mapped_position(m, m.constraints.effectors[0].point, st.u.data());
        const auto x0 = m.constraints.effectors[0].position;
        for (int a = 0; a < 3; ++a) du[a] = x[a] - x0[a];
      }
      b.extra = {du[0], du[1], du[2], du[2] / length, peak_principal_strain(m, st), 1 / c[0], 1 / c[4], 1 / c[8]};
    };
    return req;
  };
  p.run = [=](const std::vector<char>& skip, const Sink& sink) {
    std::mutex report;
    std::vector<int> order(nd);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return grid->geometry[a] < grid->geometry[b]; });
    for (std::size_t i = 0; i < order.size();) {
      std::vector<int> group;  // the pending designs of one geometry
      const int g = grid->geometry[order[i]];
      for (; i < order.size() && grid->geometry[order[i]] == g; ++i)
        if (skip.empty() || !skip[order[i]]) group.push_back(order[i]);
      if (group.empty()) continue;
      const Geometry& geo = geometry(group[0]);  // meshing and analysis: serial (gmsh is not thread safe)
      tbb::parallel_for(std::size_t(0), group.size(), [&](std::size_t k) {
        const int d = group[k];
        const auto model = design_model(geo, d);
        const BatchRequest req = request(d, geo);
        run_batch(*model, req, {}, [&](int, const std::vector<BatchResult>& rs) {
          std::vector<Row> rows;
          for (const BatchResult& r : rs) {
            std::string s = std::to_string(r.id) + "," + std::to_string(d);
            for (double v : grid->designs[d]) (s += ',') += fmt_num(v);
            (s += ',') += fmt_num(scene_copy->sweep.loads[r.id % nl]);
            add_constraint_values(s, r.last);
            for (std::size_t e = 0; e < 8; ++e) (s += ',') += fmt_num(e < r.extra.size() ? r.extra[e] : NAN);
            add_tail(s, r);
            rows.push_back(std::move(s));
          }
          std::lock_guard<std::mutex> lock(report);
          sink(d, rows);
        });
      });
    }
  };
  p.run_cold = [=](const std::vector<int>& ids) {
    std::vector<std::pair<int, bool>> out;
    for (int s : ids) {
      const int d = s / nl;
      const Geometry& geo = geometry(d);
      const auto model = design_model(geo, d);
      BatchRequest req = request(d, geo);
      out.push_back(cold_runs(*model, req, {s})[0]);
    }
    return out;
  };
  p.info["designs"] = nd;
  p.info["loads"] = w.loads;
  p.info["load_actuator"] = w.load_actuator;
  p.info["geometries"] = *std::max_element(grid->geometry.begin(), grid->geometry.end()) + 1;
  p.info["metrics"] = {
      {"tip", "mean displacement of the generator's tip face (or of the first effector), tip.dx/dy/dz"},
      {"elongation", "tip.dz / rest length along z (the generator's length, or the mesh's z extent)"},
      {"peak_strain", "largest principal strain over the elements (corotated small strain)"},
      {"tip.kx/ky/kz", "tip stiffness along each axis (the others free): 1 / C_aa of the tip's 3x3 compliance C = T^T K^-1 T at the equilibrium (point_compliance: force spread over the tip face, or at the effector; displacement-controlled actuators hold their delta), from the corotational tangent without the initial-stress term"},
      {"tip_gain", "designs.csv: secant slope |tip displacement| / load between the first two loads"},
      {"workspace_extent", "designs.csv: diagonal of the bounding box of the tip positions over the load sweep"}};
  return p;
}

// Column index by name in a CSV header (-1 when absent).
int column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : int(it - header.begin());
}

// designs.csv, the design curves and the design goal, from the merged rows.
void design_outputs(const SceneDef& scene, const fs::path& dir, const std::string& header,
                    const std::map<int, std::string>& rows, nlohmann::json& j) {
  const SweepDef& w = scene.sweep;
  const std::vector<std::string> h = split(header);
  const int c_design = column(h, "design"), c_load = column(h, w.load_actuator + ".input"), c_dx = column(h, "tip.dx"),
            c_el = column(h, "elongation"), c_strain = column(h, "peak_strain"), c_conv = column(h, "converged"),
            c_k = column(h, "tip.kx");
  struct Curve {
    std::vector<double> params, load, elong, disp, strain;
    std::vector<std::array<double, 3>> tip, k;
    bool converged = true;
  };
  std::map<int, Curve> curves;
  for (const auto& [id, line] : rows) {
    const std::vector<std::string> c = split(line);
    if (int(c.size()) != int(h.size())) continue;
    Curve& cv = curves[std::atoi(c[c_design].c_str())];
    if (cv.params.empty())
      for (std::size_t i = 0; i < w.inputs.size(); ++i) cv.params.push_back(std::strtod(c[c_design + 1 + i].c_str(), nullptr));
    const double dx = std::strtod(c[c_dx].c_str(), nullptr), dy = std::strtod(c[c_dx + 1].c_str(), nullptr),
                 dz = std::strtod(c[c_dx + 2].c_str(), nullptr);
    cv.load.push_back(std::strtod(c[c_load].c_str(), nullptr));
    cv.tip.push_back({dx, dy, dz});
    cv.disp.push_back(std::sqrt(dx * dx + dy * dy + dz * dz));
    cv.elong.push_back(std::strtod(c[c_el].c_str(), nullptr));
    cv.strain.push_back(std::strtod(c[c_strain].c_str(), nullptr));
    cv.k.push_back({NAN, NAN, NAN});
    if (c_k >= 0)
      for (int a = 0; a < 3; ++a) cv.k.back()[a] = std::strtod(c[c_k + a].c_str(), nullptr);
    cv.converged &= c[c_conv] == "1";
  }
  auto at_load = [](const std::vector<double>& x, const std::vector<double>& y, double t) {
    for (std::size_t k = 0; k + 1 < x.size(); ++k)
      if ((x[k] - t) * (x[k + 1] - t) <= 0 && x[k] != x[k + 1]) return y[k] + (y[k + 1] - y[k]) * (t - x[k]) / (x[k + 1] - x[k]);
    for (std::size_t k = 0; k < x.size(); ++k)
      if (x[k] == t) return y[k];
    return double(NAN);
  };
  std::string csv = "design";
  for (const auto& in : w.inputs) csv += "," + in.name;
  csv += ",converged,max_load,elongation_at_max_load,tip_displacement_at_max_load,tip_gain,tip_kx_first_load,tip_ky_first_load,tip_kz_first_load,tip_kz_max_load,workspace_extent,peak_strain";
  if (w.has_target) csv += "," + std::string(metric_name(w.target_metric)) + "_at_target_load,target_error,best";
  csv += "\n";
  int best = -1;
  double best_err = INFINITY;
  std::map<int, double> at_target;
  for (auto& [d, cv] : curves) {
    if (!w.has_target) continue;
    const double v = at_load(cv.load, w.target_metric == DesignMetric::Elongation ? cv.elong : cv.disp, w.target_load);
    at_target[d] = v;
    if (cv.converged && std::isfinite(v) && std::abs(v - w.target_value) < best_err) best_err = std::abs(v - w.target_value), best = d;
  }
  for (auto& [d, cv] : curves) {
    csv += std::to_string(d);
    for (double v : cv.params) (csv += ',') += fmt_num(v);
    std::size_t imax = std::max_element(cv.load.begin(), cv.load.end()) - cv.load.begin();
    const double compliance = cv.load.size() >= 2 && cv.load[1] != cv.load[0] ? (cv.disp[1] - cv.disp[0]) / (cv.load[1] - cv.load[0]) : NAN;
    std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (const auto& t : cv.tip)
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], t[a]), hi[a] = std::max(hi[a], t[a]);
    const double extent = std::sqrt(std::pow(hi[0] - lo[0], 2) + std::pow(hi[1] - lo[1], 2) + std::pow(hi[2] - lo[2], 2));
    csv += std::string(cv.converged ? ",1," : ",0,") + fmt_num(cv.load[imax]) + "," + fmt_num(cv.elong[imax]) + "," +
           fmt_num(cv.disp[imax]) + "," + fmt_num(compliance) + "," + fmt_num(cv.k[0][0]) + "," + fmt_num(cv.k[0][1]) + "," +
           fmt_num(cv.k[0][2]) + "," + fmt_num(cv.k[imax][2]) + "," + fmt_num(extent) + "," +
           fmt_num(*std::max_element(cv.strain.begin(), cv.strain.end()));
    if (w.has_target)
      csv += "," + fmt_num(at_target[d]) + "," + fmt_num(std::abs(at_target[d] - w.target_value)) + (d == best ? ",1" : ",0");
    csv += "\n";
  }
  write_file_atomic((dir / "designs.csv").string(), csv);
  if (w.has_target) {
    nlohmann::json t = {{"metric", metric_name(w.target_metric)}, {"value", w.target_value}, {"load", w.target_load},
                        {"rule", "the converged design whose metric at the target load (interpolated linearly between loads) is closest to the value"}};
    if (best >= 0) {
      t["best_design"] = best;
      nlohmann::json params;
      for (std::size_t i = 0; i < w.inputs.size(); ++i) params[w.inputs[i].name] = curves[best].params[i];
      t["best_parameters"] = params;
      t["best_value"] = at_target[best];
      t["best_error"] = best_err;
      // between the best design and the nearest converged one on the other side of the target
      // that differs in one parameter only: that parameter interpolated linearly to the target
      const Curve& b = curves[best];
      double nearest = INFINITY;
      for (const auto& [d, cv] : curves) {
        if (d == best || !cv.converged || !std::isfinite(at_target[d])) continue;
        if ((at_target[d] - w.target_value) * (at_target[best] - w.target_value) > 0) continue;
        int differ = -1, n_differ = 0;
        for (std::size_t i = 0; i < w.inputs.size(); ++i)
          if (cv.params[i] != b.params[i]) differ = int(i), ++n_differ;
        if (n_differ != 1 || at_target[d] == at_target[best]) continue;
        const double gap = std::abs(cv.params[differ] - b.params[differ]);
        if (gap >= nearest) continue;
        nearest = gap;
        const double f = (w.target_value - at_target[best]) / (at_target[d] - at_target[best]);
        t["interpolated"] = {{"parameter", w.inputs[differ].name},
                             {"value", b.params[differ] + f * (cv.params[differ] - b.params[differ])},
                             {"between_designs", {best, d}},
                             {"note", "an estimate: linear between two converged designs that bracket the target; run that design to confirm"}};
      }
    } else {
      t["best_design"] = nullptr;
    }
    j["design_target"] = t;
  }
  // curves: one per design, labelled by its parameters
  auto label = [&](const Curve& cv) {
    std::string l;
    for (std::size_t i = 0; i < w.inputs.size(); ++i) {
      const std::string& n = w.inputs[i].name;
      char b[64];
      std::snprintf(b, sizeof b, "%s=%g", n.substr(n.find('.') + 1).c_str(), cv.params[i]);
      if (!l.empty()) l += ' ';
      l += b;
    }
    return l;
  };
  const struct {
    const char* file;
    const char* y;
    std::vector<double> Curve::*field;
  } plots[] = {{"design_elongation.svg", "elongation (tip dz / rest length)", &Curve::elong},
               {"design_tip_displacement.svg", "tip displacement", &Curve::disp},
               {"design_peak_strain.svg", "peak principal strain", &Curve::strain}};
  for (const auto& pl : plots) {
    CurvePlot cp;
    cp.title = std::string(pl.y) + " against " + w.load_actuator + " (" + std::to_string(curves.size()) + " designs)";
    cp.x_label = w.load_actuator + " load (its valueType)";
    cp.y_label = pl.y;
    for (const auto& [d, cv] : curves) cp.series.push_back({label(cv), cv.load, cv.*pl.field});
    if (w.has_target && ((w.target_metric == DesignMetric::Elongation && pl.field == &Curve::elong) ||
                         (w.target_metric == DesignMetric::TipDisplacement && pl.field == &Curve::disp))) {
      cp.has_target = true;
      cp.target_x = w.target_load;
      cp.target_y = w.target_value;
      cp.target_label = "target";
    }
    write_curves_svg((dir / pl.file).string(), cp);
  }
}

// Scatter plots of the first effector's positions in three projections.
void scatter_outputs(const SceneDef& scene, const fs::path& dir, const std::string& header,
                     const std::map<int, std::string>& rows, const std::string& prefix, const std::string& color_column,
                     const std::string& color_label, const std::string& what) {
  if (scene.effectors.empty()) return;
  const std::string name = scene.effectors[0].name;
  const std::vector<std::string> h = split(header);
  const int e0 = column(h, name + ".x"), cc = column(h, color_column), cv = column(h, "converged");
  std::vector<double> px, py, pz, color;
  std::vector<char> failed;
  for (const auto& [id, line] : rows) {
    const std::vector<std::string> c = split(line);
    if (c.size() != h.size() || e0 < 0) continue;
    px.push_back(std::strtod(c[e0].c_str(), nullptr));
    py.push_back(std::strtod(c[e0 + 1].c_str(), nullptr));
    pz.push_back(std::strtod(c[e0 + 2].c_str(), nullptr));
    color.push_back(cc >= 0 ? std::strtod(c[cc].c_str(), nullptr) : NAN);
    failed.push_back(cv >= 0 && c[cv] != "1");
  }
  int n_ok = 0;
  for (char f : failed) n_ok += !f;
  const char* axes[3][2] = {{"x", "y"}, {"x", "z"}, {"y", "z"}};
  const std::vector<double>* data[3][2] = {{&px, &py}, {&px, &pz}, {&py, &pz}};
  for (int k = 0; k < 3; ++k) {
    ScatterPlot p;
    p.title = what + " of " + name + " (" + std::to_string(n_ok) + " equilibria), " + axes[k][0] + "-" + axes[k][1];
    p.x_label = name + "." + axes[k][0];
    p.y_label = name + "." + axes[k][1];
    p.color_label = color_label;
    p.x = *data[k][0];
    p.y = *data[k][1];
    p.color = color;
    p.failed = failed;
    write_scatter_svg((dir / (prefix + "_" + std::string(axes[k][0]) + axes[k][1] + ".svg")).string(), p);
  }
}

}  // namespace

SweepOutcome run_sweep(const std::string& scene_path, const std::string& out_dir, bool progress, const SweepRanks& ranks) {
  const bool parallel = ranks.size > 1;
  auto barrier = [&] {
    if (parallel && ranks.barrier) ranks.barrier();
  };
  const auto t0 = std::chrono::steady_clock::now();
  const SceneDef scene = load_scene(scene_path);
  if (!scene.sweep.present) throw InputError(scene_path + ": the scene has no `sweep:` section");
  const SweepKind kind = scene.sweep.kind;
  // the fingerprint covers the scene text and the content of every file it reads: a mesh or cavity
  // surface edited between a killed sweep and its restart must not mix old rows into new results
  const std::string definition = read_text(scene_path);
  uint64_t hash = fnv1a(definition);
  nlohmann::json files = nlohmann::json::array();
  for (const auto& [role, path] : input_files(scene)) {
    const std::string content = read_text(path);
    const uint64_t h = fnv1a(content);
    files.push_back({{"role", role}, {"path", fs::absolute(path).string()}, {"bytes", content.size()}, {"fnv1a64", hex64(h)}});
    hash = fnv1a(role + '\0' + hex64(h), hash);
  }
  const std::string fingerprint = "fnv1a64:" + hex64(hash);
  const fs::path dir(out_dir), csv = dir / "results.csv", meta = dir / "sweep.json";
  if (fs::exists(dir) && !fs::is_directory(dir)) throw InputError(out_dir + ": --out names a file, not a folder");
  fs::create_directories(dir);
  // one writer per folder (rank 0 holds it for the whole job: mpirun ends the job if it is refused)
  std::unique_ptr<SweepLock> lock;
  if (ranks.rank == 0) {
    lock = std::make_unique<SweepLock>(dir);
    if (!lock->stale().empty())
      spdlog::warn("{}: took over a stale lock (its owner, {}, is no longer running)", out_dir, lock->stale().substr(0, lock->stale().find('\n')));
  }
  if (fs::exists(meta)) {
    nlohmann::json old;
    try {
      old = nlohmann::json::parse(read_text(meta));
    } catch (const std::exception&) {
      throw InputError(meta.string() + ": not a Tendril sweep.json; refusing to overwrite " + out_dir);
    }
    if (!old.is_object() || !old.contains("fingerprint") || !old["fingerprint"].is_string())
      throw InputError(meta.string() + ": not a Tendril sweep.json (no fingerprint); refusing to overwrite " + out_dir);
    if (old.value("fingerprint", std::string()) != fingerprint) {
      // name what changed when the old sweep recorded its files
      std::string changed;
      if (old.contains("input_files") && old["input_files"].is_array() &&
          old.value("scene_fnv1a64", std::string()) == hex64(fnv1a(definition)))
        for (const auto& f : files) {
          bool same = false;
          for (const auto& o : old["input_files"])
            same |= o.is_object() && o.value("role", std::string()) == f["role"].get<std::string>() &&
                    o.value("fnv1a64", std::string()) == f["fnv1a64"].get<std::string>();
          if (!same) changed += (changed.empty() ? "" : ", ") + f["role"].get<std::string>() + " " + f["path"].get<std::string>();
        }
      if (!changed.empty())
        throw InputError(out_dir + " holds a sweep of this scene begun with other input files: the " + changed +
                         " changed since (its content differs), so its finished rows would mix two bodies; "
                         "choose another --out folder or remove it");
      throw InputError(out_dir + " holds a different sweep (" + old.value("scene", std::string("?")) +
                       "); choose another --out folder or remove it");
    }
  } else {
    for (const char* f : {"results.csv", "designs.csv"})
      if (fs::exists(dir / f))
        throw InputError((dir / f).string() + " exists but " + meta.string() + " does not: refusing to overwrite it");
  }

  Plan plan = kind == SweepKind::Reachability ? reachability_plan(scene)
              : kind == SweepKind::Design     ? design_plan(scene)
                                              : workspace_plan(scene);
  const auto& chains = plan.chains;
  const int total = plan.n_samples;

  nlohmann::json j;
  j["scene"] = fs::absolute(scene_path).string();
  j["fingerprint"] = fingerprint;
  j["scene_fnv1a64"] = hex64(fnv1a(definition));
  j["input_files"] = files;
  j["kind"] = kind == SweepKind::Reachability ? "reachability" : kind == SweepKind::Design ? "design" : "workspace";
  j["sampling"] = sampling_name(scene.sweep.sampling);
  j["seed"] = scene.sweep.seed;
  if (scene.sweep.sampling == Sampling::Sobol) j["scramble"] = scene.sweep.scramble;
  j["samples"] = total;
  j["chains"] = chains.size();
  j["chain_length"] = kind == SweepKind::Design ? int(scene.sweep.loads.size()) : scene.sweep.chain_length;
  j["inputs"] = nlohmann::json::array();
  for (const auto& in : scene.sweep.inputs) {
    nlohmann::json e = {{"name", in.name}, {"range", {in.lo, in.hi}}, {"count", in.count}};
    if (!in.values.empty()) e["values"] = in.values;
    j["inputs"].push_back(e);
  }
  for (auto& [k, v] : plan.info.items()) j[k] = v;
  j["tolerances"] = {{"residual", scene.solver.tolerance}, {"lambda", scene.lambda_tolerance},
                     {"effector", scene.effector_tolerance}, {"maxIterations", scene.solver.max_iterations}};
  j["residual_definition"] = "||F_ext - F(x) + H^T lambda|| over the free DOFs / max(||F_ext|| and ||F(x)|| over all "
                             "DOFs, ||H^T lambda|| over the free DOFs, reference), reference = 0 here (the static task's largest ||F(x)|| "
                             "right after a prescribed motion was applied)";
  j["version"] = "tendril 0.1.0";
  j["complete"] = false;
  if (!fs::exists(meta) && ranks.rank == 0) write_file_atomic(meta.string(), j.dump(2) + "\n");

  // resume: complete rows already in results.csv and in any rank's part file (a torn last
  // line is dropped)
  std::map<int, std::string> done;
  auto read_rows = [&](const fs::path& file, bool has_header) {
    if (!fs::exists(file)) return;
    const std::string text = read_text(file);
    std::istringstream in(text);
    std::string line;
    bool first = has_header;
    while (std::getline(in, line)) {
      if (first) {
        first = false;
        continue;
      }
      if (in.eof() && !text.empty() && text.back() != '\n') break;
      const std::size_t comma = line.find(',');
      if (comma == std::string::npos) continue;
      try {
        const int id = std::stoi(line.substr(0, comma));
        if (id >= 0 && id < total) done[id] = line;
      } catch (const std::exception&) {
      }
    }
  };
  read_rows(csv, true);
  auto part_files = [&] {
    std::vector<fs::path> parts;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind("results.rank", 0) == 0 && e.path().extension() == ".part") parts.push_back(e.path());
    std::sort(parts.begin(), parts.end());
    return parts;
  };
  const std::vector<fs::path> parts = part_files();
  for (const auto& p : parts) read_rows(p, false);
  auto chain_done = [&](std::size_t c) { return std::all_of(chains[c].begin(), chains[c].end(), [&](int s) { return done.count(s) > 0; }); };
  std::vector<char> skip(chains.size(), 0);
  int resumed = 0;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    skip[c] = chain_done(c);
    if (skip[c]) resumed += int(chains[c].size());
    if (int(c) % ranks.size != ranks.rank) skip[c] = 1;  // another rank's chain
  }
  barrier();  // every rank has read the old files before rank 0 rewrites them
  // rank 0 rewrites results.csv with the whole chains finished so far and drops the parts;
  // each rank then appends its chains to its own part file
  const fs::path appends = parallel ? dir / ("results.rank" + std::to_string(ranks.rank) + ".part") : csv;
  if (ranks.rank == 0) {
    std::string text = plan.header + "\n";
    for (std::size_t c = 0; c < chains.size(); ++c)
      if (chain_done(c))
        for (int s : chains[c]) text += done[s] + "\n";
    write_file_atomic(csv.string(), text);
    for (const auto& p : parts) fs::remove(p);
  }
  barrier();

  const bool tty = isatty(STDERR_FILENO);
  progress = progress && ranks.rank == 0;  // rank 0 reports its own share
  int finished = resumed, computed = 0;
  auto last_print = std::chrono::steady_clock::now();
  const auto start = last_print;
  plan.run(skip, [&](int, const std::vector<Row>& rows) {
    std::string lines;
    for (const Row& r : rows) lines += r + "\n";
    append_durable(appends, lines);
    finished += int(rows.size());
    computed += int(rows.size());
    // test hook: die like kill -9 after this many chains of this run (no cleanup at all)
    static const char* stop = std::getenv("TENDRIL_TEST_KILL_AFTER_CHAINS");
    static int chains_this_run = 0;
    if (stop && ++chains_this_run >= std::atoi(stop)) std::_Exit(137);
    const auto now = std::chrono::steady_clock::now();
    if (progress && (std::chrono::duration<double>(now - last_print).count() > (tty ? 0.2 : 2.0) || finished == total)) {
      last_print = now;
      const double el = std::chrono::duration<double>(now - start).count();
      const double rate = (finished - resumed) / std::max(el, 1e-9);
      const double eta = rate > 0 ? (total - finished) / rate : 0;
      const int width = 30, filled = int(width * double(finished) / total);
      if (tty)
        std::fprintf(stderr, "\r[%s%s] %d/%d samples, %.1f/s, ETA %.1f s ", std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), finished, total, rate, eta);
      else
        std::fprintf(stderr, "sweep: %d/%d samples (%.0f%%), %.1f samples/s, ETA %.1f s\n", finished, total,
                     100.0 * finished / total, rate, eta);
    }
  });
  if (progress && tty) std::fprintf(stderr, "\n");
  barrier();  // every rank's part file is complete
  SweepOutcome out;
  if (ranks.rank != 0) {
    out.samples = total;
    out.computed = computed;
    return out;
  }

  // the final file: every row, sorted by sample
  std::map<int, std::string> rows = done;
  if (!parallel) {
    done.clear();
    read_rows(csv, true);
    for (auto& [id, line] : done) rows[id] = line;
    out.computed = computed;
  } else {
    for (const auto& p : part_files()) {
      done.clear();
      read_rows(p, false);
      for (auto& [id, line] : done) rows[id] = line;
      out.computed += int(done.size());
    }
  }
  std::string text = plan.header + "\n";
  // iterations of the converged samples by count; the failed ones (not converged, or a row that
  // is not finite) in a bucket of their own, never counted as equilibria
  std::map<int, int> histogram;
  int failed = 0;
  std::map<int, int> iterations;
  std::map<int, bool> converged;
  const std::vector<std::string> head = split(plan.header);
  const int c_conv = column(head, "converged"), c_iter = column(head, "iterations");
  for (const auto& [id, line] : rows) {
    text += line + "\n";
    const std::vector<std::string> cols = split(line);
    const bool conv = c_conv >= 0 && int(cols.size()) > c_conv && cols[c_conv] == "1";
    out.converged += conv;
    converged[id] = conv;
    if (c_iter >= 0 && int(cols.size()) > c_iter) iterations[id] = std::atoi(cols[c_iter].c_str());
    if (conv)
      ++histogram[iterations[id]];
    else
      ++failed;
  }
  write_file_atomic(csv.string(), text);
  if (parallel)
    for (const auto& p : part_files()) fs::remove(p);
  j["ranks"] = ranks.size;

  // continuation: chain starts are cold (from rest), the others warm; and a fixed subset of
  // warm samples re-run cold, sample for sample
  {
    long cold_it = 0, warm_it = 0;
    int n_cold = 0, n_warm = 0;
    for (const auto& ch : chains)
      for (std::size_t k = 0; k < ch.size(); ++k) {
        if (!iterations.count(ch[k])) continue;
        (k == 0 ? cold_it : warm_it) += iterations[ch[k]];
        ++(k == 0 ? n_cold : n_warm);
      }
    nlohmann::json c;
    c["chain_starts"] = {{"samples", n_cold}, {"mean_iterations", n_cold ? double(cold_it) / n_cold : 0.0},
                         {"note", "the first sample of each chain starts from rest (cold)"}};
    c["warm_started"] = {{"samples", n_warm}, {"mean_iterations", n_warm ? double(warm_it) / n_warm : 0.0},
                         {"note", "every other sample starts from the previous sample's equilibrium"}};
    const int n_check = scene.sweep.cold_check >= 0 ? scene.sweep.cold_check : kind == SweepKind::Design ? 1 : 16;
    const std::vector<int> ids = cold_samples(chains, n_check);
    if (!ids.empty()) {
      const auto cold = plan.run_cold(ids);
      long w = 0, k = 0;
      int both = 0;
      nlohmann::json list = nlohmann::json::array();
      for (std::size_t i = 0; i < ids.size(); ++i) {
        list.push_back({{"sample", ids[i]}, {"warm_iterations", iterations[ids[i]]}, {"cold_iterations", cold[i].first},
                        {"warm_converged", converged[ids[i]]}, {"cold_converged", cold[i].second}});
        if (converged[ids[i]] && cold[i].second) w += iterations[ids[i]], k += cold[i].first, ++both;
      }
      nlohmann::json check = {{"method", "the middle sample of evenly spaced chains (fixed by the definition) solved again "
                                         "from rest; its warm iterations come from results.csv"},
                              {"samples", list}, {"both_converged", both}, {"warm_iterations", w}, {"cold_iterations", k},
                              {"saved_iterations", k - w}};
      if (both > 0) {
        check["saved_per_sample"] = double(k - w) / both;
        check["saved_fraction"] = k > 0 ? double(k - w) / double(k) : 0.0;
        check["estimated_saved_iterations_whole_sweep"] = double(k - w) / both * n_warm;
      }
      c["cold_check"] = check;
    }
    j["continuation"] = c;
  }

  if (kind == SweepKind::Workspace) {
    scatter_outputs(scene, dir, plan.header, rows, "workspace", scene.sweep.inputs[0].actuator + ".input",
                    scene.sweep.inputs[0].actuator + " input", "workspace");
  } else if (kind == SweepKind::Reachability) {
    scatter_outputs(scene, dir, plan.header, rows, "reachability", scene.effectors[0].name + ".error",
                    scene.effectors[0].name + " error", "reached positions");
    int reached = 0;
    const std::vector<std::string> h = split(plan.header);
    const int cr = column(h, "reached");
    for (const auto& [id, line] : rows) {
      const auto c = split(line);
      reached += cr >= 0 && int(c.size()) > cr && c[cr] == "1";
    }
    j["reached"] = reached;
  } else {
    design_outputs(scene, dir, plan.header, rows, j);
  }
  nlohmann::json hist = nlohmann::json::object();
  for (const auto& [k, v] : histogram) hist[std::to_string(k)] = v;
  j["iterations_histogram"] = hist;
  j["iterations_histogram_note"] = "converged samples by their iteration count; failed samples are counted in "
                                   "failed_samples, not here";
  j["failed_samples"] = failed;
  j["converged"] = out.converged;
  j["complete"] = true;
  out.samples = total;
  out.resumed = resumed;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  j["seconds_last_run"] = out.seconds;
  j["computed_last_run"] = out.computed;
  write_file_atomic(meta.string(), j.dump(2) + "\n");
  return out;
}

}  // namespace tendril
