// Numeric refactorization + one solve on Tendril's REAL tangents (assembled by stage
// internal_forces at a mildly deformed corotational state): the SoftRobots Finger, Trunk and
// Diamond and clamped boxes of ~3k, 30k and 300k free DOFs. CHOLMOD supernodal vs simplicial,
// AMD vs METIS, the engine's auto choice, against Eigen's SimplicialLDLT (the baseline, same
// upper-CSC values). Then PCG on the same tangents: Jacobi vs a stale Cholesky factor.
// Everything runs on one core: 1 BLAS thread, CHOLMOD's OpenMP off, TBB limited to 1 thread.
//   bench_factorization --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <Eigen/Sparse>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"
#include "solvers/cholesky.hpp"
#include "solvers/pcg.hpp"
#include "solvers/sparse.hpp"

using namespace tendril;
using Clock = bench::ThreadCpuClock;  // one thread: its CPU time (the machine is shared)

namespace {

constexpr double kMild = 0.02;   // random displacement, x edge length: rotations of ~1e-2 rad
constexpr double kStale = 5.0;   // the PCG system is assembled at 5x that displacement

const char* kind_name(solvers::FactorKind k) { return solvers::factor_kind_name(k); }
const char* ordering_label(solvers::Ordering o) {
  switch (o) {
    case solvers::Ordering::Amd: return "AMD";
    case solvers::Ordering::Metis: return "METIS";
    case solvers::Ordering::Natural: return "natural";
    default: return "auto";
  }
}

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// ||b - A x|| / ||b|| with A the symmetric upper-CSC tangent.
double relative_residual(const Model& m, const std::vector<double>& values, const std::vector<double>& b,
                         const std::vector<double>& x) {
  std::vector<double> ax(b.size());
  solvers::sym_csc_multiply({&m.pattern, values.data()}, x.data(), ax.data());
  double r = 0, n = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    r += (b[i] - ax[i]) * (b[i] - ax[i]);
    n += b[i] * b[i];
  }
  return std::sqrt(r / n);
}

// The auto rule's choice for a pattern, computed once per mesh.
solvers::FactorKind auto_kind(const std::string& mesh) {
  static std::map<std::string, solvers::FactorKind> cache;
  auto it = cache.find(mesh);
  if (it == cache.end())
    it = cache.emplace(mesh, solvers::choose_factor_kind(bench::cached_model(mesh, "supernodal", "metis")->pattern)).first;
  return it->second;
}

void common_counters(benchmark::State& bs, const Model& m, const std::string& mesh) {
  bs.counters["dofs"] = m.n_free;
  bs.counters["tets"] = m.n_tets;
  bs.counters["nnzA"] = double(m.pattern.nnz());  // upper triangle, diagonal included
  bs.counters["auto_super"] = auto_kind(mesh) == solvers::FactorKind::Supernodal ? 1 : 0;
}

void timing_counters(benchmark::State& bs, double factor_s, double solve_s, double flops, double nnz_l) {
  const double it = double(bs.iterations());
  bs.counters["factor_ms"] = 1e3 * factor_s / it;
  bs.counters["solve_ms"] = 1e3 * solve_s / it;
  bs.counters["nnzL"] = nnz_l;
  bs.counters["GFLOP"] = flops * 1e-9;
  bs.counters["GFLOP/s"] = flops * 1e-9 * it / factor_s;  // of the factorization alone
}

// solvers::CholeskyFactor (CHOLMOD's kinds or Tendril's native one), the way stage factorize +
// free_motion call it.
void bench_cholmod(benchmark::State& bs, std::string mesh, std::string factor, std::string ordering) {
  const auto model = bench::cached_model(mesh, factor, ordering);
  const Model& m = *model;
  State st = m.make_state();
  bench::deform_and_assemble(m, st, kMild, 1);
  const std::vector<double> b = bench::gravity_rhs(m);
  std::vector<double> x(m.n_free);
  const solvers::SymCsc a{&m.pattern, st.values.data()};
  // Untimed warm-up: the first factorize first-touches L (3 GB at 300k DOFs: seconds of page
  // faults) and CHOLMOD's solve workspaces; a State refactorizes the same factor every step.
  if (!st.factor->factorize(a)) {
    bs.SkipWithError("tangent not positive definite");
    return;
  }
  st.factor->solve(b.data(), x.data(), 1);
  double factor_s = 0, solve_s = 0;
  for (auto _ : bs) {
    const auto t0 = Clock::now();
    if (!st.factor->factorize(a)) {
      bs.SkipWithError("tangent not positive definite");
      break;
    }
    const auto t1 = Clock::now();
    st.factor->solve(b.data(), x.data(), 1);
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(x.data());
    factor_s += seconds(t0, t1);
    solve_s += seconds(t1, t2);
  }
  const double res = relative_residual(m, st.values, b, x);
  if (!(res < 1e-8)) bs.SkipWithError(("solve inaccurate: relative residual " + std::to_string(res)).c_str());
  const solvers::FactorStats stats = solvers::factor_stats(*m.symbolic);
  common_counters(bs, m, mesh);
  timing_counters(bs, factor_s, solve_s, stats.flops, stats.nnz_factor);
  bs.counters["rel_res"] = res;
  bs.SetLabel(mesh + ": " + (stats.kind == solvers::FactorKind::Native ? "Tendril " : "CHOLMOD ") + (factor == "auto" ? "auto -> " : "") + kind_name(stats.kind) + " " +
              (ordering == "auto" ? "auto -> " : "") + ordering_label(stats.ordering) + ", auto rule picks " +
              kind_name(auto_kind(mesh)));
}

