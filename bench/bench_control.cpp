// Control periods per second: one period of the closed-loop controller (engine/control/
// controller.hpp: the estimator's forward kinematics, J_sa, the PI law, the allocation QP) on the
// Finger and the Diamond control scenarios, against the plain inverse solve on the same model
// (the baseline: one converged inverse task toward a target, warm-started, as `tendril run` and
// the API's solve_inverse do it), measured in the same run. Thread CPU time, one thread.
//   bench_control --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <string>

#include "bench/bench_support.hpp"
#include "engine/control/control_loop.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "solvers/cholesky.hpp"

using namespace tendril;

namespace {

std::string scene_path(const std::string& robot) {
  return std::string(TENDRIL_SOURCE_DIR) + "/scenes/" + robot + "/control.yaml";
}

// One controller period: the measured lengths alternate between two values 0.05 mm apart around
// the first target's desired lengths, so each period's forward kinematics has work to do.
void BM_ControlPeriod(benchmark::State& bs, std::string robot) {
  const SceneDef s = load_scene(scene_path(robot));
  const ControlModels cm = control_models(s);
  SensorSpaceController c(cm.model, cm.estimator, cm.settings);
  c.set_reference(c.reference(s.control.targets[0]));
  std::vector<double> lo = c.current().desired, hi = lo;
  for (double& v : hi) v += 0.05;
  c.step(lo);
  int k = 0;
  for (auto _ : bs) {
    const auto step = c.step(++k % 2 ? hi : lo);
    benchmark::DoNotOptimize(step.command.data());
  }
  bs.counters["periods/s"] = benchmark::Counter(double(bs.iterations()), benchmark::Counter::kIsRate);
  bs.SetLabel(robot + ": estimator FK + J_sa + PI + allocation QP");
}

// The baseline: the converged inverse task toward two nearby targets in turn (0.5 mm apart).
void BM_InverseSolve(benchmark::State& bs, std::string robot) {
  const SceneDef s = load_scene(scene_path(robot));
  const ControlModels cm = control_models(s);
  State st = cm.model->make_state();
  st.goal_override.assign(s.effectors.size(), {NAN, NAN, NAN});
  std::array<double, 3> a = s.control.targets[0], b = a;
  b[0] += 0.5;
  TaskSpec spec{TaskKind::Inverse, StaticMode::Converged};
  spec.single_goal = true;
  st.goal_override[0] = a;
  solve_constrained(*cm.model, st, spec);
  int k = 0;
  for (auto _ : bs) {
    st.goal_override[0] = ++k % 2 ? b : a;
    const ConstrainedResult r = solve_constrained(*cm.model, st, spec);
    benchmark::DoNotOptimize(r.samples.data());
  }
  bs.counters["solves/s"] = benchmark::Counter(double(bs.iterations()), benchmark::Counter::kIsRate);
  bs.SetLabel(robot + ": converged inverse solve (baseline)");
}

}  // namespace

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  for (const char* robot : {"finger", "diamond"}) {
    benchmark::RegisterBenchmark((std::string("control_period/") + robot).c_str(), BM_ControlPeriod, std::string(robot))
        ->Unit(benchmark::kMicrosecond)
        ->MeasureProcessCPUTime();
    benchmark::RegisterBenchmark((std::string("inverse_solve/") + robot).c_str(), BM_InverseSolve, std::string(robot))
        ->Unit(benchmark::kMicrosecond)
        ->MeasureProcessCPUTime();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("baseline", "the converged inverse solve on the same model, same run");
  benchmark::AddCustomContext("clock", "process CPU time, one thread (TBB and BLAS limited to 1)");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
