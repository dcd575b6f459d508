#pragma once
// Signed distances of rigid obstacles (positive outside, negative inside) and their gradients: the
// gap function of a unilateral contact row g(p) >= 0 and its row H = dg/dp (engine/constraints/
// contact.cpp). Fixed-size, allocation-free, no knowledge of scenes. Each shape is given in its own
// frame: q = R (p - c), R's rows the shape's axes in world coordinates.
#include <algorithm>
#include <cmath>

namespace tendril::kernels {

/// Mesh: a closed triangle surface, whose distance needs a BVH and is the engine's
/// (engine/constraints/mesh_obstacle.hpp); signed_distance below returns +inf for it.
enum class ObstacleShape : signed char { Plane, Sphere, Box, Cylinder, Mesh };

/// One rigid obstacle. Plane: the point c and the unit normal n (pointing out of the solid half
/// space; R unused). Sphere: centre c, radius. Box: centre c, axes R, half sizes half[0..2].
/// Cylinder: centre c, axes R (its axis is R's third row), radius, half[2] the half height.
struct ObstacleGeometry {
  ObstacleShape shape = ObstacleShape::Plane;
  double c[3] = {0, 0, 0};
  double n[3] = {0, 0, 1};
  double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double half[3] = {0, 0, 0};
  double radius = 0;
};

namespace detail {
inline void to_local(const ObstacleGeometry& o, const double* p, double* q) {
  const double d[3] = {p[0] - o.c[0], p[1] - o.c[1], p[2] - o.c[2]};
  for (int i = 0; i < 3; ++i) q[i] = o.r[3 * i] * d[0] + o.r[3 * i + 1] * d[1] + o.r[3 * i + 2] * d[2];
}
inline void to_world(const ObstacleGeometry& o, const double* gl, double* g) {
  for (int j = 0; j < 3; ++j) g[j] = o.r[j] * gl[0] + o.r[3 + j] * gl[1] + o.r[6 + j] * gl[2];
}
}  // namespace detail

/// The signed distance of point p (world) to the obstacle's surface; g receives its gradient, a
/// unit vector pointing away from the obstacle (the direction a contact force pushes). Exact
/// Euclidean distance outside every shape; inside a box or a cylinder, the distance to the nearest
/// face (its gradient that face's normal), so g is discontinuous only on the inner medial surfaces,
/// which a body in contact does not reach. At a sphere's centre or on a cylinder's axis, where the
/// direction is undefined, g is a fixed unit vector.
inline double signed_distance(const ObstacleGeometry& o, const double* p, double* g) {
  switch (o.shape) {
    case ObstacleShape::Plane: {
      g[0] = o.n[0], g[1] = o.n[1], g[2] = o.n[2];
      return o.n[0] * (p[0] - o.c[0]) + o.n[1] * (p[1] - o.c[1]) + o.n[2] * (p[2] - o.c[2]);
    }
    case ObstacleShape::Sphere: {
      const double d[3] = {p[0] - o.c[0], p[1] - o.c[1], p[2] - o.c[2]};
      const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (r > 0)
        g[0] = d[0] / r, g[1] = d[1] / r, g[2] = d[2] / r;
      else
        g[0] = 0, g[1] = 0, g[2] = 1;
      return r - o.radius;
    }
    case ObstacleShape::Box: {
      double q[3], gl[3] = {0, 0, 0};
      detail::to_local(o, p, q);
      double out[3], out2 = 0;
      for (int i = 0; i < 3; ++i) {
        const double e = std::abs(q[i]) - o.half[i];
        out[i] = e > 0 ? std::copysign(e, q[i]) : 0.0;
        out2 += out[i] * out[i];
      }
      double phi;
      if (out2 > 0) {
        phi = std::sqrt(out2);
        for (int i = 0; i < 3; ++i) gl[i] = out[i] / phi;
      } else {
        int best = 0;
        phi = std::abs(q[0]) - o.half[0];
        for (int i = 1; i < 3; ++i)
          if (std::abs(q[i]) - o.half[i] > phi) phi = std::abs(q[i]) - o.half[i], best = i;
        gl[best] = q[best] < 0 ? -1.0 : 1.0;
      }
      detail::to_world(o, gl, g);
      return phi;
    }
    case ObstacleShape::Cylinder: {
      double q[3], gl[3] = {0, 0, 0};
      detail::to_local(o, p, q);
      const double rho = std::sqrt(q[0] * q[0] + q[1] * q[1]);
      const double ux = rho > 0 ? q[0] / rho : 1.0, uy = rho > 0 ? q[1] / rho : 0.0;
      const double sz = q[2] < 0 ? -1.0 : 1.0;
      const double a = rho - o.radius, b = std::abs(q[2]) - o.half[2];
      double phi;
      if (a > 0 || b > 0) {
        const double ap = std::max(a, 0.0), bp = std::max(b, 0.0);
        phi = std::hypot(ap, bp);
        if (phi > 0)
          gl[0] = ap / phi * ux, gl[1] = ap / phi * uy, gl[2] = bp / phi * sz;
        else
          gl[0] = ux, gl[1] = uy;  // on the surface to within underflow
      } else if (a > b) {
        phi = a;
        gl[0] = ux, gl[1] = uy;
      } else {
        phi = b;
        gl[2] = sz;
      }
      detail::to_world(o, gl, g);
      return phi;
    }
    case ObstacleShape::Mesh: break;
  }
  g[0] = g[1] = g[2] = 0;
  return INFINITY;
}

}  // namespace tendril::kernels
