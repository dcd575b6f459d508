#pragma once
// Element rotation extraction for the corotational formulation.
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tendril::kernels {

enum class RotationMethod { Polar, Large };

/// Rotation part of the polar decomposition F = R S, a proper rotation (det R = +1) even for
/// inverted or flat elements: scaled Newton iteration for well-conditioned F, SVD with the
/// sign of the smallest singular direction flipped otherwise (the closest rotation to F).
Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& f);

/// SOFA's "large" rotation: an orthonormal frame built from the element edges (x along
/// x1 - x0, z normal to the face (x0, x1, x2), y = z cross x), so R = frame(x) frame(X)^T.
/// rest_frame_t is frame(X)^T, precomputed. x: 3x4 current node positions.
Eigen::Matrix3d edge_frame(const Eigen::Matrix<double, 3, 4>& x);
/// The same, written out in scalars (inlined in the rotation loop: one reciprocal square root
/// per axis, no calls).
inline Eigen::Matrix3d large_rotation(const Eigen::Matrix<double, 3, 4>& x,
                                      const Eigen::Matrix3d& rest_frame_t) {
  // ez is along a x b whether or not a is normalized first: the two square roots are independent
  double ex0 = x(0, 1) - x(0, 0), ex1 = x(1, 1) - x(1, 0), ex2 = x(2, 1) - x(2, 0);
  const double b0 = x(0, 2) - x(0, 0), b1 = x(1, 2) - x(1, 0), b2 = x(2, 2) - x(2, 0);
  double ez0 = ex1 * b2 - ex2 * b1, ez1 = ex2 * b0 - ex0 * b2, ez2 = ex0 * b1 - ex1 * b0;
  const double nx = std::sqrt(ex0 * ex0 + ex1 * ex1 + ex2 * ex2);
  const double nz = std::sqrt(ez0 * ez0 + ez1 * ez1 + ez2 * ez2);
  const double sx = 1.0 / nx, sz = 1.0 / nz;
  ex0 *= sx, ex1 *= sx, ex2 *= sx;
  ez0 *= sz, ez1 *= sz, ez2 *= sz;
  const double ey0 = ez1 * ex2 - ez2 * ex1, ey1 = ez2 * ex0 - ez0 * ex2, ey2 = ez0 * ex1 - ez1 * ex0;
  Eigen::Matrix3d frame;
  frame << ex0, ey0, ez0, ex1, ey1, ez1, ex2, ey2, ez2;
  return frame * rest_frame_t;
}

}  // namespace tendril::kernels
