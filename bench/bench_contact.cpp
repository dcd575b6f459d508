// Contact (docs/contact.md). The baseline in the same run is the same equilibrium without the
// obstacle: scenes/finger-obstacle at one cable pull of 12 mm (the tip presses on the block),
// solved from rest to convergence, on the SoftRobots mesh and on the fine one. Also the contact
// queries: signed distances per second for each shape, and the row assignment (every surface
// node against every obstacle) per call.
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "engine/constraints/contact.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "kernels/signed_distance.hpp"

namespace {

using namespace tendril;

// The scene at a 12 mm pull, with or without its block (frictionless, or with friction mu 0.5 on the
// default polygon of 8 sides), on the coarse or the fine mesh.
SceneDef scene(bool block, bool fine, bool friction = false) {
  SceneDef s = load_scene(std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger-obstacle/finger-obstacle.yaml");
  if (!block) s.obstacles.clear();
  if (friction) s.obstacles[0].friction = 0.5;
  if (fine) s.mesh_path = std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger/finger-fine.msh";
  s.actuators[0].trajectory.clear();
  s.actuators[0].value = 12;
  return s;
}

void BM_FingerEquilibrium(benchmark::State& state) {
  const bool block = state.range(0) != 0, fine = state.range(1) != 0, friction = state.range(2) != 0;
  const auto m = build_model(scene(block, fine, friction));
  State st = m->make_state();
  int iterations = 0;
  double force = 0;
  for (auto _ : state) {
    st.reset();
    const ConstrainedResult r = solve_constrained(*m, st, TaskSpec{TaskKind::Forward, StaticMode::Converged});
    iterations = r.iterations;
    if (!r.samples.empty() && !r.samples.back().contact_force.empty()) force = -r.samples.back().contact_force[0][1];
    benchmark::DoNotOptimize(r.residual);
  }
  state.counters["newton_iterations"] = iterations;
  state.counters["block_force_mN"] = force;
  state.counters["nodes"] = m->n_nodes;
  state.SetLabel(std::string(block ? (friction ? "with the block, mu 0.5" : "with the block") : "baseline: no obstacle") +
                 (fine ? ", fine mesh" : ", SoftRobots mesh"));
}
BENCHMARK(BM_FingerEquilibrium)
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({0, 1, 0})
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_SignedDistance(benchmark::State& state) {
  kernels::ObstacleGeometry o;
  o.shape = kernels::ObstacleShape(state.range(0));
  o.radius = 1;
  o.half[0] = o.half[1] = o.half[2] = 1;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-3, 3);
  std::vector<double> p(3 * 4096);
  for (double& x : p) x = u(rng);
  double sum = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < p.size(); i += 3) {
      double g[3];
      sum += kernels::signed_distance(o, &p[i], g);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * 4096);
  static const char* names[] = {"plane", "sphere", "box", "cylinder"};
  state.SetLabel(names[state.range(0)]);
}
BENCHMARK(BM_SignedDistance)->DenseRange(0, 3);

// One row assignment: every surface node of the fine Finger against the block, at the state
// where the tip presses on it.
void BM_AssignRows(benchmark::State& state) {
  const auto m = build_model(scene(true, true));
  State st = m->make_state();
  solve_constrained(*m, st, TaskSpec{TaskKind::Forward, StaticMode::Converged});
  for (auto _ : state) {
    contact::assign(*m, st, st.u.data(), st.u.data());
    benchmark::DoNotOptimize(st.contact.n_assigned);
  }
  const std::size_t pairs = m->constraints.contact.candidates.size() * m->constraints.contact.obstacles.size();
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(pairs));
  state.counters["pairs"] = double(pairs);
}
BENCHMARK(BM_AssignRows);

}  // namespace

BENCHMARK_MAIN();
