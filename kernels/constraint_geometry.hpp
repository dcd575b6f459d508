#pragma once
// Geometry of the constraint rows: cable (polyline) lengths and closed-surface volumes with
// their exact gradients (thesis 3.8-3.13).
#include <cstdint>
#include <string>

namespace tendril::kernels {

/// L = sum_j |p_{j+1} - p_j| over k points (k x 3); grad (k x 3) receives dL/dp_j =
/// t_{j-1} - t_j with t_j the unit direction of segment j (zero-length segments contribute 0).
double polyline_length(const double* points, int k, double* grad);

/// Second derivative of one segment's length |p_b - p_a| where each end is a barycentric map
/// p_a = sum_k wa[k] y_k, p_b = sum_k wb[k] y_{4+k} of eight nodes y_0..y_7 (a fixed end has
/// weights 0): out (24 x 24, row-major, rows and columns node-major xyz) = scale (c c^T) (x) S with
/// c = (-wa, wb) and S = d2|r|/dr2 = (I - t t^T) / |r|, r = p_b - p_a, t = r / |r|. Positive
/// semi-definite for scale >= 0; zero when |r| = 0. A cable's lambda d2L/dx2 is the sum over its
/// segments with scale = lambda.
void segment_length_hessian(const double* pa, const double* pb, const double* wa, const double* wb, double scale,
                            double* out);

/// Enclosed volume V = 1/6 sum_t p_a . (p_b x p_c) of a closed triangle surface (signed: positive
/// when the triangles are ordered counter-clockwise seen from outside); grad (n_vertices x 3)
/// receives dV/dp_i = 1/6 sum over the triangles at i of the cross product of the other two.
double surface_volume(const double* vertices, int n_vertices, const int32_t* triangles, int n_triangles, double* grad);

/// The block d2V/dp_a dp_b of a closed surface's volume for the edge (a, b): [p_d - p_c]x / 6, c the
/// third vertex of the triangle that runs a -> b and d that of the one that runs b -> a (each
/// triangle (a, b, c) contributes -[p_c]x / 6; the diagonal blocks vanish). out: 3 x 3, row-major.
/// Through the barycentric maps of a and b it is a cavity's pressure stiffness, times -p.
void volume_edge_hessian(const double* pc, const double* pd, double* out);

/// "" when every edge is shared by exactly two triangles traversing it in opposite directions
/// (closed and consistently oriented); else what is wrong, naming an edge.
std::string check_closed_surface(const int32_t* triangles, int n_triangles, int n_vertices);

}  // namespace tendril::kernels
