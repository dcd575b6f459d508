#pragma once
// Many robot instances over one shared Model (issue: batches and sweeps). Samples are grouped
// into chains fixed by the caller (never by the thread count); a chain runs in order, each
// sample warm-started from the previous one's equilibrium, and chains run in parallel with TBB,
// each worker thread reusing one State. Results do not depend on the thread count.
#include <functional>
#include <vector>

#include "engine/tasks/constrained_task.hpp"

namespace tendril {

struct Model;

/// What one sample ended with (the forward or inverse task's last sample).
struct BatchResult {
  int id = 0;
  bool converged = false;
  int iterations = 0;
  double residual = 0;
  double energy = 0;
  ConstraintSample last;  ///< effector positions, actuator lambda/delta/measure, sensor lengths
};

/// A batch: imposed values values[s][k] for actuator `actuators[k]` of sample s, and chains of
/// sample indices. on_chain runs (serialized) with each finished chain's results, in chain order.
struct BatchRequest {
  std::vector<int> actuators;                 ///< actuator indices whose value is imposed
  std::vector<std::vector<double>> values;    ///< n_samples x actuators.size()
  std::vector<std::vector<int>> chains;       ///< each a list of sample indices
};

/// Runs the chains not in `skip` (chain indices). Returns the results of all samples run.
std::vector<BatchResult> run_batch(const Model& m, const BatchRequest& request, const std::vector<char>& skip = {},
                                   const std::function<void(int chain, const std::vector<BatchResult>&)>& on_chain = {});

}  // namespace tendril
