#pragma once
// The building blocks of the constrained tasks (engine/tasks/constrained_task.cpp), shared with
// the dynamic task (engine/tasks/dynamic_task.cpp), which takes the same linearized steps with
// the inertia of a time step in the stages (State::Inertia). Private to engine/tasks.
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"

namespace tendril {
struct ConstraintSet;
}

namespace tendril::constrained_steps {

/// The equation a task's stages solve (TaskSpec::time_step: a dynamic or settle step's).
inline step::Balance balance(const TaskSpec& t) { return t.time_step ? step::Balance::TimeStep : step::Balance::Static; }

/// The number of goals: the longest trajectory (1 without any).
int n_goals(const ConstraintSet& c);

/// Goals and imposed values of goal g (a trajectory shorter than others holds its last entry).
void set_goal(const Model& m, State& st, int g);

struct Iterate {
  step::ResidualNorms norms;
  double relative = 0;
  bool qp_feasible = true;
};

/// The force balance at the current x with all multipliers (and the free-motion right-hand side),
/// with the tangent unless `tangent` is false. Throws SolveError on a non-finite balance.
Iterate evaluate(const Model& m, State& st, const TaskSpec& t, bool keep_unknown, bool tangent = true);

/// As evaluate, reusing the forces and tangent already assembled at this x (a new goal).
Iterate refresh(const Model& m, State& st, const TaskSpec& t, bool keep_unknown);

/// One linearized step from an evaluated x: factorize, free motion, constraints, compliance, QP,
/// correction. `step_limits` applies the per-step variation limits; `reuse` lets modified Newton
/// keep a valid factor; `rows` says where the constraint
/// rows are taken (step::RowsAt); `jac` which Jacobian the step inverts (step::Jacobian: Exact
/// refines the free motion and the unknown columns of the compliance by GMRES on the exact
/// Jacobian of method large).
step::QpOutcome linearized_step(const Model& m, State& st, const TaskSpec& t, bool step_limits,
                                step::RowsAt rows = step::RowsAt::FreeMotion,
                                step::FactorReuse reuse = step::FactorReuse::Refactor,
                                step::Jacobian jac = step::Jacobian::Tangent,
                                double exact_tolerance = step::kExactTolerance);

/// Effector positions at the current x.
void effector_positions(const Model& m, const State& st, std::vector<std::array<double, 3>>& out);

/// The sample of the current x (reads the rows of the evaluation that preceded it).
ConstraintSample sample(const Model& m, const State& st, int index, int iterations, double residual, bool converged,
                        const step::QpOutcome& q);

/// Inverse: the goal error and whether it is within the goal tolerance (a no-op for other tasks).
void judge_goal(const Model& m, const TaskSpec& t, ConstraintSample& s);

/// The result-level flags from one goal's (or step's) final sample.
void account_goal(const TaskSpec& t, const ConstraintSample& s, ConstrainedResult& r);

/// The status line after "converged" / "steps completed" / "diverged": goals, limits, QP.
std::string describe_outcome(const Model& m, const ConstrainedResult& r);  // reads r.spec

// Where the converged iterations of one goal (or one load increment of it) ended.
struct Attempt {
  bool ok = false;
  int iterations = 0;
  Iterate it;
  step::QpOutcome q;
  double d_lambda = INFINITY, d_effector = INFINITY;
  std::string failure;  ///< why not ok
};

/// Converged mode: linearized steps at the current targets until the force residual, the change
/// of lambda and the effector motion settle (see constrained_task.cpp). An attempt that stalls far
/// from a solution is ended early: after 30 iterations with `give_up_early` (the cut-back's
/// increments), after 100 otherwise (a goal's first attempt).
Attempt converge(const Model& m, State& st, const TaskSpec& t, int g, ConstrainedResult& r, std::vector<std::array<double, 3>>& before,
                 std::vector<std::array<double, 3>>& after, bool give_up_early = false);

// A copy of the state a failed attempt returns to.
struct GoodState {
  std::vector<double> u, lambda;
  std::vector<int32_t> contact_node, contact_obstacle;  ///< the contact pairs and their forces
  std::vector<double> contact_lambda;
  std::vector<std::array<double, 3>> contact_solved;  ///< the obstacles' pose u balances at
  std::vector<double> contact_u_anchor;               ///< friction: where slip is measured from
  std::vector<std::array<double, 3>> contact_offset_anchor;
  int contact_assigned = 0;
  void save(const State& st) {
    u = st.u;
    lambda = st.lambda;
    contact_node = st.contact.node;
    contact_obstacle = st.contact.obstacle;
    contact_lambda = st.contact.lambda;
    contact_assigned = st.contact.n_assigned;
    contact_solved = st.contact.offset_solved;
    contact_u_anchor = st.contact.u_anchor;
    contact_offset_anchor = st.contact.offset_anchor;
  }
  void restore(State& st) const {
    st.u = u;
    st.lambda = lambda;
    st.contact.node = contact_node;
    st.contact.obstacle = contact_obstacle;
    st.contact.lambda = contact_lambda;
    st.contact.n_assigned = contact_assigned;
    st.contact.offset_solved = contact_solved;
    st.contact.u_anchor = contact_u_anchor;
    st.contact.offset_anchor = contact_offset_anchor;
    st.qp_warm = false;
  }
};

}  // namespace tendril::constrained_steps