// Baseline: Eigen SimplicialLDLT (its AMD ordering) on the same upper-CSC tangent.
void bench_eigen(benchmark::State& bs, std::string mesh) {
  const auto model = bench::cached_model(mesh, "supernodal", "metis");  // any: the pattern is the same
  const Model& m = *model;
  State st = m.make_state();
  bench::deform_and_assemble(m, st, kMild, 1);
  const std::vector<double> bv = bench::gravity_rhs(m);
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int32_t>> upper(
      m.n_free, m.n_free, static_cast<Eigen::Index>(m.pattern.nnz()), m.pattern.colptr.data(),
      m.pattern.rowind.data(), st.values.data());
  const Eigen::SparseMatrix<double> k = upper;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper> ldlt;
  ldlt.analyzePattern(k);
  const Eigen::Map<const Eigen::VectorXd> b(bv.data(), m.n_free);
  Eigen::VectorXd x(m.n_free);
  ldlt.factorize(k);  // untimed warm-up, as for CHOLMOD
  x = ldlt.solve(b);
  double factor_s = 0, solve_s = 0;
  for (auto _ : bs) {
    const auto t0 = Clock::now();
    ldlt.factorize(k);
    if (ldlt.info() != Eigen::Success) {
      bs.SkipWithError("Eigen LDLT failed");
      break;
    }
    const auto t1 = Clock::now();
    x = ldlt.solve(b);
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(x.data());
    factor_s += seconds(t0, t1);
    solve_s += seconds(t1, t2);
  }
  const std::vector<double> xv(x.data(), x.data() + m.n_free);
  const double res = relative_residual(m, st.values, bv, xv);
  if (!(res < 1e-8)) bs.SkipWithError(("solve inaccurate: relative residual " + std::to_string(res)).c_str());
  const auto& l = ldlt.matrixL().nestedExpression();  // strictly lower, unit diagonal implied
  double nnz_l = 0, flops = 0;
  for (Eigen::Index j = 0; j < l.outerSize(); ++j) {
    const double c = 1.0 + static_cast<double>(l.outerIndexPtr()[j + 1] - l.outerIndexPtr()[j]);
    nnz_l += c;
    flops += c * c;
  }
  common_counters(bs, m, mesh);
  timing_counters(bs, factor_s, solve_s, flops, nnz_l);
  bs.counters["rel_res"] = res;
  bs.SetLabel(mesh + ": Eigen SimplicialLDLT (AMD) baseline, auto rule picks " + kind_name(auto_kind(mesh)));
}

// PCG to 1e-8 on the tangent at 5x the displacement, preconditioned by Jacobi (that tangent's
// diagonal) or by the stale Cholesky factor of the tangent at the mild displacement.
void bench_pcg(benchmark::State& bs, std::string mesh, bool stale) {
  const auto model = bench::cached_model(mesh, "auto", "auto");
  const Model& m = *model;
  State old_state = m.make_state(), st = m.make_state();
  bench::deform_and_assemble(m, old_state, kMild, 1);
  if (stale && !old_state.factor->factorize({&m.pattern, old_state.values.data()})) {
    bs.SkipWithError("old tangent not positive definite");
    return;
  }
  bench::deform_and_assemble(m, st, kStale * kMild, 2);
  solvers::SymCscOperator op(m.pattern);
  op.set_values(st.values.data());
  solvers::JacobiPreconditioner jacobi;
  std::vector<double> diag(m.n_free);
  for (int32_t i = 0; i < m.n_free; ++i) diag[i] = st.values[m.diag_slot[i]];
  jacobi.set_diagonal(diag.data(), m.n_free);
  solvers::CholeskyPreconditioner chol(old_state.factor.get());
  const solvers::Preconditioner& pre = stale ? static_cast<const solvers::Preconditioner&>(chol) : jacobi;

  const std::vector<double> b = bench::gravity_rhs(m);
  std::vector<double> x(m.n_free);
  solvers::PcgWorkspace work;
  const solvers::PcgOptions options{1e-8, 100000};
  solvers::PcgResult r;
  double total_s = 0;
  for (auto _ : bs) {
    const auto t0 = Clock::now();
    std::fill(x.begin(), x.end(), 0.0);
    r = solvers::pcg_solve(op, pre, b.data(), x.data(), options, work);
    benchmark::DoNotOptimize(x.data());
    total_s += seconds(t0, Clock::now());
  }
  if (!r.converged) bs.SkipWithError("PCG did not converge");
  const double res = relative_residual(m, st.values, b, x);
  common_counters(bs, m, mesh);
  bs.counters["pcg_iters"] = r.iterations;
  bs.counters["rel_res"] = res;
  bs.counters["ms_per_iter"] = 1e3 * total_s / double(bs.iterations()) / std::max(r.iterations, 1);
  const solvers::FactorStats stats = solvers::factor_stats(*m.symbolic);
  bs.SetLabel(mesh + ": PCG to 1e-8, " +
              (stale ? std::string("stale CHOLMOD ") + kind_name(stats.kind) + " " + ordering_label(stats.ordering) +
                           " factor (tangent at 1/5 the displacement)"
                     : std::string("Jacobi")));
}

