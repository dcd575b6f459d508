#include "engine/batch/batch.hpp"
#include "engine/batch/chain_predictor.hpp"
#include "engine/constraints/contact.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <numeric>
#include <cmath>
#include <mutex>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

namespace {

// Chain indices, the costliest guess first: its samples plus ten per unit of its first sample's
// distance from rest, each input scaled by its largest magnitude over the batch (a cold start
// far from rest takes the most iterations). Ties keep the chain order.
std::vector<std::size_t> chains_by_cost(const BatchRequest& req) {
  std::vector<double> scale;
  for (const auto& v : req.values)
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (scale.size() <= k) scale.resize(k + 1, 0.0);
      scale[k] = std::max(scale[k], std::abs(v[k]));
    }
  std::vector<double> cost(req.chains.size(), 0.0);
  for (std::size_t c = 0; c < req.chains.size(); ++c) {
    cost[c] = double(req.chains[c].size());
    if (req.chains[c].empty() || req.values.empty()) continue;
    const std::vector<double>& first = req.values[req.chains[c].front()];
    double d = 0;
    for (std::size_t k = 0; k < first.size(); ++k)
      if (scale[k] > 0) d += std::pow(first[k] / scale[k], 2);
    cost[c] += 10 * std::sqrt(d);
  }
  std::vector<std::size_t> order(req.chains.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  return order;
}

}  // namespace

std::vector<BatchResult> run_batch(const Model& m, const BatchRequest& req, const std::vector<char>& skip,
                                   const std::function<void(int, const std::vector<BatchResult>&)>& on_chain) {
  tbb::enumerable_thread_specific<State> states([&m] { return m.make_state(); });
  std::vector<std::vector<BatchResult>> per_chain(req.chains.size());
  std::mutex report;
  auto run_chain = [&](std::size_t c) {
    if (!skip.empty() && skip[c]) return;
    State& st = states.local();
    const kernels::SerialKernelsScope serial;  // one instance per worker fills the cores
    // a chain starts from rest, whatever ran on this thread before: chains fix the results
    std::fill(st.u.begin(), st.u.end(), 0.0);
    std::fill(st.lambda.begin(), st.lambda.end(), 0.0);
    st.factor_valid = false;  // nor a factor kept from another chain (newton: modified)
    if (m.constraints.contact.any()) contact::size_state(m, st);  // nor its contact pairs and forces
    st.qp_warm = false;
    st.factor_contraction = INFINITY;
    std::vector<BatchResult>& out = per_chain[c];
    const ConstraintSet& cs = m.constraints;
    auto not_run = [&cs](BatchResult& b) {  // a full row of NaN keeps results.csv rectangular
      b.converged = false;
      b.residual = NAN;
      b.energy = NAN;
      b.last.effector.assign(cs.effectors.size(), {NAN, NAN, NAN});
      b.last.lambda.assign(cs.n_actuators(), NAN);
      b.last.delta = b.last.measure = b.last.lambda;
      b.last.sensor.assign(cs.sensors.size(), NAN);
    };
    bool failed = false;
    // predictor along the chain from the previous equilibria (newest first) and their inputs
    ChainPredictor predictor;
    auto inputs_of = [&req](int s) {
      std::vector<double> v = req.values.empty() ? std::vector<double>{} : req.values[s];
      if (!req.goals.empty())
        for (const auto& g : req.goals[s]) v.insert(v.end(), g.begin(), g.end());
      return v;
    };
    for (int s : req.chains[c]) {
      const std::vector<double> in = inputs_of(s);
      // (not with contacts: an extrapolated shape can lie deep inside an obstacle, and the contact
      // forces are not in the prediction; measured on the Finger into its block: 12 -> 14 mm failed
      // from the prediction, 410 iterations, and converges from the previous sample)
      if (!m.constraints.contact.any()) predictor.predict(in, st.u, st.lambda);
      if (failed && req.stop_chain_on_failure) {
        BatchResult b;
        b.id = s;
        not_run(b);
        out.push_back(std::move(b));
        continue;
      }
      std::fill(st.imposed_override.begin(), st.imposed_override.end(), NAN);
      for (std::size_t k = 0; k < req.actuators.size(); ++k) st.imposed_override[req.actuators[k]] = req.values[s][k];
      if (!req.goals.empty()) st.goal_override = req.goals[s];
      BatchResult b;
      b.id = s;
      try {
        const ConstrainedResult r = solve_constrained(m, st, req.task);
        b.converged = r.converged;
        b.iterations = r.iterations;
        b.residual = r.residual;
        b.energy = r.energy;
        b.last = r.samples.back();
        b.goals_reached = r.goals_reached;
        if (req.observe) req.observe(m, st, b);
      } catch (const SolveError&) {
        // one bad instance never sinks a batch: record it, restart the chain from rest
        not_run(b);
        std::fill(st.u.begin(), st.u.end(), 0.0);
        std::fill(st.lambda.begin(), st.lambda.end(), 0.0);
      }
      failed |= !b.converged;
      if (b.converged)
        predictor.push(in, st.u, st.lambda);
      else
        predictor.clear();
      out.push_back(std::move(b));
    }
    if (on_chain) {
      std::lock_guard<std::mutex> lock(report);
      on_chain(int(c), out);
    }
  };
  // Chains differ in cost (a cold start far out on the stroke takes several times the iterations
  // of one near rest): every worker takes the next chain from one list, ordered by a cost guess,
  // largest first (greedy longest-processing-time), so no thread is left with a long chain at the
  // end. The order of execution never changes a chain's results.
  const std::vector<std::size_t> order = chains_by_cost(req);
  std::atomic<std::size_t> next{0};
  const int workers = std::min<int>(tbb::this_task_arena::max_concurrency(), int(order.size()));
  tbb::parallel_for(0, std::max(workers, 1), [&](int) {
    for (std::size_t i = next++; i < order.size(); i = next++) run_chain(order[i]);
  });
  std::vector<BatchResult> all;
  for (auto& c : per_chain) all.insert(all.end(), std::make_move_iterator(c.begin()), std::make_move_iterator(c.end()));
  std::sort(all.begin(), all.end(), [](const BatchResult& a, const BatchResult& b) { return a.id < b.id; });
  return all;
}

}  // namespace tendril
