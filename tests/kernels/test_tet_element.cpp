// Element kernels against invariants (rigid motion, objectivity) and finite differences.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <random>

#include "kernels/rotation.hpp"
#include "kernels/tet_element.hpp"

using namespace tendril::kernels;
using Mat34 = Eigen::Matrix<double, 3, 4>;

namespace {

struct Element {
  Mat34 rest;
  Mat3 inv_dm;
  double volume;
  double lambda, mu;
  Mat34 g;
};

Element make_element() {
  Element e;
  e.rest << 0, 1.1, 0.1, 0.2,  //
      0, 0.05, 0.9, 0.1,       //
      0, 0.1, 0.05, 1.2;
  tet_rest_data(e.rest.col(0), e.rest.col(1), e.rest.col(2), e.rest.col(3), e.inv_dm, e.volume);
  const Eigen::Vector2d l = lame(1000.0, 0.3);
  e.lambda = l[0];
  e.mu = l[1];
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rm = e.inv_dm;
  e.g = tet_gradients(rm.data());
  return e;
}

Mat34 forces(const Element& e, const Mat34& x, RotationMethod method, bool corotational) {
  const Mat3 f = deformation_gradient(x, e.g);
  Mat3 r = Mat3::Identity();
  if (corotational) r = method == RotationMethod::Polar ? polar_rotation(f) : large_rotation(x, edge_frame(e.rest).transpose());
  return element_forces(r, corotated_stress(r, f, e.lambda, e.mu), e.volume, e.g);
}

Eigen::Matrix<double, 12, 12> tangent(const Element& e, const Mat3& r) {
  Eigen::Matrix<double, 12, 12> k;
  const Mat34 rg = r * e.g;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) k.block<3, 3>(3 * i, 3 * j) = tangent_block(rg.col(i), rg.col(j), e.volume, e.lambda, e.mu);
  return k;
}

// Central finite differences (h = 1e-6) of the element forces at x: d f / d x (12 x 12).
Eigen::Matrix<double, 12, 12> fd_tangent(const Element& e, const Mat34& x, RotationMethod m, bool corotational = true) {
  const double h = 1e-6;
  Eigen::Matrix<double, 12, 12> fd;
  for (int c = 0; c < 12; ++c) {
    Mat34 xp = x, xm = x;
    xp.data()[c] += h;
    xm.data()[c] -= h;
    const Mat34 df = (forces(e, xp, m, corotational) - forces(e, xm, m, corotational)) / (2 * h);
    fd.col(c) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(df.data());
  }
  return fd;
}

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

}  // namespace

// Reference: a rigid motion produces no strain, so both rotation methods give zero force.
TEST(TetElement, RigidMotionGivesZeroForce) {
  std::mt19937 rng(1);
  const Element e = make_element();
  for (RotationMethod m : {RotationMethod::Polar, RotationMethod::Large})
    for (int k = 0; k < 20; ++k) {
      const Mat3 q = random_rotation(rng);
      Mat34 x = q * e.rest;
      x.colwise() += Vec3(3, -2, 5);
      EXPECT_LT(forces(e, x, m, true).norm(), 1e-10 * e.volume * e.mu) << "method " << int(m);
    }
}

// Reference: objectivity. Rotating a deformed element rotates its forces: f(Q x) = Q f(x).
TEST(TetElement, ForcesAreObjective) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  const Element e = make_element();
  Mat34 x = e.rest;
  for (int i = 0; i < 12; ++i) x.data()[i] += u(rng);
  for (RotationMethod m : {RotationMethod::Polar, RotationMethod::Large}) {
    const Mat34 f0 = forces(e, x, m, true);
    for (int k = 0; k < 10; ++k) {
      const Mat3 q = random_rotation(rng);
      EXPECT_LT((forces(e, q * x, m, true) - q * f0).norm(), 1e-10 * f0.norm());
    }
  }
}

// Reference: central finite differences of the forces. At the rest shape (any rigid
// rotation of it) the stress vanishes, so the omitted dR/dx term is zero and the corotational
// tangent R K0 R^T must equal the exact derivative. The linear formulation is exact everywhere.
TEST(TetElement, TangentMatchesFiniteDifferencesWhereRotationDerivativeVanishes) {
  std::mt19937 rng(3);
  const Element e = make_element();
  const Mat3 q = random_rotation(rng);
  const Mat34 x0 = q * e.rest;
  for (RotationMethod m : {RotationMethod::Polar, RotationMethod::Large}) {
    const Eigen::Matrix<double, 12, 12> fd = fd_tangent(e, x0, m);
    const Eigen::Matrix<double, 12, 12> k = tangent(e, q);
    EXPECT_LT((fd - k).norm(), 1e-6 * k.norm()) << "method " << int(m);
  }
  // linear formulation at an arbitrary deformed state
  Mat34 x = e.rest;
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int i = 0; i < 12; ++i) x.data()[i] += u(rng);
  const Eigen::Matrix<double, 12, 12> fd = fd_tangent(e, x, RotationMethod::Polar, false);
  EXPECT_LT((fd - tangent(e, Mat3::Identity())).norm(), 1e-7 * fd.norm());
}

