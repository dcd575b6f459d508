// Converged forward equilibria per second in batches (workspace sweeps), 1 and 2 threads,
// against the single-instance path run N times cold in one thread and against N separate
// `tendril run` processes (the baselines, measured in the same run).
//   bench_batch --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <sys/wait.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "engine/batch/batch.hpp"
#include "engine/batch/sweep.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "solvers/cholesky.hpp"

using namespace tendril;

namespace {

struct Case {
  std::shared_ptr<const Model> model;
  bool modified = false;  ///< the scene's Newton is modified (kept factors)
  BatchRequest chained;  ///< the sweep's own chains (warm starts)
  BatchRequest cold;     ///< one sample per chain: every sample from rest
};

// A forward workspace over each cable's stroke (displacement control), 200 samples; Newton's
// method full (a factorization per iteration) or modified (kept factors).
SceneDef workspace(const std::string& scene_file, double stroke, bool modified) {
  SceneDef s = load_scene(std::string(TENDRIL_SOURCE_DIR) + "/" + scene_file);
  s.task = TaskKind::Forward;
  s.solver.newton = modified ? NewtonKind::Modified : NewtonKind::Full;
  s.solver.tolerance = 1e-8;
  s.lambda_tolerance = 1e-8;
  s.effector_tolerance = 1e-9;
  for (auto& e : s.effectors) e.trajectory.clear();
  s.sweep = {};
  s.sweep.present = true;
  s.sweep.sampling = Sampling::Lhs;
  s.sweep.samples = 200;
  s.sweep.seed = 7;
  s.sweep.chain_length = 25;
  for (auto& a : s.actuators) {
    a.value_type = a.type == ActuatorType::Cable ? ValueType::Displacement : ValueType::Force;
    a.value = 0;
    SweepInputDef in;
    in.actuator = a.name;
    in.lo = 0;
    in.hi = stroke;
    s.sweep.inputs.push_back(in);
  }
  return s;
}

Case& get(const std::string& name, bool modified) {
  static std::map<std::pair<std::string, bool>, Case> cache;
  auto it = cache.find({name, modified});
  if (it != cache.end()) return it->second;
  SceneDef s = name == "finger"        ? workspace("scenes/finger/workspace.yaml", 15, modified)
               : name == "finger-fine" ? workspace("scenes/finger/workspace-fine.yaml", 15, modified)
               : name == "diamond"     ? workspace("scenes/diamond/diamond.yaml", 6, modified)
                                       : workspace("scenes/cbha/cbha-forward.yaml", 30, modified);
  Case c;
  c.model = build_model(s);
  for (int i = 0; i < c.model->constraints.n_actuators(); ++i) c.chained.actuators.push_back(i);
  c.chained.values = sweep_samples(s.sweep);
  c.chained.chains = sweep_chains(s.sweep, c.chained.values);
  c.cold = c.chained;
  c.cold.chains.clear();
  for (std::size_t k = 0; k < c.cold.values.size(); ++k) c.cold.chains.push_back({int(k)});
  return cache[{name, modified}] = std::move(c);
}

void report(benchmark::State& bs, const std::vector<BatchResult>& r) {
  int conv = 0;
  long iters = 0;
  for (const auto& b : r) conv += b.converged, iters += b.iterations;
  // only converged samples are equilibria; the failed ones are counted apart
  bs.counters["equilibria_per_s"] = benchmark::Counter(double(conv), benchmark::Counter::kIsIterationInvariantRate);
  bs.counters["converged"] = conv;
  bs.counters["failed"] = double(r.size()) - conv;
  bs.counters["mean_iterations"] = double(iters) / r.size();
}

const char* kNames[] = {"finger", "finger-fine", "diamond", "cbha"};

// Times run_batch of a request on `threads` threads and reports it under `label`.
void time_batch(benchmark::State& bs, const Case& c, const BatchRequest& req, int threads, const std::string& label) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  std::vector<BatchResult> r;
  for (auto _ : bs) r = run_batch(*c.model, req);
  report(bs, r);
  bs.counters["threads"] = threads;
  bs.counters["tets"] = c.model->n_tets;
  bs.SetLabel(label);
}

// args: threads, scene, Newton (0 full, 1 modified). ArgsProduct varies the first argument
// fastest: the 1- and 2-thread runs of a case follow each other, so the machine's drift barely
// enters their ratio.
void BM_BatchWarm(benchmark::State& bs) {
  const Case& c = get(kNames[bs.range(1)], bs.range(2) != 0);
  time_batch(bs, c, c.chained, int(bs.range(0)),
             std::string(kNames[bs.range(1)]) + (bs.range(2) ? ", modified Newton" : ", full Newton"));
}

void BM_SingleCold(benchmark::State& bs) {
  const Case& c = get(kNames[bs.range(0)], false);
  time_batch(bs, c, c.cold, 1, std::string(kNames[bs.range(0)]) + ": every sample from rest, one thread");
}

// The shipped workspace sweeps as they are defined (grid of 1,000 cable strokes, chains of
// 100, residual 1e-8, modified Newton: the sweep default) through run_batch: the issue's
// 1,000-equilibria-per-second target is for scenes/finger/workspace-fine.yaml on 2 threads.
void BM_ShippedSweep(benchmark::State& bs) {
  static std::map<int, Case> cache;
  const int which = int(bs.range(1));
  Case& c = cache[which];
  const std::string file = which == 0 ? "scenes/finger/workspace.yaml" : "scenes/finger/workspace-fine.yaml";
  if (!c.model) {
    const SceneDef s = load_scene(std::string(TENDRIL_SOURCE_DIR) + "/" + file);
    c.model = build_model(s);
    c.modified = s.solver.newton == NewtonKind::Modified;
    for (const auto& in : s.sweep.inputs)
      for (int i = 0; i < c.model->constraints.n_actuators(); ++i)
        if (c.model->constraints.actuators[i].name == in.actuator) c.chained.actuators.push_back(i);
    c.chained.values = sweep_samples(s.sweep);
    c.chained.chains = sweep_chains(s.sweep, c.chained.values);
  }
  time_batch(bs, c, c.chained, int(bs.range(0)),
             file + (c.modified ? " (modified Newton)" : " (full Newton)"));
}

// N separate processes, one `tendril run` each of scenes/finger/finger.yaml (the direct Finger
// scene: one forward solve, cable shortened 10 mm), the per-process baseline for a batch.
void BM_SeparateProcesses(benchmark::State& bs) {
  const std::string tendril = TENDRIL_CLI;  // the CLI built with this benchmark
  const std::string bin = std::getenv("TENDRIL_BIN") ? std::getenv("TENDRIL_BIN") : tendril;
  const int n = 20;
  for (auto _ : bs)
    for (int k = 0; k < n; ++k) {
      const std::string cmd = bin + " run " + TENDRIL_SOURCE_DIR + "/scenes/finger/finger.yaml --out /tmp/tendril-bench-proc > /dev/null 2>&1";
      if (std::system(cmd.c_str()) != 0) bs.SkipWithError("tendril run failed (set TENDRIL_BIN)");
    }
  bs.counters["equilibria_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  bs.SetLabel("finger: 20 x `tendril run` (process start, scene load, model build, solve, output)");
}

}  // namespace

BENCHMARK(BM_BatchWarm)->ArgsProduct({{1, 2}, {0, 1, 2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
// args: threads, scene
BENCHMARK(BM_ShippedSweep)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(BM_SingleCold)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_SeparateProcesses)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  solvers::set_cholmod_openmp(false);
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("blas", solvers::blas_description());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
