#include "engine/batch/sweep.hpp"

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

using namespace sweep_detail;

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
  for (const auto& [id, line] : rows) text += line + "\n";
  // the outputs below read the merged rows as typed values, parsed once
  const ResultTable table = result_table(plan.header, rows);
  const int c_conv = table.column("converged"), c_iter = table.column("iterations");
  for (const ResultTable::Record& r : table.records) {
    const bool conv = table.flag(r, c_conv);
    out.converged += conv;
    converged[r.id] = conv;
    if (table.has(r, c_iter)) iterations[r.id] = std::isfinite(r.v[c_iter]) ? int(r.v[c_iter]) : 0;
    if (conv)
      ++histogram[iterations[r.id]];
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
    scatter_outputs(scene, dir, table, "workspace", scene.sweep.inputs[0].actuator + ".input",
                    scene.sweep.inputs[0].actuator + " input", "workspace");
  } else if (kind == SweepKind::Reachability) {
    scatter_outputs(scene, dir, table, "reachability", scene.effectors[0].name + ".error",
                    scene.effectors[0].name + " error", "reached positions");
    int reached = 0;
    const int cr = table.column("reached");
    for (const ResultTable::Record& r : table.records) reached += table.flag(r, cr);
    j["reached"] = reached;
  } else {
    design_outputs(scene, dir, table, j);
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
