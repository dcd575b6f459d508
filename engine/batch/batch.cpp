#include "engine/batch/batch.hpp"
#include "engine/batch/chain_predictor.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <mutex>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "kernels/assemble.hpp"

namespace tendril {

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
      predictor.predict(in, st.u, st.lambda);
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
        const ConstrainedResult r = solve_constrained(m, st);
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
  // one task per chain (simple_partitioner, grain 1): chains differ in cost (a cold start far out
  // on the stroke takes several times the iterations of one near rest), and ranges of several
  // chains per task would leave a thread idle at the end
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, req.chains.size(), 1),
      [&](const tbb::blocked_range<std::size_t>& range) {
        for (std::size_t c = range.begin(); c != range.end(); ++c) run_chain(c);
      },
      tbb::simple_partitioner());
  std::vector<BatchResult> all;
  for (auto& c : per_chain) all.insert(all.end(), std::make_move_iterator(c.begin()), std::make_move_iterator(c.end()));
  std::sort(all.begin(), all.end(), [](const BatchResult& a, const BatchResult& b) { return a.id < b.id; });
  return all;
}

}  // namespace tendril
