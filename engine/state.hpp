#pragma once
// State: everything that changes while one robot instance is simulated. One per instance or
// per worker thread; many States share one Model. Sized once by Model::make_state, so a
// warmed-up step allocates nothing in Tendril's stages (tests/alloc lists what the libraries
// allocate, and the one open case: the native factorization's Eigen packing blocks).
#include <memory>
#include <vector>

#include <array>
#include <cmath>

#include "engine/step/stage_times.hpp"
#include "kernels/assemble.hpp"
#include "solvers/cholesky.hpp"
#include "solvers/gmres.hpp"
#include "solvers/pcg.hpp"
#include "solvers/qp.hpp"
#include "solvers/sparse_lu.hpp"

namespace tendril {

struct Model;
struct SelfFrames;

struct State {
  const Model* model = nullptr;

  std::vector<double> u;          ///< n_nodes x 3, displacement from rest: the primary unknown
                                  ///< (positions are rest + u; see kernels/tet_element.hpp)
  std::vector<double> rot;        ///< n_tets x 9, element rotations (row-major)
  std::vector<double> force;      ///< n_nodes x 3, internal force F(x)
  std::vector<double> values;     ///< nnz, tangent values over the model's pattern
  double load_scale = 1;          ///< fraction of loads and prescribed motion applied
  double residual_reference = 0;  ///< largest ||F(x)|| seen right after applying prescribed motion

  std::unique_ptr<solvers::CholeskyFactor> factor;  ///< numeric factor (null when unused)
  bool factor_valid = false;
  // real-time mode (solver.refactorDrift > 0)
  std::vector<double> rot_factored;  ///< n_tets x 9, the rotations the factor was computed at
  bool refactor_due = true;          ///< the next factorize stage refactors (set by rotations)
  bool factor_fresh = false;         ///< the last factorize stage refactored
  int64_t refactorizations = 0;      ///< factorizations done by the factorize stage
  int64_t tangent_fallbacks = 0;     ///< factorize_tangent: reassemblies after an indefinite tangent
  kernels::TangentSpec assembled;    ///< the element tangent last assembled into `values`
  double factor_contraction = INFINITY;  ///< modified Newton: residual ratio of the last iteration
                                         ///< on the current factor (a new goal keeps it when small)

  // scratch, n_free each unless noted
  std::vector<double> residual;   ///< F_ext - F(x) on the free DOFs
  std::vector<double> dx;         ///< Newton increment
  std::vector<double> u_base;     ///< n_nodes x 3, displacement before a line search
  std::vector<double> full_a, full_b;   ///< n_nodes x 3, matrix-free product buffers
  std::vector<double> diag;       ///< n_free, Jacobi diagonal
  solvers::PcgWorkspace pcg;
  std::unique_ptr<solvers::JacobiPreconditioner> jacobi;
  std::unique_ptr<solvers::SymCscOperator> csc_operator;  ///< assembled product (stale-factor PCG)
  int last_pcg_iterations = 0;    ///< drives the refactorization of a stale preconditioner
  int64_t pcg_refinement_failures = 0;  ///< real-time mode: PCG refinements that did not converge
                                        ///< (each refactored and solved directly instead)

  step::StageTimes times;         ///< accumulated per-stage timings

  /// The time step a dynamic task is taking (engine/tasks/dynamic_task.hpp), from x_t = rest +
  /// u_start with velocity v_start. Stages called with step::Balance::TimeStep (the task says so:
  /// TaskSpec::time_step) solve implicit Euler's equation of the step with these data instead of
  /// the static balance (step::residual_from_forces, the tangent assembly):
  ///   residual  F_ext - F(x) + H^T lambda - mass_coef M (u - u_start) + inertia_coef M v_start
  ///             - D (u - u_start)
  ///   tangent   stiffness_scale K(x) + D + mass_coef M      (M the lumped mass)
  /// Second order: mass_coef = (1 + dt rayleighMass) / dt^2, inertia_coef = 1 / dt; first order
  /// (M v = f): mass_coef = 1 / dt, inertia_coef = 0, no damping. The stiffness damping
  /// rayleighStiffness / dt K enters one of two ways: semi-implicit, as stiffness_scale
  /// 1 + rayleighStiffness / dt on the tangent at x_t (the one linearization, where u = u_start:
  /// SOFA's step exactly); backward Euler, as the fixed matrix D = rayleighStiffness / dt K_el(x_t)
  /// (`damping`, the elastic tangent at the step's start: positive semi-definite and blind to
  /// rigid rotations, so it only dissipates), with stiffness_scale 1.
  struct Inertia {
    double mass_coef = 0, inertia_coef = 0, stiffness_scale = 1;
    std::vector<double> u_start, v_start;  ///< n_nodes x 3 each
    std::vector<double> damping;           ///< nnz over the tangent's pattern, or empty: no D
    std::vector<double> scratch_a, scratch_b;  ///< n_free each
  } inertia;

