#pragma once
// Linear tetrahedron kernels (thesis appendix A.2), fixed size, no knowledge of scenes.
//
// Shape-function gradients g_i (constant per element) come from the rest shape:
//   Dm = [X1-X0, X2-X0, X3-X0],  rows of Dm^-1 are g_1, g_2, g_3,  g_0 = -(g_1 + g_2 + g_3).
// Deformation gradient F = sum_i x_i g_i^T.  Corotational strain eps = sym(R^T F) - I,
// linear strain eps = sym(F) - I (R = I). Stress sigma = lambda tr(eps) I + 2 mu eps.
// Internal force on node i: f_i = V R sigma g_i  (= R K0 (R^T x - X), since sum_i X_i g_i^T = I).
// Rest stiffness block K0_ij = V [lambda g_i g_j^T + mu g_j g_i^T + mu (g_i . g_j) I], so the
// corotational tangent block R K0_ij R^T is the same formula with r_i = R g_i in place of g_i:
// the four gradients and the Lame pair are the whole precomputed rest stiffness (V B^T C B).
// The tangent leaves out the derivative of R (the usual corotational approximation).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace tendril::kernels {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// Lame parameters (lambda, mu) from Young's modulus and Poisson ratio.
inline Eigen::Vector2d lame(double young, double poisson) {
  return {young * poisson / ((1 + poisson) * (1 - 2 * poisson)), young / (2 * (1 + poisson))};
}

/// Signed volume of the tetrahedron (x0, x1, x2, x3): det([x1-x0, x2-x0, x3-x0]) / 6.
inline double tet_volume(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3) {
  return (x1 - x0).dot((x2 - x0).cross(x3 - x0)) / 6.0;
}

/// Rest data of one element: inv_dm = Dm^-1 (rows g_1..g_3) and the (signed) volume.
inline void tet_rest_data(const Vec3& x0, const Vec3& x1, const Vec3& x2, const Vec3& x3,
                          Mat3& inv_dm, double& volume) {
  Mat3 dm;
  dm << x1 - x0, x2 - x0, x3 - x0;
  inv_dm = dm.inverse();
  volume = dm.determinant() / 6.0;
}

/// The four gradients as columns of a 3x4 matrix from inv_dm (row-major 9 doubles).
inline Eigen::Matrix<double, 3, 4> tet_gradients(const double* inv_dm) {
  Eigen::Matrix<double, 3, 4> g;
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 3; ++c) g(c, i + 1) = inv_dm[3 * i + c];
  g.col(0) = -(g.col(1) + g.col(2) + g.col(3));
  return g;
}

/// Deformation gradient F = sum_i x_i g_i^T.
inline Mat3 deformation_gradient(const Eigen::Matrix<double, 3, 4>& x,
                                 const Eigen::Matrix<double, 3, 4>& g) {
  return x * g.transpose();
}

/// Displacement gradient H = sum_i u_i g_i^T, so F = I + H. Working from displacements (not
/// positions) keeps the strain's full relative precision however far the body is from the origin.
inline Mat3 displacement_gradient(const Eigen::Matrix<double, 3, 4>& u, const Eigen::Matrix<double, 3, 4>& g) {
  return u * g.transpose();
}

/// Corotated strain sym(R^T (I + H)) - I, with R^T - I formed first to limit cancellation.
inline Mat3 corotated_strain_from_h(const Mat3& r, const Mat3& h) {
  const Mat3 a = (r.transpose() - Mat3::Identity()) + r.transpose() * h;
  return 0.5 * (a + a.transpose());
}

/// Small-strain stress in the element's rotated frame: eps = sym(R^T F) - I.
inline Mat3 corotated_stress(const Mat3& r, const Mat3& f, double lambda, double mu) {
  Mat3 a = r.transpose() * f;
  Mat3 eps = 0.5 * (a + a.transpose()) - Mat3::Identity();
  return lambda * eps.trace() * Mat3::Identity() + 2 * mu * eps;
}

/// Element internal forces f (3x4, column i = force on node i) = V R sigma g_i.
inline Eigen::Matrix<double, 3, 4> element_forces(const Mat3& r, const Mat3& sigma, double volume,
                                                  const Eigen::Matrix<double, 3, 4>& g) {
  return (volume * (r * sigma)) * g;
}

/// Tangent block K_ij = V [lambda r_i r_j^T + mu r_j r_i^T + mu (r_i . r_j) I], r = R g.
inline Mat3 tangent_block(const Vec3& ri, const Vec3& rj, double volume, double lambda, double mu) {
  Mat3 k = (volume * lambda) * (ri * rj.transpose()) + (volume * mu) * (rj * ri.transpose());
  k.diagonal().array() += volume * mu * ri.dot(rj);
  return k;
}

/// Number of unique entries of a symmetric 12x12 element matrix (upper triangle).
inline constexpr int kTetEntries = 78;

/// Writes the 78 upper-triangle entries of the element tangent, in the order used by the
/// scatter map: node pairs (i <= j) in row-major order; within a diagonal block (a <= b),
/// within an off-diagonal block all 9 (a, b).
inline void tangent_entries(const Eigen::Matrix<double, 3, 4>& rg, double volume, double lambda,
                            double mu, double* out) {
  int k = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i; j < 4; ++j) {
      const Mat3 b = tangent_block(rg.col(i), rg.col(j), volume, lambda, mu);
      if (i == j) {
        for (int a = 0; a < 3; ++a)
          for (int c = a; c < 3; ++c) out[k++] = b(a, c);
      } else {
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) out[k++] = b(a, c);
      }
    }
  }
}

/// (node_i, axis_a, node_j, axis_b) of entry k of tangent_entries, for building the scatter map.
struct EntryIndex {
  int i, a, j, b;
};
inline EntryIndex tangent_entry_index(int k) {
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j)
      if (i == j) {
        for (int a = 0; a < 3; ++a)
          for (int c = a; c < 3; ++c)
            if (k-- == 0) return {i, a, j, c};
      } else {
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c)
            if (k-- == 0) return {i, a, j, c};
      }
  return {-1, -1, -1, -1};
}

}  // namespace tendril::kernels
