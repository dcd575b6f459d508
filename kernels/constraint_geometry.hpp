#pragma once
#include <cmath>
// Geometry of the constraint rows: cable (polyline) lengths and closed-surface volumes with
// their exact gradients (thesis 3.8-3.13).
#include <cstdint>
#include <string>

namespace tendril::kernels {

/// The length of one segment r = |d| smoothed below eps (eps > 0): r itself for r >= eps, else the
/// even quartic 3 eps / 8 + 3 r^2 / (4 eps) - r^4 / (8 eps^3), which meets r with the same slope and
/// curvature at eps (C2) and is smooth at r = 0. |d| has a kink at 0: where two cable points meet
/// (the body between them has closed) the tension's pull on them flips direction and Newton and
/// the dynamic steps oscillate about the kink. `g_over` receives ds/dr / r (finite at r = 0), so
/// the gradient is g_over * d. eps <= 0: the exact |d| (g_over 0 when |d| = 0).
inline double smoothed_segment_length(const double* d, double eps, double& g_over) {
  const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double r = std::sqrt(r2);
  if (!(eps > 0) || r >= eps) {
    g_over = r > 0 ? 1 / r : 0;
    return r;
  }
  g_over = (3 - r2 / (eps * eps)) / (2 * eps);
  return 3 * eps / 8 + 3 * r2 / (4 * eps) - r2 * r2 / (8 * eps * eps * eps);
}

/// L = sum_j s_j(|p_{j+1} - p_j|) over k points (k x 3), s_j the segment length smoothed below
/// eps[j] (smoothed_segment_length; eps null: the exact lengths); grad (k x 3) receives dL/dp_j.
/// With exact lengths, dL/dp_j = t_{j-1} - t_j, t_j the unit direction of segment j (zero-length
/// segments contribute 0).
double polyline_length(const double* points, int k, double* grad, const double* eps = nullptr);

/// Second derivative of one segment's length |p_b - p_a| where each end is a barycentric map
/// p_a = sum_k wa[k] y_k, p_b = sum_k wb[k] y_{4+k} of eight nodes y_0..y_7 (a fixed end has
/// weights 0): out (24 x 24, row-major, rows and columns node-major xyz) = scale (c c^T) (x) S with
/// c = (-wa, wb) and S = d2|r|/dr2 = (I - t t^T) / |r|, r = p_b - p_a, t = r / |r|. Positive
/// semi-definite for scale >= 0; zero when |r| = 0. A cable's lambda d2L/dx2 is the sum over its
/// segments with scale = lambda.
/// `eps` > 0: of the length smoothed below eps (smoothed_segment_length), where for |r| < eps
/// S = (3 - |r|^2 / eps^2) / (2 eps) I - r r^T / eps^3 (positive definite, finite at r = 0).
void segment_length_hessian(const double* pa, const double* pb, const double* wa, const double* wb, double scale,
                            double* out, double eps = 0);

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