  // ---- constraint space (sized when the Model has constraints; k = n_rows, na = actuators) ----
  std::vector<double> lambda;       ///< na, actuator tensions / pressures
  std::vector<double> lambda_prev;  ///< na, at the previous step (per-step variation limits)
  /// na, converged mode: how far the QP may move each unknown multiplier from lambda_prev in one
  /// iteration (the trust region of constrained_task's converge); INFINITY: unbounded
  std::vector<double> lambda_trust;
  std::vector<double> lambda_base;  ///< na, unknown multipliers already applied in the free motion
  std::vector<double> delta_prev;   ///< na, actuator deltas at the previous step
  std::vector<double> delta, measure;            ///< k, at the current x
  std::vector<double> delta_free, measure_free;  ///< k, at x_free
  std::vector<double> ht;           ///< n_free x k, H^T at the current x (column-major)
  std::vector<double> ht_free;      ///< n_free x k, H^T at x_free
  std::vector<double> y;            ///< n_free x k, L^-1 P H_free^T (compliance forward solves)
  std::vector<double> w;            ///< k x k, W = H K^-1 H^T at x_free (column-major)
  std::vector<double> correction;   ///< n_free, K^-1 H_u^T lambda_u
  /// The exact Newton step of method large (Model::exact_jacobian, engine/step/exact_jacobian.hpp):
  /// z = J^-1 H_u^T for the unknown actuators by GMRES on the exact Jacobian J, preconditioned by
  /// the factor of the polar Hessian; counts of its Krylov iterations and of the solves that did
  /// not reach their tolerance (their best iterate is used).
  struct ExactJacobian {
    std::vector<double> z;          ///< n_free x na, column i for unknown actuator i
    std::vector<double> defects;    ///< n_tets x 144, J_e - K_e at the current linearization
    /// solver.exactSolver lu: J assembled over the free DOFs (both triangles of K plus the defects)
    /// and factored; the pattern and the slots of K's and the elements' entries in it are built
    /// on first use (they depend on the Model only)
    std::unique_ptr<solvers::SparseLu> lu;
    std::vector<int32_t> lu_upper, lu_lower;  ///< per entry of K's upper triangle: its (i, j) and (j, i) in J
    std::vector<int32_t> lu_slots;            ///< n_tets x 144: each defect entry's index in J (-1: fixed DOF)
    std::vector<double> lu_values;
    bool lu_valid = false;                    ///< the last factorization succeeded
    int64_t lu_failures = 0;                  ///< factorizations that failed (their solves used GMRES)
    solvers::GmresWorkspace gmres;
    int64_t solves = 0, iterations = 0, unconverged = 0;
  } exact;
  std::vector<std::array<double, 3>> goals;  ///< n_effectors, current goals
  std::vector<double> sensor_targets;        ///< n_sensors, measured lengths (NaN: none)
  std::vector<double> imposed;      ///< na, current imposed values (force or displacement)
  std::vector<double> imposed_override;  ///< na, a batch's imposed values (NaN: the scene's)
  std::vector<std::array<double, 3>> goal_override;  ///< n_effectors or empty: a batch's goals (NaN: the scene's)
  std::vector<double> sensor_override;   ///< n_sensors, measured lengths given by an embedder (NaN: the scene's)
  struct QpBuffers {
    std::vector<double> q, c, lb, ub, a, a_lo, a_hi, x;
    /// each QP variable: an actuator index (< n_actuators), or n_actuators + a contact row's
    /// offset from ConstraintSet::n_base_rows
    std::vector<int> vars;
    std::vector<int> free;          ///< exact forward multipliers: the variables off their bounds
    std::vector<double> lu, rhs;    ///< exact forward multipliers: the elimination
    /// friction (constraint_stages.cpp, friction_passes): per frictional contact its variables
    /// (normal, t1, t2), its bound mu lambda_n^k and whether the polygon's rows hold it; the rows
    std::vector<int> fvars, fwith;
    std::vector<double> fbound, cut_a, cut_lo, cut_hi;
    std::vector<uint8_t> tight;     ///< per variable: a per-step variation limit is the tighter one
                                    ///< (1, 2: force; 4, 8: delta), or the trust region (16, 32)
                                    ///< (1 force low, 2 force high, 4 delta low, 8 delta high)
  } qp;
  std::vector<int8_t> active_limit;  ///< na, step::ActiveLimit holding each actuator after the last QP
  /// Contact rows (ContactModel; sized when the Model has obstacles): which (node, obstacle) pair
  /// each slot holds, assigned slots first, and their multipliers (normal forces, >= 0).
  struct Contact {
    std::vector<int32_t> node, obstacle;   ///< per slot (-1: empty)
    int n_assigned = 0;
    /// per contact row (ContactModel::rows_per_slot per slot: the normal force, then with
    /// friction the tangential forces along t1 and t2)
    std::vector<double> lambda, lambda_base;
    /// friction: the displacement (n_nodes x 3) and the obstacles' translations at the last
    /// balanced state; a node's slip is its motion since then relative to the obstacle's
    std::vector<double> u_anchor;
    std::vector<std::array<double, 3>> offset_anchor;
    std::vector<std::array<double, 3>> offset;       ///< per obstacle, its translation now
    std::vector<std::array<double, 3>> offset_solved;  ///< per obstacle, where it was when u last balanced (ramps start there)
    bool changed = false;   ///< the last assignment changed the pairs
    int overflow = 0;       ///< pairs within the distance that found no slot at the last assignment
    int64_t friction_unsettled = 0;  ///< QP solves whose friction passes hit kFrictionPasses
    bool friction_settled = true;    ///< the last QP solve's friction passes settled
    // scratch
    std::vector<uint32_t> mark;                    ///< n_nodes: obstacles bitmask of the kept pairs
    std::vector<std::array<double, 3>> pending;    ///< (distance, node, obstacle) of new pairs
    std::vector<int32_t> old_node, old_obstacle;
    std::vector<int32_t> prev_node, prev_obstacle;  ///< the pairs before the last iteration (its convergence test)
    std::vector<double> prev_lambda;
    std::vector<double> u_before, predicted;  ///< n_nodes x 3: a step's start, and its answer when redone
    bool use_predicted = false;  ///< the assignment also looks at `predicted`
    /// per obstacle (empty unless it is a mesh), per node: the triangle nearest the node at its
    /// last query, the warm start of the next one (a cache: the answers do not depend on it)
    mutable std::vector<std::vector<int32_t>> nearest_triangle;
    /// self-contact: the deformed surface's BVHs at the last displacements queried (a cache)
    mutable std::shared_ptr<SelfFrames> self_frames;
  } contact;
  std::unique_ptr<solvers::QpSolver> qp_solver;
  bool qp_warm = false;

  /// Back to the state make_state gives: at rest (u = 0, identity rotations), no multipliers,
  /// goals, overrides or imposed values, no valid factor, no kept factor or QP warm start, no
  /// dynamic step in progress. The buffers keep their sizes (no allocation) and the statistics
  /// (times, refactorizations, tangent_fallbacks, pcg_refinement_failures) keep counting. A run
  /// after reset() is the run a fresh State makes, to the last bit.
  void reset();
  /// Displacement of node n, axis a.
  double displacement(int node, int axis) const { return u[3 * node + axis]; }
  /// Current position X + u of node n, axis a.
  double position(int node, int axis) const;
  /// All current positions (n_nodes x 3).
  std::vector<double> positions() const;
  /// Throws std::logic_error when this State was not made by `m`.
  void check_compatible(const Model& m) const;
};

}  // namespace tendril
