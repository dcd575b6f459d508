#pragma once
// task: forward and task: inverse (thesis 3.14-3.27). Each step linearizes once at x:
// free motion with the known multipliers, constraint rows at x_free, compliance, QP for the
// unknown multipliers, correction. mode converged repeats the step for each goal until the
// multipliers, the effector positions and the force residual settle; mode steps takes one
// step per entry of the trajectory (stepsPerGoal each), the real-time scheme.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "engine/constraints/constraints.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/static_task.hpp"

namespace tendril {

struct Model;
struct State;

/// What one goal (converged) or one step (steps) ended with.
struct ConstraintSample {
  int index = 0;                               ///< goal or step, 0-based
  std::vector<std::array<double, 3>> goals;    ///< per effector
  std::vector<std::array<double, 3>> effector; ///< per effector, position
  std::vector<double> lambda, delta, measure;  ///< per actuator (measure: length or volume)
  std::vector<double> sensor;                  ///< per sensor, length
  int iterations = 0;
  double residual = 0;  ///< relative force residual after the last update
  bool converged = false;
  step::QpOutcome qp;          ///< the last QP of this goal or step
  bool qp_feasible = true;     ///< the last QP was not infeasible (qp says which outcome it had)
  bool limits_active = false;  ///< a force or displacement limit bounds the answer
  std::vector<step::ActiveLimit> limit;  ///< per actuator, the limit holding it at the answer
  /// inverse: the largest |position - goal| over the controlled directions of every effector,
  /// and whether it is within the goal tolerance (goal_tolerance)
  double goal_error = 0;
  bool reached = true;
  /// task dynamic: the time at the end of the step and the energies there (NaN otherwise):
  /// kinetic 1/2 v^T M v, elastic, and gravity's potential -F_ext . u (payloads included)
  double time = NAN, kinetic_energy = NAN, elastic_energy = NAN, load_potential = NAN;
  /// with obstacles: per obstacle the total contact force on the body and the nodes touching it
  /// (lambda > 0); the smallest gap over every surface node and obstacle (negative: inside) and
  /// its node; pairs within the activation distance that found no row; a node inside an obstacle
  /// beyond contact.tolerance
  std::vector<std::array<double, 3>> contact_force;
  std::vector<int> contact_touching;
  std::vector<std::array<double, 3>> contact_tangential;  ///< friction: the tangential part of contact_force
  std::vector<int> contact_sliding;                        ///< friction: touching nodes on the cone's bound
  std::vector<std::array<double, 3>> contact_body_force;  ///< several bodies: [body * n_obstacles + obstacle]
  std::vector<int> contact_body_touching;
  double contact_gap = NAN;
  int contact_gap_node = -1;
  int contact_overflow = 0;
  bool contact_penetrates = false;
  /// friction: the last QP's friction passes settled (false: they hit their cap, and the
  /// tangential forces are not a Coulomb state; the status says so)
  bool friction_settled = true;
};

/// The goal tolerance of the scene in its length unit: `goalTolerance` absolute, or relative to
/// the body size (bounding-box diagonal).
double goal_tolerance(const Model& m);

/// "NAME slack", "NAME at maxPositiveDisp 20", ...: the limit holding actuator i, in the
/// scene's own key names.
std::string describe_limit(const Model& m, int actuator, step::ActiveLimit l);

/// Short name of a limit for tables: "slack", "minForce", "maxForce", "maxPositiveDisp", ...
const char* limit_key(const Model& m, int actuator, step::ActiveLimit l);

/// The static result's fields (converged: every goal converged, or the last step's residual is
/// within tolerance; completed: false only when the iterations failed) plus the constraint space.
struct ConstrainedResult : StaticResult {
  /// inverse: every goal reached (ConstraintSample::reached of its final sample: converged mode,
  /// each goal's; steps mode, the last step of each goal). Always true for other tasks.
  bool goals_reached = true;
  int goals_total = 0, goals_missed = 0;  ///< inverse: goals judged, and those not reached
  double worst_goal_error = 0;            ///< inverse: the largest goal_error over the goals judged
  bool qp_feasible = true;  ///< no final QP of a goal (converged) or of a step (steps) was infeasible
  /// the worst final QP outcome over the run: none < optimal < not_least_norm < infeasible <
  /// unbounded < max_iterations
  step::QpOutcome worst_qp;
  std::vector<ConstraintSample> samples;
  struct IterationRecord {
    int goal, iteration;
    double residual, lambda_change, effector_change;
  };
  std::vector<IterationRecord> iteration_history;  ///< converged mode: one record per iteration
  std::vector<double> w;    ///< k x k compliance at the last step (column-major)
  /// cable and sensor segments whose points have met at the final state (closed_segments)
  std::vector<ClosedSegment> closed;
  // A goal whose iterations fail (a SolveError, or no convergence in solver.maxIterations) is
  // followed in load increments cut back down to 1/1024 of the goal; when even that fails the
  // run stops at the last good state: diverged, status "diverged", completed (an answer exists),
  // not converged. Steps mode stops at the step before the one that failed.
  bool diverged = false;
  int diverged_goal = -1;     ///< the goal (converged) or step (steps) that could not be followed
  double load_fraction = 1;   ///< converged: the fraction of that goal's change of targets reached;
                              ///< steps: the fraction of the steps taken
  std::string divergence;     ///< why the last attempt failed
  int load_increments = 0;    ///< converged: load increments tried after a goal's first attempt failed
  /// forward, converged: goals reached by the pseudo-transient fallback (their load increments
  /// failed; semi-implicit dynamic steps settled them and Newton converged from there), and the
  /// dynamic steps it took (each one linear solve, counted in `iterations` too)
  int pseudo_transient_goals = 0;
  /// goals accepted at the measured round-off floor (step::measured_floor) because solver.tolerance
  /// lies below it, and the largest such floor
  int floor_goals = 0;
  double floor_max = 0;
  int pseudo_transient_steps = 0;
  int64_t pcg_refinement_failures = 0;  ///< real-time mode: stale-factor PCG refinements that failed
                                        ///< (each step refactored and solved directly instead)
  /// solver.exactJacobian: GMRES solves on the exact Jacobian of method large, their Krylov
  /// iterations, and the solves that ended above their tolerance (their best iterate was used)
  int64_t exact_solves = 0, exact_krylov_iterations = 0, exact_unconverged = 0;
  int64_t exact_lu_failures = 0;  ///< solver.exactSolver lu: factorizations of J that failed (GMRES took over)
};

/// Runs `task` (forward, inverse or forward kinematics, in task.mode) from the State's current
/// displacement; a Model serves any of them (SceneDef::task_spec gives the scene's). A solve that
/// fails on the way is not an exception: see ConstrainedResult::diverged.
/// `on_sample` sees each goal's (converged) or step's (steps mode) sample once it is final, in
/// order, as ConstrainedResult::samples will hold it: the CLI appends it to trajectory.csv at once,
/// so an interrupted run keeps every finished row.
using SampleObserver = std::function<void(const ConstraintSample&)>;
ConstrainedResult solve_constrained(const Model& m, State& st, const TaskSpec& task, const StepObserver& observer = {},
                                    const SampleObserver& on_sample = {});

/// Kinematic Jacobian W_ea W_aa^-1 (3.21) from the last compliance: n_effector_rows x n_actuators,
/// column-major (least squares when W_aa is singular). With contact, the touching contacts' rows
/// held: the Schur complement of W over them (sticking slips held, a sliding node's force on its
/// friction polygon side).
std::vector<double> kinematic_jacobian(const Model& m, const State& st);

}  // namespace tendril
