#pragma once
// The stiffness a probe feels at a group of nodes: how their mean displacement answers a force
// spread equally over them, at the current equilibrium (the tip stiffness of a design).
#include <array>
#include <cstdint>
#include <vector>

#include "engine/options.hpp"

namespace tendril {

struct Model;
struct State;

/// 3x3 compliance C (row-major, length per force) of the weighted mean displacement
/// sum_i w_i u_i of `nodes` to a force F spread over them by the same weights (w_i F each),
/// linearized at the State's x: C = T^T K^-1 T with T (n_free x 3) the spreading, K the tangent.
/// `weights` empty: 1/N each (a node group); an effector's barycentric weights probe its point. Actuators `task` treats as unknown
/// (displacement-controlled cables; free ones in an inverse task) hold their delta: C -= (T^T K^-1 H_u^T) W_uu^-1 (H_u K^-1 T),
/// W_uu = H_u K^-1 H_u^T; force- and pressure-controlled ones hold their force. Assembles and
/// factorizes the tangent at x (the State's factor is replaced). Fixed DOFs of the nodes do not
/// move; a group whose DOFs are all fixed has C = 0. Throws SolveError when K cannot be factored.
std::array<double, 9> point_compliance(const Model& m, State& st, const TaskSpec& task,
                                       const std::vector<int32_t>& nodes, const std::vector<double>& weights = {});

}  // namespace tendril
