// The full real-time step (mode steps: one linearized step per trajectory entry x stepsPerGoal)
// of the SoftRobots scenes, steps per second on one core, with the per-stage breakdown of
// State::times, against the recorded SOFA v25.06 + SoftRobots figures (headless, one thread,
// same kind of machine). Then the compliance stage (k forward solves, W = Y^T Y) against one full
// solve on the same factor: the target is compliance / full solve <= 1 + k/4.
// Everything runs on one core: 1 BLAS thread, CHOLMOD's OpenMP off, TBB limited to 1 thread.
//   bench_inverse_step --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "solvers/cholesky.hpp"

#ifndef TENDRIL_SOURCE_DIR
#define TENDRIL_SOURCE_DIR "."
#endif

using namespace tendril;
using Clock = tendril::bench::ThreadCpuClock;  // one thread: its CPU time (the machine is shared)

namespace {

// A scene of the step benchmark: its file, the steps per trajectory entry, and the recorded SOFA
// steps/s of the matching SOFA scene (0: none recorded).
struct StepCase {
  std::string name;
  std::string file;  // relative to scenes/
  int steps_per_goal;
  double sofa_steps_per_s;
};

const std::vector<StepCase>& step_cases() {
  static const std::vector<StepCase> cases = {
      {"finger", "finger/finger.yaml", 200, 1022},          // Finger direct scene (Finger.py)
      {"finger_inverse", "finger/inverse-test.yaml", 70, 548},  // SoftRobots.Inverse Finger test
      {"diamond", "diamond/diamond.yaml", 50, 67},          // Diamond tutorial scene
      {"trunk", "trunk/trunk.yaml", 25, 0},
      {"cbha", "cbha/cbha.yaml", 25, 0},
  };
  return cases;
}

std::string scene_path(const StepCase& c) { return std::string(TENDRIL_SOURCE_DIR) + "/scenes/" + c.file; }

// Models cached per scene (and steps per goal, real-time drift): load, switch to mode steps,
// build once.
// The scene's task, in steps mode.
TaskSpec step_task(const StepCase& c) { return {load_scene(scene_path(c)).task, StaticMode::Steps}; }

std::shared_ptr<const Model> step_model(const StepCase& c, int steps_per_goal, double refactor_drift = 0) {
  static std::map<std::string, std::shared_ptr<const Model>> cache;
  auto& m = cache[c.name + "/" + std::to_string(steps_per_goal) + "/" + std::to_string(refactor_drift)];
  if (!m) {
    SceneDef s = load_scene(scene_path(c));
    s.mode = StaticMode::Steps;
    s.steps_per_goal = steps_per_goal;
    s.solver.refactor_drift = refactor_drift;
    if (c.name == "cbha") {  // pneumatic: the steps scheme that tracks it (docs/scene-format.md)
      s.free_motion_keeps_actuation = true;
      for (auto& a : s.actuators) a.max_force_variation = 5;  // kPa per step
    }
    m = build_model(s);
  }
  return m;
}

// Back to the rest state with no multipliers: every iteration runs the same trajectory.
void reset(State& st) { st.reset(); }

const char* kind_name(solvers::FactorKind k) { return solvers::factor_kind_name(k); }

void model_counters(benchmark::State& bs, const Model& m) {
  bs.counters["k_rows"] = m.constraints.n_rows();
  bs.counters["n_free"] = m.n_free;
  bs.counters["n_tets"] = m.n_tets;
  if (m.symbolic) {
    const solvers::FactorStats fs = solvers::factor_stats(*m.symbolic);
    bs.counters["nnz_L"] = fs.nnz_factor;
    bs.counters["nnz_K"] = double(m.pattern.rowind.size());
    bs.counters["MFLOP_fact"] = fs.flops * 1e-6;
  }
}

// ms per step of each stage (State::times, wall time) and the rest of the step.
void stage_counters(benchmark::State& bs, const step::StageTimes& t, double n, double seconds) {
  const double ms = 1e3 / n;
  bs.counters["rot"] = t.rotations * ms;
  bs.counters["int_forces"] = t.internal_forces * ms;
  bs.counters["factorize"] = t.factorize * ms;
  bs.counters["free_motion"] = t.free_motion * ms;
  bs.counters["constraints"] = t.constraints * ms;
  bs.counters["compliance"] = t.compliance * ms;
  bs.counters["qp"] = t.qp * ms;
  bs.counters["correction"] = t.correction * ms;
  const double staged = t.rotations + t.internal_forces + t.factorize + t.free_motion + t.constraints + t.compliance +
                        t.qp + t.correction;
  bs.counters["other"] = (seconds - staged) * ms;  // row evaluation in evaluate/sample, bookkeeping
}

// Runs the trajectory from rest once per benchmark iteration; returns the steps run (0 after an
// error) and adds the thread CPU seconds spent to `seconds`.
int64_t timed_runs(benchmark::State& bs, const Model& m, const TaskSpec& task, State& st, double& seconds) {
  int64_t total_steps = 0;
  for (auto _ : bs) {
    bs.PauseTiming();
    reset(st);
    bs.ResumeTiming();
    const auto t0 = Clock::now();
    const ConstrainedResult r = tendril::solve_constrained(m, st, task);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    benchmark::DoNotOptimize(st.u.data());
    total_steps += r.iterations;
    if (!r.completed) {
      bs.SkipWithError(("run did not complete: " + r.status).c_str());
      return 0;
    }
    // the relative force residual after the last step: near 1 means the trajectory diverged
    // (one linearization per step with lambda_a = 0 in the free motion; see the closing note)
    bs.counters["final_residual"] = r.residual;
  }
  return total_steps;
}

// The full step: solve_constrained in mode steps, from rest, per iteration.
void BM_Step(benchmark::State& bs, StepCase c) {
  const std::shared_ptr<const Model> model = step_model(c, c.steps_per_goal);
  const Model& m = *model;
  const TaskSpec task = step_task(c);
  State st = m.make_state();
  reset(st);
  tendril::solve_constrained(m, st, task);  // warm-up: sizes every buffer, CHOLMOD workspace, QP solver
  st.times = {};
  double seconds = 0;
  const int64_t total_steps = timed_runs(bs, m, task, st, seconds);
  if (total_steps == 0) return;
  const double n = double(total_steps);
  const step::StageTimes& t = st.times;
  const double ms = 1e3 / n;
  bs.counters["steps_per_s"] = n / seconds;  // of the thread's CPU time (the stage times are wall time)
  bs.counters["ms_step"] = seconds * ms;
  stage_counters(bs, t, n, seconds);
  if (m.symbolic && t.factorize > 0)
    bs.counters["fact_GFLOPs"] = solvers::factor_stats(*m.symbolic).flops * double(t.n_factorize) / t.factorize * 1e-9;
  bs.counters["evals_step"] = double(t.n_internal_forces) / n;  // assemblies per step
  bs.counters["steps_run"] = double(total_steps) / double(bs.iterations());
  model_counters(bs, m);
  if (c.sofa_steps_per_s > 0) bs.counters["x_SOFA"] = n / seconds / c.sofa_steps_per_s;
}

// Compliance (k forward solves + W = Y^T Y) vs one full solve on the same factor, after one step.
void BM_ComplianceVsSolve(benchmark::State& bs, StepCase c) {
  const std::shared_ptr<const Model> model = step_model(c, 1);
  const Model& m = *model;
  State st = m.make_state();
  reset(st);
  tendril::solve_constrained(m, st, step_task(c));  // leaves a valid factor and H^T at x_free
  const int k = m.constraints.n_rows();
  std::vector<double> rhs(st.residual.begin(), st.residual.end()), x(m.n_free);
  if (std::all_of(rhs.begin(), rhs.end(), [](double v) { return v == 0; })) rhs.assign(m.n_free, 1.0);
  constexpr int kReps = 50;
  st.factor->solve(rhs.data(), x.data(), 1);  // warm-up (CHOLMOD's solve workspaces per nrhs)
  step::compliance(m, st);
  double solve_s = 0, compliance_s = 0;
  for (auto _ : bs) {
    auto t0 = Clock::now();
    for (int i = 0; i < kReps; ++i) st.factor->solve(rhs.data(), x.data(), 1);
    auto t1 = Clock::now();
    for (int i = 0; i < kReps; ++i) step::compliance(m, st);
    auto t2 = Clock::now();
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(st.w.data());
    solve_s += std::chrono::duration<double>(t1 - t0).count();
    compliance_s += std::chrono::duration<double>(t2 - t1).count();
  }
  const double reps = double(bs.iterations()) * kReps;
  bs.counters["solve_us"] = solve_s / reps * 1e6;
  bs.counters["compl_us"] = compliance_s / reps * 1e6;
  bs.counters["ratio"] = compliance_s / solve_s;
  bs.counters["bound"] = 1.0 + k / 4.0;
  bs.counters["within"] = compliance_s / solve_s <= 1.0 + k / 4.0 ? 1 : 0;
  model_counters(bs, m);
  bs.SetLabel(m.symbolic ? kind_name(solvers::factor_stats(*m.symbolic).kind) : "");
}

// The real-time mode (solver.refactorDrift): the same trajectory as BM_Step, refactoring only
// when an element rotated more than `drift` radians since the last factorization. Reports the
// steps/s, the factorizations per step and the effector error against the exact mode (refactor
// every step), as the largest distance over the steps relative to the effector's travel.
void BM_RealTime(benchmark::State& bs, StepCase c, double drift) {
  const auto exact_model = step_model(c, c.steps_per_goal);
  const auto model = step_model(c, c.steps_per_goal, drift);
  State exact_state = exact_model->make_state();
  reset(exact_state);
  const TaskSpec task = step_task(c);
  const ConstrainedResult exact = tendril::solve_constrained(*exact_model, exact_state, task);
  const Model& m = *model;
  State st = m.make_state();
  reset(st);
  const ConstrainedResult r = tendril::solve_constrained(m, st, task);  // warm-up
  double error = 0, travel = 0;
  for (std::size_t k = 0; k < r.samples.size() && k < exact.samples.size(); ++k)
    for (std::size_t e = 0; e < r.samples[k].effector.size(); ++e) {
      double d = 0, t = 0;
      for (int a = 0; a < 3; ++a) {
        const double x = exact.samples[k].effector[e][a];
        d += std::pow(r.samples[k].effector[e][a] - x, 2);
        t += std::pow(x - exact.samples.front().effector[e][a], 2);
      }
      error = std::max(error, std::sqrt(d));
      travel = std::max(travel, std::sqrt(t));
    }
  st.times = {};
  st.refactorizations = 0;
  double seconds = 0;
  const int64_t total_steps = timed_runs(bs, m, task, st, seconds);
  if (total_steps == 0) return;
  const double n = double(total_steps);
  bs.counters["steps_per_s"] = n / seconds;
  bs.counters["ms_step"] = 1e3 * seconds / n;
  bs.counters["refactor_per_step"] = double(st.refactorizations) / n;
  stage_counters(bs, st.times, n, seconds);
  bs.counters["effector_error"] = error;
  bs.counters["error_of_travel"] = travel > 0 ? error / travel : 0;
  // no x_SOFA here: SOFA has no stale-factor mode, so a ratio against its refactor-every-step
  // figure would compare different computations (issue 10)
  bs.SetLabel(c.file + ", refactorDrift " + std::to_string(drift) + " rad");
}

}  // namespace

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  solvers::set_cholmod_openmp(false);
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  benchmark::Initialize(&argc, argv);

  std::string skipped;
  for (const StepCase& c : step_cases()) {
    if (!std::filesystem::exists(scene_path(c))) {
      skipped += (skipped.empty() ? "" : ", ") + c.file;
      continue;
    }
    benchmark::RegisterBenchmark(("BM_Step/" + c.name).c_str(), BM_Step, c)
        ->Unit(benchmark::kMillisecond)
        ->MinTime(1.0)
        ->UseRealTime();
  }
  for (const StepCase& c : step_cases()) {
    if (c.name != "diamond" && c.name != "finger_inverse" && c.name != "cbha") continue;
    if (!std::filesystem::exists(scene_path(c))) continue;
    for (double drift : {0.01, 0.03, 0.1})
      benchmark::RegisterBenchmark(("BM_RealTime/" + c.name + "/drift" + std::to_string(drift)).c_str(), BM_RealTime,
                                   c, drift)
          ->Unit(benchmark::kMillisecond)
          ->MinTime(1.0)
          ->UseRealTime();
  }
  for (const StepCase& c : step_cases()) {
    if (c.name == "finger") continue;  // forward, one displacement-controlled row: the others cover it
    if (!std::filesystem::exists(scene_path(c))) continue;
    benchmark::RegisterBenchmark(("BM_ComplianceVsSolve/" + c.name).c_str(), BM_ComplianceVsSolve, c)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  }

  benchmark::AddCustomContext("blas", solvers::blas_description());
  benchmark::AddCustomContext("threads", "1 BLAS thread, CHOLMOD OpenMP off, TBB max_allowed_parallelism 1");
  benchmark::AddCustomContext(
      "baseline",
      "SOFA v25.06 + SoftRobots, headless, one thread, same kind of machine: Diamond tutorial scene 67 steps/s "
      "(14.9 ms/step: 40% stiffness assembly, 34% sparse LDL^T factorization); Finger direct scene 1,022 steps/s; "
      "SoftRobots.Inverse Finger test 548 steps/s. x_SOFA = Tendril steps/s / that figure (finger.yaml vs 1,022, "
      "inverse-test.yaml vs 548, diamond.yaml vs 67), printed for BM_Step only (BM_RealTime's stale factor has no "
      "SOFA counterpart)");
  benchmark::AddCustomContext(
      "baseline provenance",
      "SOFA v25.06 with SoftRobots and SoftRobots.Inverse, headless (no GUI), one thread, on a 2-core AMD EPYC dev "
      "box of the kind this runs on, measured 2026-12-14 on the scenes named above with their own time steps and "
      "solvers (SOFA's EulerImplicit and sparse LDL^T; the tutorials' constraint solvers). Not recorded with the "
      "figures: the clock SOFA was timed with (wall or CPU) and the exact solver settings. Tendril's figures are "
      "the thread's CPU time; with one thread and no I/O the two clocks differ only by time spent waiting");
  benchmark::AddCustomContext("stage columns", "ms per step from State::times; other = wall - stages; "
                                               "evals_step = internal_forces calls per step");
  benchmark::AddCustomContext("targets", "Diamond >= 250 steps/s with refactorization every step, >= 1,000 in the "
                                         "real-time mode (BM_RealTime); Finger >= 5,000 steps/s; compliance / full "
                                         "solve <= 1 + k/4");
  benchmark::AddCustomContext("timing", "steps_per_s and ms_step from the thread's CPU time");
  if (!skipped.empty()) benchmark::AddCustomContext("skipped (missing)", skipped);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
