// A box of about one million tetrahedra under gravity, linear formulation, solved by
// matrix-free PCG with the Jacobi preconditioner: time and memory per tetrahedron.
//   bench_million_pcg [--cells N]   (N = 55 gives 998,250 tetrahedra)
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/static_task.hpp"
#include "solvers/cholesky.hpp"

using namespace tendril;

namespace {

int g_cells = 55;

// Resident and peak resident memory of this process, in bytes (Linux /proc).
std::pair<double, double> memory_bytes() {
  std::ifstream in("/proc/self/status");
  double rss = 0, hwm = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::stod(line.substr(6)) * 1024;
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::stod(line.substr(6)) * 1024;
  }
  return {rss, hwm};
}

void BM_MillionTetPcgJacobi(benchmark::State& bs) {
  const double before = memory_bytes().first;
  SceneDef s;
  s.path = "million";
  s.material.young = 1e5;
  s.material.poisson = 0.45;
  s.material.mass_density = 1000;
  s.gravity = {0, 0, -9.81};
  s.formulation = Formulation::Linear;
  s.solver.linear = LinearSolverKind::Pcg;
  s.solver.preconditioner = PcgPreconditionerKind::Jacobi;
  s.solver.tolerance = 1e-8;
  FixedDef clamp;
  clamp.select.kind = Selector::Kind::Box;
  clamp.select.box = {-1, -1, -1, 1e-9, 2, 2};
  s.fixed.push_back(clamp);
  const auto t0 = std::chrono::steady_clock::now();
  auto model = build_model(s, box_mesh({1, 1, 1}, {g_cells, g_cells, g_cells}));
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  State st = model->make_state();
  StaticResult r;
  for (auto _ : bs) {
    std::fill(st.u.begin(), st.u.end(), 0.0);
    st.times = {};
    r = solve_static(*model, st, s.mode);
  }
  const auto [rss, hwm] = memory_bytes();
  bs.counters["tets"] = model->n_tets;
  bs.counters["free_dofs"] = model->n_free;
  bs.counters["model_build_s"] = build_s;
  bs.counters["pcg_iterations"] = double(st.times.linear_iterations);
  bs.counters["newton_iterations"] = r.iterations;
  bs.counters["residual"] = r.residual;
  bs.counters["us_per_tet_per_pcg_iter"] = 1e6 * st.times.free_motion / (double(st.times.linear_iterations) * model->n_tets);
  bs.counters["bytes_per_tet"] = (hwm - before) / model->n_tets;
  bs.counters["peak_GiB"] = hwm / (1024.0 * 1024 * 1024);
  bs.SetLabel(r.converged ? "converged" : "NOT converged: " + r.status);
}

}  // namespace

BENCHMARK(BM_MillionTetPcgJacobi)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

int main(int argc, char** argv) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--cells") == 0) g_cells = std::atoi(argv[i + 1]);
  solvers::set_blas_threads(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
