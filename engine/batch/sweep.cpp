#include "engine/batch/sweep.hpp"

#include <fcntl.h>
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
#include <numeric>
#include <random>
#include <sstream>

#include "engine/batch/batch.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/output/svg_plot.hpp"
#include "engine/output/write_results.hpp"

namespace tendril {

namespace fs = std::filesystem;

std::vector<std::vector<double>> sweep_samples(const SweepDef& w) {
  const std::size_t d = w.inputs.size();
  std::vector<std::vector<double>> out;
  if (w.sampling == "grid") {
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
  if (w.sampling == "random") {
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
  if (w.sampling != "grid") {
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

std::string header(const Model& m, const SweepDef& w) {
  const ConstraintSet& c = m.constraints;
  std::string h = "sample";
  for (const auto& in : w.inputs) h += "," + in.actuator + ".input";
  for (const auto& e : c.effectors) h += "," + e.def.name + ".x," + e.def.name + ".y," + e.def.name + ".z";
  for (const auto& a : c.actuators)
    h += "," + a.def.name + ".lambda," + a.def.name + ".delta," + a.def.name +
         (a.def.type == ActuatorType::Cable ? ".length" : ".volume");
  for (const auto& s : c.sensors) h += "," + s.def.name + ".length";
  return h + ",energy,converged,iterations,residual";
}

std::string row(const BatchResult& r, const std::vector<double>& inputs) {
  std::string s = std::to_string(r.id);
  char buf[40];
  auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.17g", v);
    s += buf;
  };
  for (double v : inputs) num(v);
  const ConstraintSample& last = r.last;
  for (const auto& e : last.effector)
    for (double v : e) num(v);
  for (std::size_t i = 0; i < last.lambda.size(); ++i) num(last.lambda[i]), num(last.delta[i]), num(last.measure[i]);
  for (double v : last.sensor) num(v);
  num(r.energy);
  s += std::string(",") + (r.converged ? "1" : "0") + "," + std::to_string(r.iterations);
  num(r.residual);
  return s;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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

}  // namespace

SweepOutcome run_sweep(const std::string& scene_path, const std::string& out_dir, bool progress, const SweepRanks& ranks) {
  const bool parallel = ranks.size > 1;
  auto barrier = [&] {
    if (parallel && ranks.barrier) ranks.barrier();
  };
  const auto t0 = std::chrono::steady_clock::now();
  const SceneDef scene = load_scene(scene_path);
  if (!scene.sweep.present) throw InputError(scene_path + ": the scene has no `sweep:` section");
  if (scene.task != TaskKind::Forward) throw InputError(scene_path + ": task: a workspace sweep runs the forward task");
  const std::string definition = read_text(scene_path);
  const std::size_t fingerprint = std::hash<std::string>{}(definition);
  const fs::path dir(out_dir), csv = dir / "results.csv", meta = dir / "sweep.json";
  fs::create_directories(dir);
  if (fs::exists(meta)) {
    nlohmann::json old;
    try {
      old = nlohmann::json::parse(read_text(meta));
    } catch (const std::exception&) {
      throw InputError(meta.string() + ": not a Tendril sweep.json; refusing to overwrite " + out_dir);
    }
    if (old.value("fingerprint", std::string()) != std::to_string(fingerprint))
      throw InputError(out_dir + " holds a different sweep (" + old.value("scene", std::string("?")) +
                       "); choose another --out folder or remove it");
  } else if (fs::exists(csv)) {
    throw InputError(csv.string() + " exists but " + meta.string() + " does not: refusing to overwrite it");
  }

  auto model = build_model(scene);
  const auto samples = sweep_samples(scene.sweep);
  const auto chains = sweep_chains(scene.sweep, samples);
  BatchRequest req;
  for (const auto& in : scene.sweep.inputs)
    for (int i = 0; i < model->constraints.n_actuators(); ++i)
      if (model->constraints.actuators[i].def.name == in.actuator) req.actuators.push_back(i);
  req.values = samples;
  req.chains = chains;

  nlohmann::json j;
  j["scene"] = fs::absolute(scene_path).string();
  j["fingerprint"] = std::to_string(fingerprint);
  j["sampling"] = scene.sweep.sampling;
  j["seed"] = scene.sweep.seed;
  j["samples"] = samples.size();
  j["chains"] = chains.size();
  j["chain_length"] = scene.sweep.chain_length;
  j["inputs"] = nlohmann::json::array();
  for (const auto& in : scene.sweep.inputs)
    j["inputs"].push_back({{"actuator", in.actuator}, {"range", {in.lo, in.hi}}, {"count", in.count}});
  j["tolerances"] = {{"residual", scene.solver.tolerance}, {"lambda", scene.lambda_tolerance},
                     {"effector", scene.effector_tolerance}, {"maxIterations", scene.solver.max_iterations}};
  j["residual_definition"] = "||F_ext - F(x) + H^T lambda|| over the free DOFs / max(||F_ext||, ||F(x)||, ||H^T lambda||)";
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
        done[std::stoi(line.substr(0, comma))] = line;
      } catch (const std::exception&) {
      }
    }
  };
  read_rows(csv, true);
  std::vector<fs::path> parts;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("results.rank", 0) == 0 && e.path().extension() == ".part") parts.push_back(e.path());
  std::sort(parts.begin(), parts.end());
  for (const auto& p : parts) read_rows(p, false);
  std::vector<char> skip(chains.size(), 0);
  int resumed = 0;
  for (std::size_t c = 0; c < chains.size(); ++c) {
    skip[c] = std::all_of(chains[c].begin(), chains[c].end(), [&](int s) { return done.count(s) > 0; });
    if (skip[c]) resumed += int(chains[c].size());
    if (int(c) % ranks.size != ranks.rank) skip[c] = 1;  // another rank's chain
  }
  barrier();  // every rank has read the old files before rank 0 rewrites them
  // rank 0 rewrites results.csv with the whole chains finished so far and drops the parts;
  // each rank then appends its chains to its own part file
  const fs::path appends = parallel ? dir / ("results.rank" + std::to_string(ranks.rank) + ".part") : csv;
  if (ranks.rank == 0) {
    std::string text = header(*model, scene.sweep) + "\n";
    for (std::size_t c = 0; c < chains.size(); ++c)
      if (std::all_of(chains[c].begin(), chains[c].end(), [&](int s) { return done.count(s) > 0; }))
        for (int s : chains[c]) text += done[s] + "\n";
    write_file_atomic(csv.string(), text);
    for (const auto& p : parts) fs::remove(p);
  }
  barrier();

