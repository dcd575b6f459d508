#pragma once
// Per-stage timings a State accumulates (engine/state.hpp). Apart from the stages themselves
// (stages.hpp) so that the State does not depend on the stage functions that update it.
#include <cstdint>

namespace tendril::step {

/// Wall-clock seconds and call counts per stage, accumulated in a State.
struct StageTimes {
  double rotations = 0, internal_forces = 0, factorize = 0, free_motion = 0;
  double constraints = 0, compliance = 0, qp = 0, correction = 0;
  int64_t n_rotations = 0, n_internal_forces = 0, n_factorize = 0, n_free_motion = 0;
  int64_t n_constraints = 0, n_compliance = 0, n_qp = 0, n_correction = 0;
  int64_t linear_iterations = 0;  ///< PCG iterations summed over free_motion calls
};

}  // namespace tendril::step
