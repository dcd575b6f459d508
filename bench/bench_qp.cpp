// The dense QP of the inverse model: time per solve, cold (random problems) and warm
// (the same problem again from the last working set, as in a trajectory).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "../tests/solvers/qp_problems.hpp"
#include "solvers/qp.hpp"

using namespace tendril::solvers;

namespace {

void BM_QpCold(benchmark::State& bs) {
  const int n = int(bs.range(0)), m = int(bs.range(1));
  std::mt19937 rng(17);
  std::vector<test::OwnedQp> probs;
  for (int t = 0; t < 200; ++t) probs.push_back(test::random_qp(rng, n, m, n - 1));
  QpSolver s;
  std::vector<double> x(n, 0.0);
  std::size_t k = 0;
  for (auto _ : bs) {
    s.solve(probs[k++ % probs.size()].view(), x.data(), false);
    benchmark::DoNotOptimize(x.data());
  }
  bs.SetLabel("random semi-definite QPs, cold start");
}

void BM_QpWarm(benchmark::State& bs) {
  const int n = int(bs.range(0)), m = int(bs.range(1));
  std::mt19937 rng(17);
  const test::OwnedQp p = test::random_qp(rng, n, m, n - 1);
  QpSolver s;
  std::vector<double> x(n, 0.0);
  s.solve(p.view(), x.data(), false);
  for (auto _ : bs) {
    s.solve(p.view(), x.data(), true);
    benchmark::DoNotOptimize(x.data());
  }
  bs.SetLabel("same problem, warm start from the last working set");
}

}  // namespace

BENCHMARK(BM_QpCold)->Args({4, 8})->Args({8, 16})->Args({20, 30});
BENCHMARK(BM_QpWarm)->Args({4, 8})->Args({8, 16})->Args({20, 30});
BENCHMARK_MAIN();
