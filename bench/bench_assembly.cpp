// Corotational force + tangent assembly, tetrahedra per second, against two baselines measured in
// the same run: the fair one, a fixed-pattern assembly as SOFA's does it (the same element math,
// slots precomputed once, symmetric upper storage, one thread), and a naive Eigen triplet-list
// assembly. The headline ratio is Tendril over the fixed-pattern baseline, both on one thread
// (BM_TendrilAssembly/20/1 against BM_FixedPatternBaseline/20, wall clock: one thread each).
//   bench_assembly --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <Eigen/Sparse>
#include <map>
#include <random>

#include "bench_support.hpp"
#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"
#include "kernels/assemble.hpp"
#include "kernels/tet_element.hpp"
#include "solvers/cholesky.hpp"

using namespace tendril;

namespace {

// A clamped box of about n_cells^3 * 6 tetrahedra, deformed randomly so rotations are non-trivial.
struct Fixture {
  std::shared_ptr<const Model> model;
  State state;
};

Fixture& fixture(int cells) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& f = cache[cells];
  if (!f) {
    SceneDef s;
    s.path = "bench";
    s.material.young = 1e5;
    s.material.poisson = 0.45;
    s.solver.linear = LinearSolverKind::Pcg;  // no symbolic factorization needed here
    s.solver.preconditioner = PcgPreconditionerKind::StaleCholesky;
    FixedDef clamp;
    clamp.select.kind = Selector::Kind::Box;
    clamp.select.box = {-1, -1, -1, 1e-9, 2, 2};
    s.fixed.push_back(clamp);
    f = std::make_unique<Fixture>();
    f->model = build_model(s, box_mesh({1, 1, 1}, {cells, cells, cells}));
    f->state = f->model->make_state();
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.2 / cells, 0.2 / cells);
    for (int32_t i = 0; i < f->model->n_free; ++i) f->state.u[f->model->free_dofs[i]] = u(rng);
  }
  return *f;
}

// The element math both the floor and the baseline run: forces fe and rotated gradients rg.
struct ElementOut {
  Eigen::Matrix<double, 3, 4> fe, rg;
};
inline ElementOut element_math(const kernels::ElementArrays& el, const double* u, int32_t e) {
  const int32_t* t = el.tets + 4 * e;
  Eigen::Matrix<double, 3, 4> ue;
  for (int i = 0; i < 4; ++i) ue.col(i) = Eigen::Map<const Eigen::Vector3d>(&u[3 * t[i]]);
  const Eigen::Matrix<double, 3, 4> g = kernels::tet_gradients(el.inv_dm + 9 * e);
  const Eigen::Matrix3d h = kernels::displacement_gradient(ue, g);
  const Eigen::Matrix3d r = kernels::polar_rotation(Eigen::Matrix3d::Identity() + h);
  const Eigen::Matrix3d eps = kernels::corotated_strain_from_h(r, h);
  const Eigen::Matrix3d sig = el.lambda[e] * eps.trace() * Eigen::Matrix3d::Identity() + 2 * el.mu[e] * eps;
  return {kernels::element_forces(r, sig, el.volume[e], g), r * g};
}

void report(benchmark::State& bs, const Model& m) {
  bs.SetItemsProcessed(bs.iterations() * m.n_tets);
  bs.counters["tets"] = m.n_tets;
  bs.counters["Mtets_per_s"] = benchmark::Counter(double(m.n_tets) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// Tendril: stage rotations + stage internal_forces (forces and tangent into the fixed pattern).
void BM_TendrilAssembly(benchmark::State& bs) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, bs.range(1));
  Fixture& f = fixture(int(bs.range(0)));
  for (auto _ : bs) {
    step::rotations(*f.model, f.state);
    step::internal_forces(*f.model, f.state, true, step::Balance::Static);
    benchmark::DoNotOptimize(f.state.values.data());
  }
  report(bs, *f.model);
  bs.counters["threads"] = double(bs.range(1));
}

// One thread's CPU time per call of a stage on the deformed box with SOFA's large rotations
// (the method of the robot scenes), manual timing: stage 0 rotations, 1 forces only (the
// modified-Newton evaluations), 2 forces and tangent.
void BM_StageLarge(benchmark::State& bs) {
  Fixture& f = fixture(int(bs.range(0)));
  const Model& m = *f.model;
  const kernels::ElementArrays el = m.elements();
  const kernels::SerialKernelsScope serial;
  kernels::compute_rotations(el, kernels::RotationMethod::Large, f.state.u.data(), f.state.rot.data());
  const int stage = int(bs.range(1));
  for (auto _ : bs) {
    const auto t0 = bench::ThreadCpuClock::now();
    if (stage == 0)
      kernels::compute_rotations(el, kernels::RotationMethod::Large, f.state.u.data(), f.state.rot.data());
    else
      kernels::assemble_forces_tangent(el, m.coloring, kernels::ScatterMap{m.scatter.data()}, f.state.u.data(),
                                       f.state.rot.data(), m.n_nodes, f.state.force.data(),
                                       stage == 2 ? f.state.values.data() : nullptr, int64_t(f.state.values.size()));
    bs.SetIterationTime(std::chrono::duration<double>(bench::ThreadCpuClock::now() - t0).count());
    benchmark::DoNotOptimize(f.state.force.data());
  }
  report(bs, m);
  bs.counters["ns_per_tet"] = benchmark::Counter(double(m.n_tets) * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                                             benchmark::Counter::kInvert);
  bs.SetLabel(stage == 0 ? "rotations (large)" : stage == 1 ? "forces only" : "forces + tangent");
}

