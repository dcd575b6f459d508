// Contact (docs/contact.md). The baseline in the same run is the same equilibrium without the
// obstacle: scenes/finger-obstacle at one cable pull of 12 mm (the tip presses on the block),
// solved from rest to convergence, on the SoftRobots mesh and on the fine one. Also the contact
// queries: signed distances per second for each shape and for triangle meshes (Embree), a mesh
// obstacle's build, and the row assignment (every surface node against every obstacle) per call.
// Self-contact (contact.self): two cantilevers, one pushed onto the other, against the same two
// without self-contact (the push then takes the upper one through the lower), and the deformed
// surface's BVH build and node queries on the fine Finger.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "engine/constraints/contact.hpp"
#include "engine/constraints/mesh_obstacle.hpp"
#include "engine/constraints/self_contact.hpp"
#include "engine/mesh_gen/primitive_surfaces.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "kernels/signed_distance.hpp"

namespace {

using namespace tendril;

// An ASCII STL of the surface (every digit), in the system's temporary folder; returns its path.
std::string write_stl(const TriSurface& t, const std::string& name) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "solid bench\n");
  for (std::size_t i = 0; i < t.n_triangles(); ++i) {
    std::fprintf(f, "facet normal 0 0 0\nouter loop\n");
    for (int c = 0; c < 3; ++c) {
      const double* v = &t.vertices[3 * std::size_t(t.triangles[3 * i + std::size_t(c)])];
      std::fprintf(f, "vertex %.17g %.17g %.17g\n", v[0], v[1], v[2]);
    }
    std::fprintf(f, "endloop\nendfacet\n");
  }
  std::fprintf(f, "endsolid bench\n");
  std::fclose(f);
  return path;
}

// The scene at a 12 mm pull, with or without its block (frictionless, or with friction mu 0.5 on the
// default polygon of 8 sides), on the coarse or the fine mesh; with `stl`, the block is a mesh
// obstacle read from its 12 triangles (the same box).
SceneDef scene(bool block, bool fine, bool friction = false, bool stl = false) {
  SceneDef s = load_scene(std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger-obstacle/finger-obstacle.yaml");
  if (!block) s.obstacles.clear();
  if (friction) s.obstacles[0].friction = 0.5;
  if (stl) {
    ObstacleDef& o = s.obstacles[0];
    o.file = write_stl(box_surface({-15, -5, -20}, {15, 5, 20}), "tendril-bench-block.stl");
    o.file_where = "bench";
    o.type = "mesh";  // translation: the box's centre, which `point` already holds
  }
  if (fine) s.mesh_path = std::string(TENDRIL_SOURCE_DIR) + "/scenes/finger/finger-fine.msh";
  s.actuators[0].trajectory.clear();
  s.actuators[0].value = 12;
  return s;
}

void BM_FingerEquilibrium(benchmark::State& state) {
  const bool block = state.range(0) != 0, fine = state.range(1) != 0, friction = state.range(2) != 0;
  const bool stl = state.range(3) != 0;
  const auto m = build_model(scene(block, fine, friction, stl));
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
                 (stl ? " (STL, Embree)" : "") + (fine ? ", fine mesh" : ", SoftRobots mesh"));
}
BENCHMARK(BM_FingerEquilibrium)
    ->Args({0, 0, 0, 0})
    ->Args({1, 0, 0, 0})
    ->Args({1, 0, 0, 1})
    ->Args({1, 0, 1, 0})
    ->Args({0, 1, 0, 0})
    ->Args({1, 1, 0, 0})
    ->Args({1, 1, 0, 1})
    ->Args({1, 1, 1, 0})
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

// Mesh obstacles: the unit sphere as an octahedron subdivided `levels` times (8 * 4^levels
// triangles), queried at the same 4,096 points as BM_SignedDistance (its "sphere" row is the
// analytic baseline): Embree's closest-point query plus the pseudonormal sign. Mode 0: cold; 1:
// warm, each point's hint the nearest triangle of a point 0.01 away (as a node between Newton
// iterations); 2: warm and with the reach 0.04 of the contact assignment (2% of the size).
void BM_MeshSignedDistance(benchmark::State& state) {
  const TriSurface t = sphere_surface({0, 0, 0}, 1, int(state.range(0)));
  const MeshObstacle mesh(t.vertices, t.triangles);
  const int mode = int(state.range(1));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-3, 3), e(-0.01, 0.01);
  std::vector<double> p(3 * 4096);
  for (double& x : p) x = u(rng);
  std::vector<int32_t> hint(4096, -1);
  for (std::size_t i = 0; mode > 0 && i < p.size(); i += 3) {
    const double q[3] = {p[i] + e(rng), p[i + 1] + e(rng), p[i + 2] + e(rng)};
    double g[3];
    mesh.signed_distance(q, g, &hint[i / 3]);
  }
  const double reach = mode == 2 ? 0.04 : INFINITY;
  double sum = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < p.size(); i += 3) {
      double g[3];
      int32_t h = hint[i / 3];
      sum += std::min(1.0, mesh.signed_distance(&p[i], g, mode > 0 ? &h : nullptr, reach));
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * 4096);
  state.counters["triangles"] = double(t.n_triangles());
  static const char* names[] = {"cold", "warm", "warm, reach 0.04"};
  state.SetLabel(names[mode]);
}
BENCHMARK(BM_MeshSignedDistance)->ArgsProduct({{1, 4, 7}, {0, 1, 2}});

