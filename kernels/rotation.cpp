#include "kernels/rotation.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace tendril::kernels {

namespace {

Eigen::Matrix3d closest_rotation_svd(const Eigen::Matrix3d& f) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(f, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0) u.col(2) = -u.col(2);
  return u * v.transpose();
}

Eigen::Matrix3d inverse_transpose(const Eigen::Matrix3d& a, double det) {
  Eigen::Matrix3d c;  // cofactor matrix = det * A^-T
  c(0, 0) = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
  c(0, 1) = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2);
  c(0, 2) = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  c(1, 0) = a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2);
  c(1, 1) = a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0);
  c(1, 2) = a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1);
  c(2, 0) = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  c(2, 1) = a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2);
  c(2, 2) = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  return c / det;
}

}  // namespace

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& f) {
  // Newton's iteration R <- (g R + (g R)^-T) / 2 converges quadratically to the orthogonal
  // polar factor when det F > 0; the Frobenius scaling g keeps it fast for stretched F.
  const double fro = f.norm();
  const double det = f.determinant();
  if (!(fro > 0) || !std::isfinite(fro) || det <= 1e-6 * fro * fro * fro)
    return closest_rotation_svd(f);
  Eigen::Matrix3d r = f;
  double d = det;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Matrix3d rit = inverse_transpose(r, d);
    const double g = std::sqrt(rit.norm() / r.norm());
    const Eigen::Matrix3d next = 0.5 * (g * r + rit / g);
    const double change = (next - r).squaredNorm();
    r = next;
    if (change < 1e-26) break;
    d = r.determinant();
  }
  return r;
}

Eigen::Matrix3d edge_frame(const Eigen::Matrix<double, 3, 4>& x) {
  const Eigen::Vector3d ex = (x.col(1) - x.col(0)).normalized();
  const Eigen::Vector3d ez = ex.cross(x.col(2) - x.col(0)).normalized();
  const Eigen::Vector3d ey = ez.cross(ex);
  Eigen::Matrix3d frame;
  frame << ex, ey, ez;
  return frame;
}

}  // namespace tendril::kernels
