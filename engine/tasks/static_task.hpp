#pragma once
// task: static. Quasi-static equilibrium F_ext - F(x) = 0 under gravity, loads and prescribed
// motion. mode converged: Newton with the corotational tangent and a backtracking line search,
// load ramped over solver.loadIncrements. mode steps: one linearization per step over N steps
// (thesis 3.3-3.4), the load ramped linearly.
#include <functional>
#include <string>
#include <vector>

#include "engine/options.hpp"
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

/// Whether a load-controlled run that stopped short of its load stopped at a limit point
/// (limit_check): the exact total tangent at the last converged state, its inertia (LDL^T) and the
/// current stiffness parameter along the load (step::tangent_inertia).
struct LimitCheck {
  bool checked = false;      ///< the run stopped under load control and the check ran
  bool limit_point = false;  ///< the tangent has a negative eigenvalue, or S <= kLimitStiffness
  bool complete = true;      ///< the tangent had every load term (false: a loaded cavity or cable
                             ///< without solver.tangent: consistent; its curvature is left out)
  bool factored = true;      ///< the LDL^T factorization existed
  double load_fraction = 0;  ///< where the run stopped
  int64_t negative = 0;      ///< negative eigenvalues of the exact total tangent K
  double current_stiffness = NAN;  ///< S = f^T K_rest^-1 f / f^T K^-1 f along the load f
  std::string description;   ///< the plain-words verdict for the status line and result.json
};

/// The load path's stiffness S (1 at rest) at or below which it has peaked: a limit point.
inline constexpr double kLimitStiffness = 0.05;

/// The limit-point check at the current x, a converged state at `load_fraction` of a
/// load-controlled run that could go no further (the State evaluated there), with the derivative
/// of the applied load in the load fraction (n_free).
LimitCheck limit_check(const Model& m, State& st, double load_fraction, const std::vector<double>& load_direction);

/// True when some fixed group moves (a prescribed displacement or rotation): displacement control,
/// under which a singular tangent is not a limit point.
bool has_prescribed_motion(const Model& m);

struct StaticResult {
  TaskSpec spec;                    ///< the task and mode it was solved with
  bool converged = false;           ///< equilibrium within solver.tolerance at the end
  bool completed = false;           ///< the mode did its job: converged (mode converged) or all steps taken
  std::string status;               ///< "converged", "steps completed", or why not
  int iterations = 0;               ///< total Newton iterations (linear solves)
  double residual = 0;              ///< final relative residual (ResidualNorms::relative)
  step::ResidualNorms norms;        ///< the final norms behind it
  double energy = 0;                ///< elastic energy at the final state
  std::vector<NewtonRecord> history;
  LimitCheck limit;                 ///< a load-controlled run that stopped: limit point or stall
};

/// Called between steps (never inside one) in steps mode with the 1-based step number.
using StepObserver = std::function<void(int step, int n_steps, const State& st)>;

/// Solves the static problem from the State's current displacement (rest, or a warm start), in
/// `mode`: converged (Newton to solver.tolerance) or steps (options.steps linearized steps).
/// A Newton run that does not converge returns converged = false with the reason in status;
/// a singular tangent or a diverging step throws SolveError.
StaticResult solve_static(const Model& m, State& st, StaticMode mode, const StepObserver& observer = {});

}  // namespace tendril