// What the corotational tangent leaves out: away from rest the derivative of R multiplies a
// non-zero stress, so R K0 R^T differs from the exact derivative by a term of the order of
// the stress (here > 1% of K), while staying symmetric positive semi-definite.
TEST(TetElement, CorotationalTangentOmitsRotationDerivative) {
  std::mt19937 rng(4);
  const Element e = make_element();
  Mat34 x = random_rotation(rng) * e.rest;
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (int i = 0; i < 12; ++i) x.data()[i] += u(rng);
  const Eigen::Matrix<double, 12, 12> fd = fd_tangent(e, x, RotationMethod::Polar);
  const Eigen::Matrix<double, 12, 12> k = tangent(e, polar_rotation(deformation_gradient(x, e.g)));
  EXPECT_GT((fd - k).norm(), 1e-2 * k.norm());
  EXPECT_LT((k - k.transpose()).norm(), 1e-12 * k.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> es(k);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9 * es.eigenvalues().maxCoeff());
}

// Reference: the defining properties of the polar factor: R orthogonal with det +1 and
// R^T F symmetric positive definite when det F > 0; for inverted and flat F a proper rotation.
TEST(Rotation, PolarDecompositionProperties) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int k = 0; k < 200; ++k) {
    Mat3 f = random_rotation(rng) * (Mat3::Identity() + Mat3::NullaryExpr([&] { return u(rng); }));
    const Mat3 r = polar_rotation(f);
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    if (f.determinant() > 1e-3) {
      const Mat3 s = r.transpose() * f;
      EXPECT_LT((s - s.transpose()).norm(), 1e-10 * f.norm());
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(0.5 * (s + s.transpose())).eigenvalues().minCoeff(), 0);
    }
  }
  // inverted: a reflection of a rotation; flat: rank 2
  Mat3 inverted = random_rotation(rng) * Eigen::Vector3d(1, 1, -0.5).asDiagonal();
  Mat3 flat = random_rotation(rng) * Eigen::Vector3d(1.2, 0.8, 0).asDiagonal();
  for (const Mat3& f : {inverted, flat}) {
    const Mat3 r = polar_rotation(f);
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  }
  // rotation of a pure stretch is the rotation itself
  const Mat3 q = random_rotation(rng);
  EXPECT_LT((polar_rotation(q * Eigen::Vector3d(2, 0.5, 1.3).asDiagonal()) - q).norm(), 1e-12);
}

// Reference: the closed form of K0 = V B^T C B (thesis A.2) built with an explicit 6x12 B.
TEST(TetElement, RestStiffnessEqualsBtCB) {
  const Element e = make_element();
  Eigen::Matrix<double, 6, 12> b = Eigen::Matrix<double, 6, 12>::Zero();
  for (int i = 0; i < 4; ++i) {
    const Vec3 g = e.g.col(i);
    b(0, 3 * i) = g.x();
    b(1, 3 * i + 1) = g.y();
    b(2, 3 * i + 2) = g.z();
    b(3, 3 * i) = g.y(), b(3, 3 * i + 1) = g.x();
    b(4, 3 * i + 1) = g.z(), b(4, 3 * i + 2) = g.y();
    b(5, 3 * i) = g.z(), b(5, 3 * i + 2) = g.x();
  }
  Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
  c.topLeftCorner<3, 3>().setConstant(e.lambda);
  c.topLeftCorner<3, 3>().diagonal().array() += 2 * e.mu;
  c.bottomRightCorner<3, 3>().diagonal().setConstant(e.mu);
  const Eigen::Matrix<double, 12, 12> k0 = e.volume * b.transpose() * c * b;
  EXPECT_LT((k0 - tangent(e, Mat3::Identity())).norm(), 1e-12 * k0.norm());
  // the 78 packed entries follow tangent_entry_index
  double packed[kTetEntries];
  tangent_entries(e.g, e.volume, e.lambda, e.mu, packed);
  for (int k = 0; k < kTetEntries; ++k) {
    const EntryIndex ix = tangent_entry_index(k);
    EXPECT_DOUBLE_EQ(packed[k], k0(3 * ix.i + ix.a, 3 * ix.j + ix.b));
  }
}