  const bool tty = isatty(STDERR_FILENO);
  progress = progress && ranks.rank == 0;  // rank 0 reports its own share
  int finished = resumed;
  auto last_print = std::chrono::steady_clock::now();
  const auto start = last_print;
  const int total = int(samples.size());
  const auto results = run_batch(*model, req, skip, [&](int c, const std::vector<BatchResult>& rs) {
    std::string lines;
    for (const BatchResult& r : rs) lines += row(r, samples[r.id]) + "\n";
    append_durable(appends, lines);
    finished += int(rs.size());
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
        std::fprintf(stderr, "\r[%s%s] %d/%d samples, %.0f/s, ETA %.1f s ", std::string(filled, '#').c_str(),
                     std::string(width - filled, '.').c_str(), finished, total, rate, eta);
      else
        std::fprintf(stderr, "sweep: %d/%d samples (%.0f%%), %.0f samples/s, ETA %.1f s\n", finished, total,
                     100.0 * finished / total, rate, eta);
    }
  });
  if (progress && tty) std::fprintf(stderr, "\n");
  barrier();  // every rank's part file is complete
  SweepOutcome out;
  if (ranks.rank != 0) {
    out.samples = total;
    out.computed = int(results.size());
    return out;
  }

  // the final file: every row, sorted by sample
  std::map<int, std::string> rows = done;
  for (const BatchResult& r : results) rows[r.id] = row(r, samples[r.id]);
  if (parallel) {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind("results.rank", 0) == 0 && e.path().extension() == ".part") {
        done.clear();
        read_rows(e.path(), false);
        for (auto& [id, line] : done) rows[id] = line;
        out.computed += int(done.size());
      }
  }
  std::string text = header(*model, scene.sweep) + "\n";
  std::map<int, int> histogram;
  for (const auto& [id, line] : rows) {
    text += line + "\n";
    std::vector<std::string> cols;
    std::stringstream ls(line);
    for (std::string col; std::getline(ls, col, ',');) cols.push_back(col);
    const bool conv = cols.size() >= 3 && cols[cols.size() - 3] == "1";
    out.converged += conv;
    if (cols.size() >= 2) ++histogram[std::atoi(cols[cols.size() - 2].c_str())];
  }
  write_file_atomic(csv.string(), text);
  if (parallel)
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().filename().string().rfind("results.rank", 0) == 0 && e.path().extension() == ".part") fs::remove(e.path());
  j["ranks"] = ranks.size;

  // pictures: the first effector's workspace in three projections, colored by the first input
  if (!model->constraints.effectors.empty()) {
    const std::string name = model->constraints.effectors[0].def.name;
    std::vector<double> px, py, pz, color;
    for (const auto& [id, line] : rows) {
      std::vector<double> cols;
      std::stringstream ls(line);
      for (std::string col; std::getline(ls, col, ',');) cols.push_back(std::strtod(col.c_str(), nullptr));
      const std::size_t e0 = 1 + scene.sweep.inputs.size();
      if (cols.size() < e0 + 3) continue;
      color.push_back(cols[1]);
      px.push_back(cols[e0]), py.push_back(cols[e0 + 1]), pz.push_back(cols[e0 + 2]);
    }
    const std::string clabel = scene.sweep.inputs[0].actuator + " input";
    const char* axes[3][2] = {{"x", "y"}, {"x", "z"}, {"y", "z"}};
    const std::vector<double>* data[3][2] = {{&px, &py}, {&px, &pz}, {&py, &pz}};
    for (int k = 0; k < 3; ++k) {
      ScatterPlot p;
      p.title = "workspace of " + name + " (" + std::to_string(px.size()) + " equilibria), " + axes[k][0] + "-" + axes[k][1];
      p.x_label = name + "." + axes[k][0];
      p.y_label = name + "." + axes[k][1];
      p.color_label = clabel;
      p.x = *data[k][0];
      p.y = *data[k][1];
      p.color = color;
      write_scatter_svg((dir / ("workspace_" + std::string(axes[k][0]) + axes[k][1] + ".svg")).string(), p);
    }
  }
  nlohmann::json hist = nlohmann::json::object();
  for (const auto& [k, v] : histogram) hist[std::to_string(k)] = v;
  j["iterations_histogram"] = hist;
  j["converged"] = out.converged;
  j["complete"] = true;
  out.samples = total;
  if (!parallel) out.computed = int(results.size());
  out.resumed = resumed;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  j["seconds_last_run"] = out.seconds;
  j["computed_last_run"] = out.computed;
  write_file_atomic(meta.string(), j.dump(2) + "\n");
  return out;
}

}  // namespace tendril
