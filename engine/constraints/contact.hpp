#pragma once
// Unilateral contact of the body's surface nodes with rigid obstacles (issue 13), with Coulomb
// friction where an obstacle has a coefficient: one slot per (node, obstacle) pair near contact, in the same constraint space as the
// effectors and actuators (constraint_set.hpp, ContactModel). Row of the pair (n, o):
//   delta = g = phi_o(x_n), the obstacle's signed distance at the node (kernels/signed_distance.hpp)
//   H     = dg/dx = grad phi_o(x_n)^T on node n's free DOFs (the outward normal)
// and its multiplier lambda >= 0 is the normal force the obstacle exerts, H^T lambda. With
// friction, two more rows: the slip along the tangents t1, t2 (delta = t_k . (the node's motion
// since the anchor - the obstacle's), H = t_k), with |lambda_t| <= mu lambda_n. The QP
// (step::qp) solves g >= 0, lambda >= 0, g lambda = 0 with the actuators: an LCP in W for the
// forward task, complementarity rows for the inverse one. The obstacle's curvature term
// lambda d2 phi / dx2 is not in the tangent (zero for planes and box faces).
#include <array>
#include <cstdint>
#include <vector>

#include "engine/constraints/constraint_set.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

struct Model;
struct State;

namespace contact {

/// The compiled obstacles and contact options of a scene (InputError naming the obstacle when the
/// rest shape already enters one beyond the tolerance). The Model's mesh and DOFs must be final.
ContactModel build(const Model& m, const SceneDef& s);

/// Sizes the State's contact data (make_state).
void size_state(const Model& m, State& st);

/// Friction: slip is measured from the state now (u, and the obstacles where u balances). Called
/// where a goal or step starts from a balanced state.
void anchor(const Model& m, State& st);

/// u balances the obstacles where they are now: State::Contact::offset_solved = offset, and the
/// slip is measured from here (anchor).
void balanced(const Model& m, State& st);

/// The two unit tangents (t, 2 x 3) of a unit normal, as the slip rows use them.
void tangent_frame(const double* normal, double* t);

/// Moves the obstacles to goal g's translations (their trajectories hold their last entry).
void set_pose(const Model& m, State& st, int goal);

/// The increments a goal's obstacle motion (from State::Contact::offset_solved to offset) is split
/// into: no obstacle moves by more than the activation distance or a quarter of its thickness in
/// one (a node that starts an increment deeper than half the thickness would leave by the far
/// side). 1 when nothing moves; at most 256.
int motion_increments(const Model& m, const State& st);

/// Chooses the pairs the rows hold: a slot keeps its pair while its multiplier is positive or the
/// pair is within the activation distance at u or at u_free; new pairs within the distance take
/// the free slots, nearest first (State::Contact::overflow counts those left out). A slot that is
/// freed or changes hands has lambda 0. Sets State::Contact::changed. With
/// State::Contact::use_predicted, the distance at `predicted` counts too.
void assign(const Model& m, State& st, const double* u, const double* u_free);

/// The contact rows at displacement u (delta, measure: the gap; ht: the normal on the node's
/// free DOFs, column-major n_free x n_rows as evaluate_constraints writes it). Each slot in use
/// has its column rewritten whole; the columns of empty slots are left as they are (nothing reads
/// them: the stages work on the n_assigned slots only) and their delta and measure are 0.
void evaluate(const Model& m, const State& st, const double* u, double* delta, double* measure, double* ht);

/// The smallest gap over every candidate node and obstacle at u (positive: nothing touches), and
/// where it is.
struct Gap {
  double gap = INFINITY;
  int node = -1, obstacle = -1;
};
Gap smallest_gap(const Model& m, const State& st, const double* u);

/// As smallest_gap, over the pairs that hold no row.
Gap smallest_unheld_gap(const Model& m, const State& st, const double* u);

/// The sides of the friction polygon that slot j's tangential force lies on (to 1e-6 of the bound
/// mu lambda_n): their number (0: it sticks, or the slot is frictionless or not touching; 1: it
/// slides on a side; 2: at a corner), and in `normal` each side's outward unit normal in the
/// (t1, t2) frame of the slip rows.
int friction_sides(const Model& m, const State& st, int slot, std::array<std::array<double, 2>, 2>& normal);

/// Whether slot j's tangential force is on the friction polygon's boundary: the node slides.
bool on_friction_bound(const Model& m, const State& st, int slot);

/// What the contacts do at u with the current multipliers: per obstacle the total force on the
/// body and the number of touching nodes (lambda > 0), and the smallest gap.
struct Summary {
  std::vector<std::array<double, 3>> force;  ///< per obstacle, sum of lambda_n n + lambda_t t
  std::vector<std::array<double, 3>> tangential;  ///< per obstacle, the friction part of force
  std::vector<int> sliding;                  ///< per obstacle, touching nodes on the friction bound
  std::vector<int> touching;                 ///< per obstacle
  /// several bodies: per body and obstacle (index body * n_obstacles + obstacle), the force and
  /// the touching nodes (empty with one body)
  std::vector<std::array<double, 3>> body_force;
  std::vector<int> body_touching;
  Gap smallest;
  int overflow = 0;
};
Summary summarize(const Model& m, const State& st, const double* u);

}  // namespace contact
}  // namespace tendril
