#pragma once
// The step pipeline, stage by stage (thesis 3.14-3.19; the engine's named stages). One linearized
// step of the forward, inverse or forward-kinematics task is
//   begin (once) -> evaluate -> factorize -> free_motion -> constraint_rows -> compliance -> qp
//   -> correction -> evaluate
// which is what one step of `mode: steps` does (solve_inverse(state, goal, Mode::Steps) with
// stepsPerGoal 1 gives the same numbers to the last bit). An embedder calls them in order to
// observe a stage's output (the free motion, W, the QP's answer) or to act between them; calling
// them out of order is a Usage error.
#include <string>

#include "tendril/model.hpp"

namespace tendril::api::stages {

/// Before the first step: applies the prescribed motion, takes the goals and imposed values of
/// the scene's first trajectory entries with the State's inputs in their place, and forgets the
/// QP's warm start. Task: Forward, Inverse or ForwardKinematics.
void begin(State& state, Task task);
/// Element rotations, internal forces and tangent at the current x, the known multipliers' forces
/// and the constraint rows; the multipliers and actuator displacements are recorded as the
/// previous step's (per-step variation limits). Returns the relative force residual.
double evaluate(State& state);
/// Numeric factorization of the tangent (with the constraints' curvature where the tangent has it).
void factorize(State& state);
/// dx = K^-1 (F_ext - F(x) + H_k^T lambda_k): the motion with the unknown multipliers at zero.
void free_motion(State& state);
/// The constraint rows (delta, H) at x_free = x + dx.
void constraint_rows(State& state);
/// W = H K^-1 H^T at x_free (State's last compliance: see Result::compliance for its layout).
void compliance(State& state);
/// The QP for the unknown multipliers (thesis 3.22-3.27), with steps mode's per-step limits.
/// Returns its outcome: "none" (no unknown multiplier), "optimal", or what went wrong.
std::string qp(State& state);
/// x += dx + K^-1 H_u^T lambda_u.
void correction(State& state);

}  // namespace tendril::api::stages
