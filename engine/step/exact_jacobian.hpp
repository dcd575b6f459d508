#pragma once
// The exact Newton step of SOFA's `large` method (Model::exact_jacobian, solver.exactJacobian).
// The large forces are not the gradient of an energy, so their Jacobian J is not symmetric; the
// tangent that is assembled and factored is the polar Hessian K beside it (symmetric, close to
// J), and Newton on K converges only linearly (the Trunk under gravity at about 0.98 a step). J
// is applied as J v = K v + sum_e (J_e - K_e) v_e (the element defects of
// kernels::large_jacobian_defects, formed once per linearization by stage exact_jacobian; K v from
// the assembled values, so the cable curvature and the pressure stiffness in them count),
// and GMRES preconditioned by K's factor solves J x = b starting from K^-1 b. The stages below
// replace the solves of the quasi-Newton step where it needs J^-1: the free motion and the
// unknown actuators' columns of the compliance, which the QP and the correction then read.
// Where factorize_tangent fell back on a projected tangent or dropped the pressure stiffness, J
// is the exact Jacobian less what that rung left out (the defects cover the linear part of the
// elements, not projected hyperelastic modes): that step is then quasi-Newton again.
#include "engine/options.hpp"

namespace tendril {
struct Model;
struct State;
}

namespace tendril::step {

/// Which Jacobian a linearized step inverts: the assembled tangent K (its Cholesky factor), or
/// the exact Jacobian of the large forces (the stages below; the QP then symmetrizes what it must).
enum class Jacobian { Tangent, Exact };

/// A constrained goal's iterations switch from the quasi-Newton step on the polar Hessian to the
/// exact one once the relative force residual is below this. Measured on the Trunk forward under
/// gravity with L0 at 20 mm: exact from rest wanders near 1 and needs 60 cut-backs (820
/// iterations); from 1e-1, 52 iterations in one attempt; from 1e-2, 76; from 1e-3, 165.
constexpr double kExactStart = 1e-1;

/// The tightest relative residual the GMRES solves are asked for, and their Krylov dimension.
constexpr double kExactTolerance = 1e-10;
constexpr int kExactMaxIterations = 40;

/// The forcing term of an inexact Newton iteration at relative force residual r: the linear
/// solves need only be as accurate as the residual is small (eta = r keeps the convergence
/// quadratic), between kExactTolerance and 1e-2.
double exact_forcing(double relative_residual);

/// x = J^-1 b (n_free) to relative residual `tolerance`, x holding a first guess (K^-1 b) on
/// entry. Counts the solve in st.exact; an unconverged solve leaves GMRES's best iterate, never
/// worse than the guess.
void exact_solve(const Model& m, State& st, const double* b, double* x, double tolerance);

/// Stage exact_jacobian: the element defects J_e - K_e of the current x into st.exact.defects
/// (kernels::large_jacobian_defects), for the products of the two stages below. Call after the
/// tangent is assembled and factored (factorize_tangent), at the same x.
void exact_jacobian(const Model& m, State& st);

/// Stage free_motion, exact: st.dx = J^-1 st.residual, refining the K^-1 st.residual already in st.dx.
void exact_free_motion(const Model& m, State& st, double tolerance);

/// Stage compliance, exact: for each unknown actuator i, st.exact.z column i = J^-1 h_i (h_i its
/// column of st.ht_free), and its column of st.w becomes H_free z_i. Call after compliance.
void exact_compliance(const Model& m, State& st, const TaskSpec& task, double tolerance);

}  // namespace tendril::step