// Building a mesh obstacle (pseudonormals and Embree's BVH) of 8 * 4^levels triangles.
void BM_MeshObstacleBuild(benchmark::State& state) {
  const TriSurface t = sphere_surface({0, 0, 0}, 1, int(state.range(0)));
  for (auto _ : state) {
    const MeshObstacle mesh(t.vertices, t.triangles);
    benchmark::DoNotOptimize(&mesh);
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(t.n_triangles()));
  state.counters["triangles"] = double(t.n_triangles());
}
BENCHMARK(BM_MeshObstacleBuild)->Arg(4)->Arg(7)->Unit(benchmark::kMillisecond);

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

// The two cantilevers of tests/engine/test_self_contact.cpp (the upper pushed by 0.25 N onto the
// lower across 0.5 mm), with and without contact.self.
std::string cantilevers(bool self) {
  const std::string beam = std::string(TENDRIL_SOURCE_DIR) + "/scenes/beam/beam.msh";
  const std::string text =
      "units: SI\nbodies:\n  - {name: upper, mesh: " + beam + "}\n  - {name: lower, mesh: " + beam +
      ", transform: {translation: [0.01, 0.00125, -0.0105]}}\n"
      "material: {youngModulus: 5.0e7, poissonRatio: 0.3, massDensity: 1100}\ngravity: [0, 0, 0]\nfixed:\n"
      "  - box: [-0.001, -0.03, -0.001, 0.0001, 0.03, 0.03]\n  - box: [0.0099, -0.03, -0.03, 0.0101, 0.03, -0.0004]\n"
      "loads:\n  - {box: [0.0999, -0.001, 0.0099, 0.1001, 0.011, 0.0101], force: [0, 0, -0.25]}\n" +
      std::string(self ? "contact: {self: true, distance: 0.0002}\n" : "") +
      "task: static\nsolver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}\n";
  const std::string path = (std::filesystem::temp_directory_path() / (self ? "tendril-bench-self.yaml" : "tendril-bench-noself.yaml")).string();
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fputs(text.c_str(), f);
  std::fclose(f);
  return path;
}

void BM_CantileversEquilibrium(benchmark::State& state) {
  const bool self = state.range(0) != 0;
  const SceneDef s = load_scene(cantilevers(self));
  const auto m = build_model(s);
  State st = m->make_state();
  int iterations = 0;
  double force = 0;
  for (auto _ : state) {
    st.reset();
    const ConstrainedResult r = solve_constrained(*m, st, s.task_spec());
    iterations = r.iterations;
    if (!r.samples.empty() && !r.samples.back().contact_force.empty()) force = std::abs(r.samples.back().contact_force[0][2]);
    benchmark::DoNotOptimize(r.residual);
  }
  state.counters["newton_iterations"] = iterations;
  state.counters["contact_force_N"] = force;
  state.counters["nodes"] = m->n_nodes;
  state.SetLabel(self ? "two cantilevers, contact.self" : "baseline: the same, no contact (they pass through)");
}
BENCHMARK(BM_CantileversEquilibrium)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// contact.self on the fine Finger (685 nodes): the deformed surface's BVH build (two displacements
// in turn, so that every call rebuilds), and one query per surface node.
SceneDef fine_finger_self() {
  SceneDef s = scene(false, true);
  s.contact.self = true;
  return s;
}

void BM_SelfFrameBuild(benchmark::State& state) {
  const auto m = build_model(fine_finger_self());
  const SelfSurface& surf = *m->constraints.contact.obstacles.back().self;
  std::vector<double> b(m->rest.size(), 1e-6);
  SelfFrames cache;
  int k = 0;
  for (auto _ : state) {
    // four different displacements in turn: the cache (three frames) misses every time
    b[0] = 1e-6 * (k++ % 4 + 1);
    benchmark::DoNotOptimize(&surf.frame(cache, b.data()));
  }
  state.counters["triangles"] = double(surf.triangles().size() / 3);
}
BENCHMARK(BM_SelfFrameBuild)->Unit(benchmark::kMicrosecond);

void BM_SelfQueries(benchmark::State& state) {
  const auto m = build_model(fine_finger_self());
  const SelfSurface& surf = *m->constraints.contact.obstacles.back().self;
  std::vector<double> u(m->rest.size(), 0.0);
  SelfFrames cache;
  const SelfFrame& f = surf.frame(cache, u.data());
  const auto& nodes = m->constraints.contact.candidates;
  const double reach = m->constraints.contact.distance;
  for (auto _ : state)
    for (int32_t n : nodes) benchmark::DoNotOptimize(surf.query(f, n, reach).gap);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(nodes.size()));
  state.counters["surface_nodes"] = double(nodes.size());
}
BENCHMARK(BM_SelfQueries);

}  // namespace

BENCHMARK_MAIN();
