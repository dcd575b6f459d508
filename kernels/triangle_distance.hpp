#pragma once
// The closest point of a triangle to a point, and which feature of the triangle holds it (its
// interior, one of its edges, one of its vertices): the per-primitive kernel of a triangle-mesh
// obstacle's signed distance (engine/constraints/mesh_obstacle.cpp), whose sign comes from the
// pseudonormal of that feature. Fixed-size, allocation-free, no knowledge of scenes.

namespace tendril::kernels {

/// Where on triangle (a, b, c) the closest point lies: the interior, edge ab, bc or ca, or vertex
/// a, b or c.
enum class TriangleFeature : signed char { Face, EdgeAB, EdgeBC, EdgeCA, VertexA, VertexB, VertexC };

struct TrianglePoint {
  double q[3];  ///< the closest point
  double d2;    ///< its squared distance to p
  TriangleFeature feature;
  double w[3];  ///< its barycentric coordinates: q = w0 a + w1 b + w2 c
};

/// The point of triangle (a, b, c) nearest p (the Voronoi regions of the vertices, then of the
/// edges, then the interior, tested with the barycentric coordinates of p's projection). A
/// degenerate triangle is not expected: the mesh's check refuses them.
inline TrianglePoint closest_on_triangle(const double* p, const double* a, const double* b, const double* c) {
  auto sub = [](const double* x, const double* y, double* r) { r[0] = x[0] - y[0], r[1] = x[1] - y[1], r[2] = x[2] - y[2]; };
  auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  double ab[3], ac[3], ap[3], bp[3], cp[3];
  sub(b, a, ab), sub(c, a, ac), sub(p, a, ap), sub(p, b, bp), sub(p, c, cp);
  TrianglePoint r{};
  auto set = [&](const double* o, double s, const double* dir, double t, const double* dir2, TriangleFeature f, double wa,
                 double wb, double wc) {
    for (int k = 0; k < 3; ++k) r.q[k] = o[k] + s * dir[k] + t * dir2[k];
    r.feature = f;
    r.w[0] = wa, r.w[1] = wb, r.w[2] = wc;
  };
  const double zero[3] = {0, 0, 0};
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  if (d1 <= 0 && d2 <= 0) {
    set(a, 0, zero, 0, zero, TriangleFeature::VertexA, 1, 0, 0);
  } else if (d3 >= 0 && d4 <= d3) {
    set(b, 0, zero, 0, zero, TriangleFeature::VertexB, 0, 1, 0);
  } else if (d6 >= 0 && d5 <= d6) {
    set(c, 0, zero, 0, zero, TriangleFeature::VertexC, 0, 0, 1);
  } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double s = d1 / (d1 - d3);
    set(a, s, ab, 0, zero, TriangleFeature::EdgeAB, 1 - s, s, 0);
  } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double s = d2 / (d2 - d6);
    set(a, s, ac, 0, zero, TriangleFeature::EdgeCA, 1 - s, 0, s);
  } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double bc[3];
    sub(c, b, bc);
    const double s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    set(b, s, bc, 0, zero, TriangleFeature::EdgeBC, 0, 1 - s, s);
  } else {
    const double den = 1 / (va + vb + vc);
    set(a, vb * den, ab, vc * den, ac, TriangleFeature::Face, 1 - vb * den - vc * den, vb * den, vc * den);
  }
  double e[3];
  sub(p, r.q, e);
  r.d2 = dot(e, e);
  return r;
}

}  // namespace tendril::kernels
