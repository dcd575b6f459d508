// task: dynamic, steps per second on one core, next to the quasi-static step of the same scene
// (mode steps, one linearization per step) measured in the same run, and against the recorded
// SOFA v25.06 + SoftRobots figures (SOFA's step is this dynamic step: EulerImplicitSolver under
// FreeMotionAnimationLoop; headless, one thread, same kind of machine).
//   finger:  scenes/finger/finger-dynamic.yaml (cable 10 mm at once, dt 0.01, Rayleigh 0.1 / 0.1)
//   diamond: scenes/diamond/diamond.yaml as SOFA's diamond.scn run (north cable 20 mm, the others
//            held at 0, dt 0.1, no Rayleigh damping)
//   pneunet: scenes/pneunet/pneunet-dynamic.yaml (100 kPa at once, dt 0.01, Rayleigh 0.1 / 0.1)
// Each benchmark iteration runs the scene's first kSteps steps from rest.
//   bench_dynamic --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "bench/bench_support.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "engine/tasks/dynamic_task.hpp"
#include "solvers/cholesky.hpp"

#ifndef TENDRIL_SOURCE_DIR
#define TENDRIL_SOURCE_DIR "."
#endif

using namespace tendril;
using Clock = tendril::bench::ThreadCpuClock;

namespace {

constexpr int kSteps = 200;

struct DynCase {
  std::string name;
  std::string file;         // relative to scenes/
  double sofa_steps_per_s;  // recorded SOFA figure for the matching scene (0: none)
};

const std::vector<DynCase>& cases() {
  static const std::vector<DynCase> c = {
      {"finger", "finger/finger-dynamic.yaml", 1022},  // SoftRobots Finger.py (bench_inverse_step)
      {"diamond", "diamond/diamond.yaml", 67},         // Diamond tutorial scene
      {"pneunet", "pneunet/pneunet-dynamic.yaml", 149},  // pneunet_p1p0.scn driver timing (a concurrent run)
  };
  return c;
}

std::string path(const DynCase& c) { return std::string(TENDRIL_SOURCE_DIR) + "/scenes/" + c.file; }

// The scene as a dynamic task of kSteps steps (scheme as given), or as the quasi-static steps mode.
SceneDef scene(const DynCase& c, bool dynamic, DynamicScheme scheme = DynamicScheme::SemiImplicit) {
  SceneDef s = load_scene(path(c));
  if (c.name == "diamond") {  // SOFA's diamond.scn: north pulled 20 mm, the others held at 0
    s.effectors.clear();
    for (ActuatorDef& a : s.actuators) {
      a.value_type = ValueType::Displacement;
      a.value = a.name == "north" ? 20 : 0;
      a.trajectory.clear();
    }
    s.dynamic.dt = 0.1;
    s.free_motion_keeps_actuation = true;
  }
  if (dynamic) {
    s.task = TaskKind::Dynamic;
    s.mode = StaticMode::Converged;
    s.dynamic.steps = kSteps;
    s.dynamic.scheme = scheme;
  } else {
    s.task = TaskKind::Forward;
    s.mode = StaticMode::Steps;
    s.steps_per_goal = kSteps;
  }
  return s;
}

std::map<std::string, double>& quasi_static_seconds() {
  static std::map<std::string, double> m;
  return m;
}

template <class Solve>
double timed(benchmark::State& bs, const Model& m, Solve solve, int64_t& steps) {
  double seconds = 0;
  for (auto _ : bs) {
    State st = m.make_state();
    const auto t0 = Clock::now();
    steps += solve(st);
    seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    benchmark::DoNotOptimize(st.u.data());
  }
  return seconds;
}

void BM_QuasiStaticStep(benchmark::State& bs, DynCase c) {
  const SceneDef sd = scene(c, false);
  const auto m = build_model(sd);
  int64_t steps = 0;
  const double seconds = timed(bs, *m, [&](State& st) { return solve_constrained(*m, st, sd.task_spec()).iterations; }, steps);
  bs.counters["steps_per_s"] = double(steps) / seconds;
  bs.counters["ms_step"] = 1e3 * seconds / double(steps);
  quasi_static_seconds()[c.name] = seconds / double(steps);
}

void BM_DynamicStep(benchmark::State& bs, DynCase c, DynamicScheme scheme) {
  const auto m = build_model(scene(c, true, scheme));
  int64_t steps = 0, linear_solves = 0;
  bool completed = true;
  const double seconds = timed(bs, *m, [&](State& st) {
    const DynamicResult r = solve_dynamic(*m, st);
    completed &= r.completed && !r.diverged;
    linear_solves += r.iterations;
    return int64_t(r.steps_taken);
  }, steps);
  if (!completed) bs.SkipWithError("a dynamic run did not complete");
  bs.counters["steps_per_s"] = double(steps) / seconds;
  bs.counters["ms_step"] = 1e3 * seconds / double(steps);
  bs.counters["solves_step"] = double(linear_solves) / double(steps);
  if (quasi_static_seconds().count(c.name))
    bs.counters["time_vs_quasi_static"] = seconds / double(steps) / quasi_static_seconds()[c.name];
  if (c.sofa_steps_per_s > 0) bs.counters["x_SOFA"] = double(steps) / seconds / c.sofa_steps_per_s;
}

// Three rows per scene, in this order: the quasi-static step first, so that the dynamic rows can
// report their time against it.
void register_scene(const DynCase& c) {
  auto row = [](benchmark::internal::Benchmark* b) { b->Unit(benchmark::kMillisecond)->MinTime(0.5)->UseRealTime(); };
  row(benchmark::RegisterBenchmark(("quasi_static_step/" + c.name).c_str(), BM_QuasiStaticStep, c));
  row(benchmark::RegisterBenchmark(("dynamic_step/" + c.name).c_str(), BM_DynamicStep, c, DynamicScheme::SemiImplicit));
  row(benchmark::RegisterBenchmark(("backward_euler_step/" + c.name).c_str(), BM_DynamicStep, c,
                                   DynamicScheme::BackwardEuler));
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (const DynCase& c : cases())
    if (std::filesystem::exists(path(c))) register_scene(c);
  solvers::set_blas_threads(1);
  solvers::set_cholmod_openmp(false);
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
  std::printf("Dynamic steps (%d from rest per iteration) on one thread, thread CPU time. time_vs_quasi_static: the "
              "dynamic step's time over the quasi-static steps-mode step of the same scene, same run. x_SOFA: "
              "Tendril steps/s over SOFA v25.06 + SoftRobots on the matching scene (Finger.py 1,022 steps/s, Diamond "
              "tutorial 67, PneuNet pneunet_p1p0 149 in a concurrent run), recorded on the same kind of machine.\n",
              kSteps);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