namespace {

// The consistent tangent of one element at x: elastic blocks with the polar rotation of F plus the
// rotational blocks (unprojected when !project).
Eigen::Matrix<double, 12, 12> consistent_tangent(const Element& e, const Mat34& x, bool project) {
  const Mat3 h = deformation_gradient(x - e.rest, e.g);
  const Mat3 r = polar_rotation(Mat3::Identity() + h);
  const Mat3 n = rotational_stiffness(r, corotated_strain_from_h(r, h), e.lambda, e.mu, project);
  const Mat34 rg = r * e.g;
  Eigen::Matrix<double, 12, 12> k;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      k.block<3, 3>(3 * i, 3 * j) = tangent_block(rg.col(i), rg.col(j), e.volume, e.lambda, e.mu) +
                                    rotational_block(rg.col(i), rg.col(j), e.volume, n);
  return k;
}


}  // namespace

// Reference: central finite differences of the polar-corotational forces. The consistent tangent
// (unprojected) is their exact derivative, away from rest and on strongly rotated elements, under
// stretch and under compression; it is symmetric (the element is hyperelastic).
TEST(TetElement, ConsistentTangentMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  const Element e = make_element();
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  for (int trial = 0; trial < 20; ++trial) {
    Mat34 x = e.rest;
    for (int i = 0; i < 12; ++i) x.data()[i] += u(rng);
    if (trial % 4 == 1) x *= 0.7;  // compressed
    if (trial % 4 == 2) x *= 1.4;  // stretched
    x = random_rotation(rng) * x;
    if (deformation_gradient(x, e.g).determinant() <= 0.1) continue;
    const Eigen::Matrix<double, 12, 12> fd = fd_tangent(e, x, RotationMethod::Polar);
    const Eigen::Matrix<double, 12, 12> k = consistent_tangent(e, x, false);
    EXPECT_LT((fd - k).norm(), 1e-6 * k.norm()) << "trial " << trial;
    EXPECT_LT((k - k.transpose()).norm(), 1e-12 * k.norm());
  }
}

// Projection: the projected element tangent is positive semi-definite and equals the exact one
// wherever that is already semi-definite (a stretched element); under compression the exact one
// has negative eigenvalues that the projection removes.
TEST(TetElement, ProjectedConsistentTangentIsSemiDefinite) {
  std::mt19937 rng(12);
  const Element e = make_element();
  const Mat3 q = random_rotation(rng);
  const Mat34 compressed = q * (0.6 * e.rest), stretched = q * (1.3 * e.rest);
  const auto kc = consistent_tangent(e, compressed, false), kcp = consistent_tangent(e, compressed, true);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> exact(kc), proj(kcp);
  EXPECT_LT(exact.eigenvalues().minCoeff(), -1e-3 * exact.eigenvalues().maxCoeff());
  EXPECT_GT(proj.eigenvalues().minCoeff(), -1e-10 * proj.eigenvalues().maxCoeff());
  const auto ks = consistent_tangent(e, stretched, false), ksp = consistent_tangent(e, stretched, true);
  EXPECT_LT((ks - ksp).norm(), 1e-12 * ks.norm());
}

// Reference: central finite differences of SOFA's large-rotation forces. large_force_jacobian is
// their exact derivative; it is not symmetric away from rest (the large forces have no energy).
TEST(TetElement, LargeForceJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(13);
  const Element e = make_element();
  const Mat3 rest_frame_t = edge_frame(e.rest).transpose();
  std::uniform_real_distribution<double> u(-0.25, 0.25);
  for (int trial = 0; trial < 10; ++trial) {
    Mat34 x = e.rest;
    for (int i = 0; i < 12; ++i) x.data()[i] += u(rng);
    x = random_rotation(rng) * x;
    if (deformation_gradient(x, e.g).determinant() <= 0.1) continue;
    const Eigen::Matrix<double, 12, 12> fd = fd_tangent(e, x, RotationMethod::Large);
    const Eigen::Matrix<double, 12, 12> j = large_force_jacobian(x, rest_frame_t, e.g, e.volume, e.lambda, e.mu);
    EXPECT_LT((fd - j).norm(), 1e-6 * j.norm()) << "trial " << trial;
    EXPECT_GT((j - j.transpose()).norm(), 1e-3 * j.norm());
  }
}
