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
// The elastic tangent R K0 R^T leaves out the derivative of R (the usual corotational
// approximation). With the polar rotation the element is hyperelastic, Psi(F) = mu |S - I|^2 +
// lambda/2 tr(S - I)^2 with F = R S, and its exact Hessian adds the rotational (geometric)
// stiffness of rotational_stiffness below: K_ij += -V [r_i]x N [r_j]x ("consistent" tangent).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>

#include "kernels/material.hpp"

namespace tendril::kernels {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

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
  return linear_stress(eps, lambda, mu);
}

/// Element internal forces f (3x4, column i = force on node i) = V R sigma g_i.
inline Eigen::Matrix<double, 3, 4> element_forces(const Mat3& r, const Mat3& sigma, double volume,
                                                  const Eigen::Matrix<double, 3, 4>& g) {
  return (volume * (r * sigma)) * g;
}

/// Tangent block K_ij = V [lambda r_i r_j^T + mu r_j r_i^T + mu (r_i . r_j) I], r = R g.
inline Mat3 tangent_block(const Vec3& ri, const Vec3& rj, double volume, double lambda, double mu) {
  return linear_stiffness_block(ri, rj, volume, lambda, mu);
}

/// Skew matrix [v]x with [v]x w = v x w.
inline Mat3 cross_matrix(const Vec3& v) {
  Mat3 c;
  c << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return c;
}

/// The rotational stiffness N (3x3 symmetric, in the current frame) of a polar-corotational
/// element: the part of the Hessian of Psi(F) = mu |S - I|^2 + lambda/2 tr(S - I)^2 that comes
/// from dR/dF. Derivation: with F = R S, R^T dR = [w]x where (tr(S) I - S) w = axial(R^T dF -
/// dF^T R) (McAdams et al. 2011). dP = elastic part + 2 mu R skew(R^T dF) + (lambda tr(S - I) -
/// 2 mu) dR, and both extra terms act only on the infinitesimal rotations R [b]x, where they
/// reduce to the 3x3 matrix N_0 = M^-1 ((lambda + mu) tr(eps) I - mu eps) with eps = S - I and
/// M = tr(S) I - S (M and eps commute; the 2 mu terms cancel exactly, so N_0 keeps its relative
/// precision near rest, where it vanishes). Returned rotated: N = R N_0 R^T. Eigenvalues of N_0
/// are (lambda tr(eps) + mu (eps_j + eps_k)) / (2 + eps_j + eps_k): negative under compression.
/// `project`: clamp them at 0 (the element Hessian is then positive semi-definite; an element
/// crushed to eps_j + eps_k <= -2, where M is singular, gets no rotational stiffness).
/// r: the polar rotation of F = I + h; eps: the corotated strain sym(R^T F) - I.
inline Mat3 rotational_stiffness(const Mat3& r, const Mat3& eps, double lambda, double mu, bool project) {
  const double tr = eps.trace();
  const Mat3 a = linear_rotation_numerator(eps, lambda, mu);
  Mat3 mm = -eps;
  mm.diagonal().array() += 2 + tr;
  Mat3 n0;
  // sufficient test for a positive semi-definite numerator (no eigen-decomposition): every
  // eigenvalue of a is at least (lambda + mu) tr - mu |eps|_F; and M is then definite too
  const double en = eps.norm();
  if (!project || (linear_rotation_numerator_bound(tr, en, lambda, mu) >= 0 && en < 1)) {
    n0 = mm.inverse() * a;
    n0 = 0.5 * (n0 + n0.transpose());
  } else {
    Eigen::SelfAdjointEigenSolver<Mat3> es;
    es.computeDirect(eps);
    const Vec3 e = es.eigenvalues();
    Vec3 d;
    for (int i = 0; i < 3; ++i) {
      const double jk = tr - e(i);
      const double m = 2 + jk, num = linear_rotation_numerator_eigenvalue(tr, jk, lambda, mu);
      d(i) = m > 0 && num > 0 ? num / m : 0.0;
    }
    n0 = es.eigenvectors() * d.asDiagonal() * es.eigenvectors().transpose();
  }
  return r * n0 * r.transpose();
}

/// Rotational stiffness block -V [r_i]x N [r_j]x (r = R g, N from rotational_stiffness).
inline Mat3 rotational_block(const Vec3& ri, const Vec3& rj, double volume, const Mat3& n) {
  return -volume * (cross_matrix(ri) * n * cross_matrix(rj));
}

