// The closest point of a triangle (kernels/triangle_distance.hpp) against two independent
// references: the optimality conditions of the convex minimization over the triangle (the
// nearest point q is where p - q is normal to every feasible direction from q), and a dense
// barycentric sampling of the triangle that no sample may beat.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels/triangle_distance.hpp"

using tendril::kernels::closest_on_triangle;
using tendril::kernels::TriangleFeature;

namespace {

double dot(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

// Random triangles (some obtuse and thin) and points around them: q lies on the triangle, every
// direction from q into the triangle makes a non-acute angle with p - q (so q is the minimizer),
// the feature named is where q is, its barycentric weights are q's, and no point of a 300 x 300 barycentric grid is nearer than
// |p - q| (within round-off).
TEST(TriangleDistance, NearestPointMeetsTheOptimalityConditionsAndBeatsEverySample) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  int seen[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int trial = 0; trial < 400; ++trial) {
    double a[3], b[3], c[3], p[3];
    for (int k = 0; k < 3; ++k) a[k] = U(rng), b[k] = U(rng), c[k] = U(rng) * (trial % 5 == 0 ? 0.05 : 1.0), p[k] = 2 * U(rng);
    const auto r = closest_on_triangle(p, a, b, c);
    ++seen[int(r.feature)];
    // q = a + s (b - a) + t (c - a) with s, t >= 0, s + t <= 1
    double e1[3], e2[3], qa[3];
    for (int k = 0; k < 3; ++k) e1[k] = b[k] - a[k], e2[k] = c[k] - a[k], qa[k] = r.q[k] - a[k];
    const double g11 = dot(e1, e1), g12 = dot(e1, e2), g22 = dot(e2, e2), det = g11 * g22 - g12 * g12;
    const double s = (g22 * dot(qa, e1) - g12 * dot(qa, e2)) / det, t = (g11 * dot(qa, e2) - g12 * dot(qa, e1)) / det;
    EXPECT_GE(s, -1e-12);
    EXPECT_GE(t, -1e-12);
    EXPECT_LE(s + t, 1 + 1e-12);
    // optimality: (p - q) . (x - q) <= 0 for the triangle's vertices x (hence for all of it)
    double pq[3];
    for (int k = 0; k < 3; ++k) pq[k] = p[k] - r.q[k];
    const double* v[3] = {a, b, c};
    for (const double* x : v) {
      double xq[3];
      for (int k = 0; k < 3; ++k) xq[k] = x[k] - r.q[k];
      EXPECT_LE(dot(pq, xq), 1e-12) << "trial " << trial;
    }
    EXPECT_NEAR(r.d2, dot(pq, pq), 1e-14);
    // the feature: a vertex's barycentrics, an edge's zero one, the interior's three positive
    const double bary[3] = {1 - s - t, s, t};
    // the weights it returns are those barycentrics (the self-contact rows spread the force by them)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.w[k], bary[k], 1e-9) << "trial " << trial;
    EXPECT_NEAR(r.w[0] + r.w[1] + r.w[2], 1, 1e-14);
    switch (r.feature) {
      case TriangleFeature::VertexA: EXPECT_NEAR(bary[0], 1, 1e-12); break;
      case TriangleFeature::VertexB: EXPECT_NEAR(bary[1], 1, 1e-12); break;
      case TriangleFeature::VertexC: EXPECT_NEAR(bary[2], 1, 1e-12); break;
      case TriangleFeature::EdgeAB: EXPECT_NEAR(bary[2], 0, 1e-12); break;
      case TriangleFeature::EdgeBC: EXPECT_NEAR(bary[0], 0, 1e-12); break;
      case TriangleFeature::EdgeCA: EXPECT_NEAR(bary[1], 0, 1e-12); break;
      case TriangleFeature::Face:
        EXPECT_GT(std::min({bary[0], bary[1], bary[2]}), -1e-12);
        break;
    }
    if (trial % 20 == 0) {
      const int n = 300;
      double best = INFINITY;
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
          double d2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double x = a[k] + e1[k] * i / n + e2[k] * j / n - p[k];
            d2 += x * x;
          }
          best = std::min(best, d2);
        }
      EXPECT_LE(r.d2, best + 1e-12);
      EXPECT_NEAR(std::sqrt(r.d2), std::sqrt(best), 0.02);  // the grid's spacing
    }
  }
  for (int f = 0; f < 7; ++f) EXPECT_GT(seen[f], 3) << "feature " << f << " never met";
}
