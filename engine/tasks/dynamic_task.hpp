#pragma once
// task: dynamic. Implicit Euler in time with the lumped mass M and Rayleigh damping
// D = rayleighMass M + rayleighStiffness K (SOFA's EulerImplicitSolver), x_(t+h) = x_t + h v_(t+h).
// Each step solves, for the position increment du = h v_(t+h),
//   (stiffness_scale K + mass_coef M) du = F_ext - F(x_t) + M v_t / h + H^T lambda
// (State::Inertia has the coefficients), which is SOFA's velocity system multiplied out; the
// constraints are solved in every step as SOFA's FreeMotionAnimationLoop does: free motion,
// constraint rows at x_free, compliance W = H A^-1 H^T of the step's matrix A, QP, correction.
//   scheme semiImplicit   one linearization per step (SOFA's scheme)
//   scheme backwardEuler  the step's nonlinear equation (stiffness damping as the change of the
//                         internal force over the step, so that its Jacobian is exact) iterated to
//                         solver.tolerance; its first iteration is the semi-implicit step. A step
//                         that does not converge is retried in 2, 4, ... 64 substeps.
// Forces and pressures are physical values (SOFA's impulses divided by dt). Actuator and
// effector trajectories advance one entry every stepsPerGoal steps and hold their last entry.
#include <string>

#include "engine/scene/scene_def.hpp"
#include "engine/tasks/constrained_task.hpp"

namespace tendril {

struct Model;
struct State;

/// What a dynamic run ended with: one sample per time step (ConstraintSample::time and the
/// energies are set), the constrained flags of the last step, and:
///   completed   every step taken (or the run settled early, settleTolerance)
///   converged   the final state is a static equilibrium: its static relative residual (the
///               inertia off: `residual`, `norms`) is within solver.tolerance
///   diverged    a step failed (semi-implicit: a non-finite or singular step; backward Euler: no
///               convergence in solver.maxIterations): the run stops at the step before
struct DynamicResult : ConstrainedResult {
  int steps_taken = 0;
  double time = 0;            ///< simulated time reached
  bool settled = false;       ///< stopped early: no node moved settleTolerance x body size in a step
  double last_motion = 0;     ///< the largest node motion of the last step over the body size
  int substeps = 0;           ///< backward Euler: substeps added where a step did not converge whole
};

/// Where a settle (below) ended.
struct SettleOutcome {
  int steps = 0;            ///< semi-implicit steps taken (one linear solve each)
  bool settled = false;     ///< the last step moved no node more than the motion tolerance
  double last_motion = 0;   ///< the largest node motion of the last step over the body size
  std::string failure;      ///< a step that failed (empty otherwise)
};

/// Semi-implicit steps of `d` (its dt and Rayleigh coefficients; steps and scheme ignored) from
/// the State's displacement at rest, on the State's current targets, until a step moves no node
/// more than motion_tolerance times the body size or max_steps were taken: how SOFA settles a
/// scene, used as the quasi-static tasks' pseudo-transient fallback. Needs the Model's mass.
SettleOutcome settle(const Model& m, State& st, const TaskSpec& task, const DynamicOptions& d, int max_steps,
                     double motion_tolerance);

/// Runs the dynamic task (Model::options.dynamic; InputError without dt, steps or mass) from the
/// State's displacement, at rest (zero velocity), or, given `velocity` (3 n_nodes, or empty: at
/// rest), from that velocity, which it leaves at the end's: a motion continued call by call
/// (the control plant advances one control period a call).
DynamicResult solve_dynamic(const Model& m, State& st, const StepObserver& observer = {},
                            const SampleObserver& on_sample = {}, std::vector<double>* velocity = nullptr);

}  // namespace tendril