/// The exact Jacobian d f / d x (12 x 12, node-major xyz; f = V R sigma g_i, the element_forces
/// of the corotated stress) with SOFA's `large` rotation R = frame(x) rest_frame_t, whose frame is
/// built from the edges a = x1 - x0, b = x2 - x0 (ex = a / |a|, ez = a x b / |a x b|, ey = ez x ex).
/// df = V (dR sigma + R dsigma) g with dsigma = C : sym(dR^T F + R^T dF). Not symmetric: the large
/// forces are not the gradient of an energy. x: current positions. Never assembled: the matrix
/// that is factored for method large is the polar Hessian (its symmetric part was measured slower
/// to converge on the Trunk and the PneuNet at 150 kPa, docs/nonlinear.md). The exact Jacobian
/// enters the exact Newton step of method large through its element defects against that Hessian
/// (kernels::large_jacobian_defects). LargeFrame::derivative is its product with a motion v of
/// the four nodes (3 x 4): the directional derivative of the element's large forces.
/// The state of SOFA's large frame at positions x that its derivatives need, computed once per
/// element: derivative(v) is the directional derivative of the element's large forces.
struct LargeFrame {
  Vec3 a, b, ex, ez;
  double na = 0, nc = 0;
  Mat3 r, f, sigma, rest_frame_t;
  Eigen::Matrix<double, 3, 4> g;
  double volume = 0, lambda = 0, mu = 0;

  LargeFrame(const Eigen::Matrix<double, 3, 4>& x, const Mat3& rest_frame_t_, const Eigen::Matrix<double, 3, 4>& g_,
             double volume_, double lambda_, double mu_)
      : rest_frame_t(rest_frame_t_), g(g_), volume(volume_), lambda(lambda_), mu(mu_) {
    a = x.col(1) - x.col(0);
    b = x.col(2) - x.col(0);
    na = a.norm();
    ex = a / na;
    const Vec3 c = a.cross(b);
    nc = c.norm();
    ez = c / nc;
    Mat3 frame;
    frame << ex, ez.cross(ex), ez;
    r = frame * rest_frame_t;
    f = x * g.transpose();  // F = sum x_i g_i^T
    const Mat3 rtf = r.transpose() * f;
    sigma = linear_stress(Mat3(0.5 * (rtf + rtf.transpose()) - Mat3::Identity()), lambda, mu);
  }

  Eigen::Matrix<double, 3, 4> derivative(const Eigen::Matrix<double, 3, 4>& v) const {
    // the edge variations of the motion v, and the frame's
    const Vec3 da = v.col(1) - v.col(0), db = v.col(2) - v.col(0);
    const Vec3 dex = (da - ex * ex.dot(da)) / na;
    const Vec3 dc = da.cross(b) + a.cross(db);
    const Vec3 dez = (dc - ez * ez.dot(dc)) / nc;
    const Vec3 dey = dez.cross(ex) + ez.cross(dex);
    Mat3 dframe;
    dframe << dex, dey, dez;
    const Mat3 dr = dframe * rest_frame_t;
    const Mat3 df = v * g.transpose();
    const Mat3 drtf = dr.transpose() * f + r.transpose() * df;
    const Mat3 dsigma = linear_stress(Mat3(0.5 * (drtf + drtf.transpose())), lambda, mu);
    return (volume * (dr * sigma + r * dsigma)) * g;
  }
};

/// The whole 12 x 12 Jacobian, column by column of the frame's derivative (node-major xyz).
inline Eigen::Matrix<double, 12, 12> large_force_jacobian(const Eigen::Matrix<double, 3, 4>& x,
                                                         const Mat3& rest_frame_t,
                                                         const Eigen::Matrix<double, 3, 4>& g, double volume,
                                                         double lambda, double mu) {
  const LargeFrame lf(x, rest_frame_t, g, volume, lambda, mu);
  Eigen::Matrix<double, 12, 12> jac;
  for (int col = 0; col < 12; ++col) {
    Eigen::Matrix<double, 3, 4> v = Eigen::Matrix<double, 3, 4>::Zero();
    v(col % 3, col / 3) = 1;
    const Eigen::Matrix<double, 3, 4> dfe = lf.derivative(v);
    jac.col(col) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(dfe.data());
  }
  return jac;
}

/// Number of unique entries of a symmetric 12x12 element matrix (upper triangle).
inline constexpr int kTetEntries = 78;

/// Writes the 78 upper-triangle entries of the element tangent, in the order used by the
/// scatter map: node pairs (i <= j) in row-major order; within a diagonal block (a <= b),
/// within an off-diagonal block all 9 (a, b).
/// `rot_n` (not null): the consistent tangent, adding rotational_block with that N.
inline void tangent_entries(const Eigen::Matrix<double, 3, 4>& rg, double volume, double lambda,
                            double mu, double* out, const Mat3* rot_n = nullptr) {
  // the rotational blocks -V [r_i]x (N [r_j]x): the four products N [r_j]x once, then a cross
  // product of r_i with each of their columns
  Mat3 nr[4];
  if (rot_n)
    for (int j = 0; j < 4; ++j) nr[j] = (-volume) * (*rot_n * cross_matrix(rg.col(j)));
  int k = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i; j < 4; ++j) {
      Mat3 b = tangent_block(rg.col(i), rg.col(j), volume, lambda, mu);
      if (rot_n)
        for (int c = 0; c < 3; ++c) b.col(c) += rg.col(i).cross(nr[j].col(c));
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