void add(benchmark::internal::Benchmark* b, const std::string& mesh) {
  b->UseRealTime()->Unit(benchmark::kMillisecond);
  if (mesh == "box46x46x46")
    b->Iterations(1);
  else if (mesh == "box21x21x21")
    b->Iterations(3);
  else
    b->MinTime(0.5);
}

}  // namespace

int main(int argc, char** argv) {
  solvers::set_blas_threads(1);
  solvers::set_cholmod_openmp(false);
  tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);

  // Boxes: 10x9x9 cells = 3,000 free DOFs, 21^3 = 30,492, 46^3 = 304,842 (x = 0 face clamped).
  const std::vector<std::string> meshes = {"finger", "finger-fine", "trunk", "diamond", "box10x9x9", "box21x21x21", "box46x46x46"};
  for (const std::string& mesh : meshes) {
    const bool huge = mesh == "box46x46x46", large = mesh == "box21x21x21";
    for (const char* factor : {"native", "supernodal", "simplicial"})
      for (const char* ordering : {"amd", "metis"}) {
        // 300k: supernodal METIS only (the others take minutes). 30k: simplicial AMD skipped,
        // one factorization takes 28 s there (fl 3.2e10, 1.1 GFLOP/s); simplicial METIS takes
        // 14 s (fl 1.5e10) and runs once. Eigen's LDLT (AMD) is skipped at 30k for the same reason.
        const bool simplicial = std::string(factor) == "simplicial", metis = std::string(ordering) == "metis";
        if (huge && (simplicial || !metis)) continue;
        if (huge && std::string(factor) == "native") continue;  // CHOLMOD's BLAS kernels win at that size
        if (large && simplicial && !metis) continue;
        auto* b = benchmark::RegisterBenchmark(("factor/" + mesh + "/cholmod_" + factor + "_" + ordering).c_str(),
                                               bench_cholmod, mesh, std::string(factor), std::string(ordering));
        add(b, mesh);
        if (large && simplicial) b->Iterations(1);
      }
    if (!huge)
      add(benchmark::RegisterBenchmark(("factor/" + mesh + "/cholmod_auto").c_str(), bench_cholmod, mesh,
                                       std::string("auto"), std::string("auto")),
          mesh);
    if (!huge && !large)
      add(benchmark::RegisterBenchmark(("factor/" + mesh + "/eigen_simplicial_ldlt").c_str(), bench_eigen, mesh), mesh);
  }
  // The native/CHOLMOD crossover (the rule's kNativeMaxFlops): clamped cubes and robot-like beams
  // whose factorizations span 1e8 to 1e10 flops (sum of squared column counts, METIS), native vs
  // CHOLMOD supernodal, both METIS.  bench_factorization --benchmark_filter=crossover
  for (const char* mesh : {"box10x9x9", "box12x12x12", "box14x14x14", "box16x16x16", "box18x18x18", "box40x8x8",
                           "box60x10x10", "box80x12x12", "box21x21x21"})
    for (const char* factor : {"native", "supernodal"}) {
      auto* b = benchmark::RegisterBenchmark((std::string("crossover/") + mesh + "/" + factor).c_str(), bench_cholmod,
                                             std::string(mesh), std::string(factor), std::string("metis"));
      b->UseRealTime()->Unit(benchmark::kMillisecond);
      if (std::string(mesh) == "box21x21x21")
        b->Iterations(3);
      else
        b->MinTime(0.3);
    }
  for (const std::string& mesh : {"finger", "diamond", "box21x21x21"})
    for (bool stale : {false, true})
      benchmark::RegisterBenchmark(("pcg/" + mesh + (stale ? "/stale_cholesky" : "/jacobi")).c_str(), bench_pcg, mesh, stale)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);

  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("blas", solvers::blas_description());
  benchmark::AddCustomContext("threads", "1 BLAS thread, CHOLMOD OpenMP off, TBB max_allowed_parallelism 1");
  benchmark::AddCustomContext("baseline", "Eigen SimplicialLDLT (AMD), same tangent values");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
