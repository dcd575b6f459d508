#pragma once
// Element rotation extraction for the corotational formulation.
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
inline Eigen::Matrix3d large_rotation(const Eigen::Matrix<double, 3, 4>& x,
                                      const Eigen::Matrix3d& rest_frame_t) {
  return edge_frame(x) * rest_frame_t;
}

}  // namespace tendril::kernels
