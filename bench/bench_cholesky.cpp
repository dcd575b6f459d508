// Numeric Cholesky factorization + one solve on elasticity-like SPD matrices (3 DOFs per node
// of a structured grid, coupled within each hex): CHOLMOD supernodal vs simplicial, AMD vs
// METIS, against Eigen's SimplicialLDLT (the baseline). The cube and slender-beam sweeps
// calibrate choose_factor_kind. BLAS threads: TENDRIL_BLAS_THREADS (default 1, as in TBB
// workers); CHOLMOD's OpenMP: TENDRIL_CHOLMOD_OPENMP=1 enables it (default off).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>

#include "solvers/cholesky.hpp"
#include "tests/solvers/spd_matrices.hpp"

namespace {

using tendril::solvers::CholeskyFactor;
using tendril::solvers::FactorKind;
using tendril::solvers::Ordering;
using tendril::solvers::test::TestMatrix;

struct Grid {
  int nx, ny, nz;
  std::string name() const { return std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz); }
};

const TestMatrix& matrix(const Grid& g) {
  static std::map<std::string, std::unique_ptr<TestMatrix>> cache;
  auto& m = cache[g.name()];
  if (!m) m = std::make_unique<TestMatrix>(tendril::solvers::test::grid_spd(g.nx, g.ny, g.nz, 1));
  return *m;
}

void set_counters(benchmark::State& state, const TestMatrix& a, double nnz_l, double flops) {
  state.counters["dofs"] = a.pattern.n;
  state.counters["nnzL"] = nnz_l;
  state.counters["GFLOP"] = flops * 1e-9;
  state.counters["GFLOP/s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

void bench_cholmod(benchmark::State& state, Grid g, FactorKind kind, Ordering ordering) {
  const TestMatrix& a = matrix(g);
  const auto t0 = std::chrono::steady_clock::now();
  auto symbolic = tendril::solvers::analyze_cholesky(a.pattern, {kind, ordering});
  state.counters["analyze_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CholeskyFactor f(symbolic);
  std::vector<double> b(a.pattern.n, 1.0), x(a.pattern.n);
  for (auto _ : state) {
    if (!f.factorize(a.view())) state.SkipWithError("not positive definite");
    f.solve(b.data(), x.data());
    benchmark::DoNotOptimize(x.data());
  }
  const auto stats = tendril::solvers::factor_stats(*symbolic);
  set_counters(state, a, stats.nnz_factor, stats.flops);
}

void bench_eigen(benchmark::State& state, Grid g) {
  const TestMatrix& a = matrix(g);
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int32_t>> upper(
      a.pattern.n, a.pattern.n, static_cast<Eigen::Index>(a.pattern.nnz()), a.pattern.colptr.data(),
      a.pattern.rowind.data(), a.values.data());
  const Eigen::SparseMatrix<double> m = upper;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper> ldlt;
  ldlt.analyzePattern(m);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(a.pattern.n);
  Eigen::VectorXd x;
  for (auto _ : state) {
    ldlt.factorize(m);
    x = ldlt.solve(b);
    benchmark::DoNotOptimize(x.data());
  }
  const auto& l = ldlt.matrixL().nestedExpression();
  double nnz_l = 0, flops = 0;
  for (Eigen::Index j = 0; j < l.outerSize(); ++j) {
    const double c = 1.0 + static_cast<double>(l.outerIndexPtr()[j + 1] - l.outerIndexPtr()[j]);
    nnz_l += c;
    flops += c * c;
  }
  set_counters(state, a, nnz_l, flops);
}

const char* kind_name(FactorKind k) { return factor_kind_name(k); }
const char* ordering_label(Ordering o) { return o == Ordering::Metis ? "metis" : "amd"; }

void add_cholmod(Grid g, FactorKind kind, Ordering ordering, const std::string& group) {
  auto* b = benchmark::RegisterBenchmark(
      (group + "/cholmod_" + kind_name(kind) + "_" + ordering_label(ordering) + "/" + g.name()).c_str(),
      bench_cholmod, g, kind, ordering);
  b->UseRealTime()->Unit(benchmark::kMillisecond);
  if (3 * g.nx * g.ny * g.nz > 100000)
    b->Iterations(1);
  else
    b->MinTime(0.3);
}

}  // namespace

int main(int argc, char** argv) {
  const char* threads = std::getenv("TENDRIL_BLAS_THREADS");
  tendril::solvers::set_blas_threads(threads ? std::atoi(threads) : 1);
  const char* openmp = std::getenv("TENDRIL_CHOLMOD_OPENMP");
  tendril::solvers::set_cholmod_openmp(openmp && std::atoi(openmp) != 0);
  std::printf("BLAS: %s\nCHOLMOD OpenMP: %s\nBaseline: Eigen SimplicialLDLT (AMD ordering)\n",
              tendril::solvers::blas_description().c_str(), openmp && std::atoi(openmp) ? "on" : "off");

  for (Grid g : {Grid{10, 10, 10}, Grid{22, 22, 22}}) {
    for (FactorKind kind : {FactorKind::Supernodal, FactorKind::Simplicial})
      for (Ordering ordering : {Ordering::Amd, Ordering::Metis}) add_cholmod(g, kind, ordering, "sizes");
    benchmark::RegisterBenchmark(("sizes/eigen_simplicial_ldlt/" + g.name()).c_str(), bench_eigen, g)
        ->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
  }
  for (Ordering ordering : {Ordering::Amd, Ordering::Metis})
    add_cholmod(Grid{46, 46, 46}, FactorKind::Supernodal, ordering, "sizes");

  for (int k : {4, 6, 8, 12, 16})
    for (FactorKind kind : {FactorKind::Supernodal, FactorKind::Simplicial})
      add_cholmod(Grid{k, k, k}, kind, Ordering::Amd, "cube");
  for (int nx : {25, 100, 400})
    for (Grid g : {Grid{nx, 3, 3}, Grid{nx, 5, 5}})
      for (FactorKind kind : {FactorKind::Supernodal, FactorKind::Simplicial})
        add_cholmod(g, kind, Ordering::Amd, "beam");

  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
