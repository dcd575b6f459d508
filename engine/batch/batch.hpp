#pragma once
// Many robot instances over one shared Model (issue: batches and sweeps). Samples are grouped
// into chains fixed by the caller (never by the thread count); a chain runs in order, each
// sample warm-started from the previous one's equilibrium, and chains run in parallel with TBB,
// each worker thread reusing one State. Results do not depend on the thread count.
#include <array>
#include <functional>
#include <vector>

#include "engine/tasks/constrained_task.hpp"

namespace tendril {

struct Model;
struct State;

/// What one sample ended with (the forward or inverse task's last sample).
struct BatchResult {
  int id = 0;
  bool converged = false;
  int iterations = 0;
  double residual = 0;
  double energy = 0;
  bool goals_reached = true;  ///< inverse: every goal reached (ConstrainedResult::goals_reached)
  ConstraintSample last;  ///< effector positions, actuator lambda/delta/measure, sensor lengths
  std::vector<double> extra;  ///< whatever BatchRequest::observe recorded
};

/// A batch: imposed values values[s][k] for actuator `actuators[k]` of sample s, and chains of
/// sample indices. on_chain runs (serialized) with each finished chain's results, in chain order.
struct BatchRequest {
  TaskSpec task{TaskKind::Forward};           ///< forward (workspace, design) or inverse (reachability)
  std::vector<int> actuators;                 ///< actuator indices whose value is imposed
  std::vector<std::vector<double>> values;    ///< n_samples x actuators.size()
  std::vector<std::vector<int>> chains;       ///< each a list of sample indices
  /// optional goals per sample: goals[s][e] for effector e (empty: the scene's goals)
  std::vector<std::vector<std::array<double, 3>>> goals;
  /// optional: called on the worker after each sample with its equilibrium State (fills extra)
  std::function<void(const Model&, State&, BatchResult&)> observe;
  /// when a sample fails to converge, record the rest of its chain as not run (NaN, 0
  /// iterations) instead of solving them (a load ramp past the point where the model fails)
  bool stop_chain_on_failure = false;
};

/// Runs the chains not in `skip` (chain indices). Returns the results of all samples run.
std::vector<BatchResult> run_batch(const Model& m, const BatchRequest& request, const std::vector<char>& skip = {},
                                   const std::function<void(int chain, const std::vector<BatchResult>&)>& on_chain = {});

}  // namespace tendril
