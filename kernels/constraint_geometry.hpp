#pragma once
// Geometry of the constraint rows: cable (polyline) lengths and closed-surface volumes with
// their exact gradients (thesis 3.8-3.13).
#include <cstdint>
#include <string>

namespace tendril::kernels {

/// L = sum_j |p_{j+1} - p_j| over k points (k x 3); grad (k x 3) receives dL/dp_j =
/// t_{j-1} - t_j with t_j the unit direction of segment j (zero-length segments contribute 0).
double polyline_length(const double* points, int k, double* grad);

/// Enclosed volume V = 1/6 sum_t p_a . (p_b x p_c) of a closed triangle surface (signed: positive
/// when the triangles are ordered counter-clockwise seen from outside); grad (n_vertices x 3)
/// receives dV/dp_i = 1/6 sum over the triangles at i of the cross product of the other two.
double surface_volume(const double* vertices, int n_vertices, const int32_t* triangles, int n_triangles, double* grad);

/// "" when every edge is shared by exactly two triangles traversing it in opposite directions
/// (closed and consistently oriented); else what is wrong, naming an edge.
std::string check_closed_surface(const int32_t* triangles, int n_triangles, int n_vertices);

}  // namespace tendril::kernels
