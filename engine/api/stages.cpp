// The public step pipeline (include/tendril/stages.hpp) over the engine's stages, in the order and
// with the bookkeeping of one step of the constrained tasks' steps mode (constrained_task.cpp).
#include "engine/api/guard.hpp"
#include "engine/api/tracking.hpp"
#include "engine/api/scene_impl.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/constrained_steps.hpp"
#include "tendril/stages.hpp"

namespace tendril::api::stages {

namespace {

using Stage = State::Tracking::Stage;

State::Tracking& of(State& s) {
  State::Tracking& p = s.tracking();
  if (p.stage == Stage::NotBegun) detail::usage("stages: call begin(state, task) first");
  return p;
}

void expect(const State::Tracking& p, Stage want, const char* stage, const char* before) {
  if (p.stage != want) detail::usage(std::string("stages::") + stage + ": call " + before + " first (the stages run in order)");
}

}  // namespace

void begin(State& state, Task task) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    const tendril::Model& m = *state.model().engine();
    if (task != Task::Forward && task != Task::Inverse && task != Task::ForwardKinematics)
      detail::usage("stages::begin: the stages are those of the forward, inverse and forward-kinematics tasks");
    if (m.constraints.empty()) detail::usage("stages::begin: the model has no effectors, actuators or sensors");
    tendril::State& st = state.engine();
    State::Tracking& p = state.tracking();
    p.task = {detail::engine_task(task), StaticMode::Steps};
    p.task.single_goal = true;
    p.stage = Stage::Ready;
    st.residual_reference = 0;
    st.qp_warm = false;
    step::apply_prescribed(m, st, 1.0);
    constrained_steps::set_goal(m, st, 0);
    return 0;
  });
}

double evaluate(State& state) {
  return detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    if (p.stage != Stage::Ready && p.stage != Stage::Evaluated)
      detail::usage("stages::evaluate: finish the step first (correction), or begin again");
    const tendril::Model& m = *state.model().engine();
    tendril::State& st = state.engine();
    // as steps mode before each step: the goals and imposed values, with the State's inputs now
    constrained_steps::set_goal(m, st, 0);
    contact::anchor(m, st);  // friction: a step's slip is its own motion
    const constrained_steps::Iterate it = constrained_steps::evaluate(m, st, p.task, m.options.free_motion_keeps_actuation);
    const ConstraintSet& c = m.constraints;
    for (int i = 0; i < c.n_actuators(); ++i) st.delta_prev[i] = st.delta[c.actuator_row(i)];
    st.lambda_prev = st.lambda;
    p.stage = Stage::Evaluated;
    return it.relative;
  });
}

void factorize(State& state) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::Evaluated, "factorize", "evaluate");
    step::factorize_tangent(*state.model().engine(), state.engine(), step::Balance::Static);
    p.stage = Stage::Factorized;
    return 0;
  });
}

void free_motion(State& state) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::Factorized, "free_motion", "factorize");
    step::free_motion(*state.model().engine(), state.engine(), step::Balance::Static);
    p.stage = Stage::FreeMotion;
    return 0;
  });
}

void constraint_rows(State& state) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::FreeMotion, "constraint_rows", "free_motion");
    step::constraints(*state.model().engine(), state.engine(), step::RowsAt::FreeMotion);
    p.stage = Stage::Rows;
    return 0;
  });
}

void compliance(State& state) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::Rows, "compliance", "constraint_rows");
    step::compliance(*state.model().engine(), state.engine());
    p.stage = Stage::Compliance;
    p.compliance_valid = true;
    return 0;
  });
}

std::string qp(State& state) {
  return detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::Compliance, "qp", "compliance");
    const step::QpOutcome q = step::qp(*state.model().engine(), state.engine(), p.task, true);
    p.stage = Stage::Qp;
    return std::string(step::qp_outcome_name(q));
  });
}

void correction(State& state) {
  detail::guarded([&] {
    const detail::InUse in_use(state);
    State::Tracking& p = of(state);
    expect(p, Stage::Qp, "correction", "qp");
    step::correction(*state.model().engine(), state.engine(), p.task);
    p.stage = Stage::Ready;  // the next step starts with evaluate
    return 0;
  });
}

}  // namespace tendril::api::stages
