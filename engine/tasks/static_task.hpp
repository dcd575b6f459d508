#pragma once
// task: static. Quasi-static equilibrium F_ext - F(x) = 0 under gravity, loads and prescribed
// motion. mode converged: Newton with the corotational tangent and a backtracking line search,
// load ramped over solver.loadIncrements. mode steps: one linearization per step over N steps
// (thesis 3.3-3.4), the load ramped linearly.
#include <functional>
#include <string>
#include <vector>

#include "engine/step/stages.hpp"

namespace tendril {

struct Model;
struct State;

/// One Newton iteration (or one step in steps mode).
struct NewtonRecord {
  int increment = 0;          ///< load increment (converged) or step (steps), 1-based
  int iteration = 0;          ///< 0-based within the increment
  double residual = 0;        ///< relative residual before the update
  double increment_norm = 0;  ///< ||alpha dx|| / max(||u||, ...) of the update
  double step_length = 1;     ///< line-search alpha
  int linear_iterations = 0;  ///< PCG iterations of the solve
};

struct StaticResult {
  bool converged = false;           ///< equilibrium within solver.tolerance at the end
  bool completed = false;           ///< the mode did its job: converged (mode converged) or all steps taken
  std::string status;               ///< "converged", "steps completed", or why not
  int iterations = 0;               ///< total Newton iterations (linear solves)
  double residual = 0;              ///< final relative residual (ResidualNorms::relative)
  step::ResidualNorms norms;        ///< the final norms behind it
  double energy = 0;                ///< elastic energy at the final state
  std::vector<NewtonRecord> history;
};

/// Called between steps (never inside one) in steps mode with the 1-based step number.
using StepObserver = std::function<void(int step, int n_steps, const State& st)>;

/// Solves the static problem from the State's current displacement (rest, or a warm start).
/// A Newton run that does not converge returns converged = false with the reason in status;
/// a singular tangent or a diverging step throws SolveError.
StaticResult solve_static(const Model& m, State& st, const StepObserver& observer = {});

}  // namespace tendril
