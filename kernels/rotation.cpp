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

// Cofactor matrix of a (= det(a) a^-T).
inline Eigen::Matrix3d cofactor(const Eigen::Matrix3d& a) {
  Eigen::Matrix3d c;
  c(0, 0) = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
  c(0, 1) = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2);
  c(0, 2) = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  c(1, 0) = a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2);
  c(1, 1) = a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0);
  c(1, 2) = a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1);
  c(2, 0) = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  c(2, 1) = a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2);
  c(2, 2) = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  return c;
}

}  // namespace

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& f) {
  // Newton's iteration R <- (g R + (g R)^-T) / 2 converges quadratically to the orthogonal
  // polar factor when det F > 0; Higham's Frobenius scaling g keeps it fast for stretched F
  // and is dropped once R is nearly orthogonal. Quadratic convergence means a change below
  // 1e-8 leaves an error near 1e-16, so the loop stops there without a confirming pass.
  const double fro2 = f.squaredNorm();
  const double det = f.determinant();
  if (!(fro2 > 0) || !std::isfinite(fro2) || det <= 1e-6 * fro2 * std::sqrt(fro2)) return closest_rotation_svd(f);
  Eigen::Matrix3d r = f;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Matrix3d c = cofactor(r);
    const double d = r.row(0).dot(c.row(0));
    Eigen::Matrix3d next;
    const double off = std::abs(d - 1);
    if (off > 1e-3) {
      const double g = std::sqrt(std::sqrt(c.squaredNorm() / (d * d * r.squaredNorm())));
      next = 0.5 * (g * r + c / (g * d));
    } else {
      next = 0.5 * (r + c / d);
    }
    const double change = (next - r).squaredNorm();
    r = next;
    if (change < 1e-16) break;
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