// Element work alone (rotation, forces, 78 tangent entries), no scatter: the floor.
void BM_ElementWorkOnly(benchmark::State& bs) {
  Fixture& f = fixture(int(bs.range(0)));
  const Model& m = *f.model;
  const kernels::ElementArrays el = m.elements();
  double sink = 0;
  for (auto _ : bs) {
    for (int32_t e = 0; e < m.n_tets; ++e) {
      const ElementOut o = element_math(el, f.state.u.data(), e);
      double entries[kernels::kTetEntries];
      kernels::tangent_entries(o.rg, el.volume[e], el.lambda[e], el.mu[e], entries);
      sink += o.fe(0, 0) + entries[e % kernels::kTetEntries];
    }
    benchmark::DoNotOptimize(sink);
  }
  report(bs, m);
}

// The fair baseline: the same element math, the 78 upper-triangle entries of each element's
// 12 x 12 block added into the Model's fixed symmetric pattern through the precomputed slots
// (Model::scatter), forces into a dense vector; serial, as SOFA assembles.
void BM_FixedPatternBaseline(benchmark::State& bs) {
  Fixture& f = fixture(int(bs.range(0)));
  const Model& m = *f.model;
  const kernels::ElementArrays el = m.elements();
  std::vector<double> values(f.state.values.size()), force(3 * std::size_t(m.n_nodes));
  for (auto _ : bs) {
    std::fill(values.begin(), values.end(), 0.0);
    std::fill(force.begin(), force.end(), 0.0);
    for (int32_t e = 0; e < m.n_tets; ++e) {
      const int32_t* t = el.tets + 4 * e;
      const ElementOut o = element_math(el, f.state.u.data(), e);
      for (int i = 0; i < 4; ++i)
        for (int a = 0; a < 3; ++a) force[3 * std::size_t(t[i]) + a] += o.fe(a, i);
      double entries[kernels::kTetEntries];
      kernels::tangent_entries(o.rg, el.volume[e], el.lambda[e], el.mu[e], entries);
      const int32_t* slot = m.scatter.data() + std::size_t(kernels::kTetEntries) * e;
      for (int q = 0; q < kernels::kTetEntries; ++q)
        if (slot[q] >= 0) values[slot[q]] += entries[q];
    }
    benchmark::DoNotOptimize(values.data());
    benchmark::DoNotOptimize(force.data());
  }
  report(bs, m);
}

// Naive baseline: the same element math, 144 triplets per element, Eigen setFromTriplets each time.
void BM_EigenTripletBaseline(benchmark::State& bs) {
  Fixture& f = fixture(int(bs.range(0)));
  const Model& m = *f.model;
  const kernels::ElementArrays el = m.elements();
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::SparseMatrix<double> k(m.n_free, m.n_free);
  Eigen::VectorXd force(3 * m.n_nodes);
  for (auto _ : bs) {
    triplets.clear();
    force.setZero();
    for (int32_t e = 0; e < m.n_tets; ++e) {
      const int32_t* t = el.tets + 4 * e;
      const ElementOut o = element_math(el, f.state.u.data(), e);
      const Eigen::Matrix<double, 3, 4>& fe = o.fe;
      const Eigen::Matrix<double, 3, 4>& rg = o.rg;
      for (int i = 0; i < 4; ++i) {
        force.segment<3>(3 * t[i]) += fe.col(i);
        for (int j = 0; j < 4; ++j) {
          const Eigen::Matrix3d b = kernels::tangent_block(rg.col(i), rg.col(j), el.volume[e], el.lambda[e], el.mu[e]);
          for (int a = 0; a < 3; ++a)
            for (int c = 0; c < 3; ++c) {
              const int32_t row = m.free_index[3 * t[i] + a], col = m.free_index[3 * t[j] + c];
              if (row >= 0 && col >= 0) triplets.emplace_back(row, col, b(a, c));
            }
        }
      }
    }
    k.setFromTriplets(triplets.begin(), triplets.end());
    benchmark::DoNotOptimize(k.valuePtr());
  }
  report(bs, m);
}

}  // namespace

// 40^3 cells: 384,000 tetrahedra, 206,763 free DOFs.
BENCHMARK(BM_TendrilAssembly)->Args({40, 1})->Args({40, 2})->Args({20, 1})->Args({20, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StageLarge)->ArgsProduct({{7, 20}, {0, 1, 2}})->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ElementWorkOnly)->Args({40})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FixedPatternBaseline)->Args({40})->Args({20})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EigenTripletBaseline)->Args({40})->Args({20})->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("blas", solvers::blas_description());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
