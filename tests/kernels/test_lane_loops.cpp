// The lane-grouped element loops (four elements per SIMD lane group) against one-element
// references: the rotation stage (large method) against large_rotation, the internal forces
// against element_forces summed per node, on counts that leave partial lane groups; and the same
// bits serially and in parallel.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "kernels/assemble.hpp"
#include "kernels/rotation.hpp"
#include "kernels/tet_element.hpp"

using namespace tendril::kernels;

namespace {

struct Mesh {
  std::vector<double> rest, u, frame_t;
  std::vector<int32_t> tets;
  ElementArrays el;
};

// n_tets random tetrahedra over 60 random nodes, displaced by a random field of size 0.3.
Mesh random_mesh(int32_t n_tets, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::uniform_int_distribution<int32_t> node(0, 59);
  Mesh m;
  for (int i = 0; i < 180; ++i) m.rest.push_back(unit(rng)), m.u.push_back(0.3 * unit(rng));
  for (int32_t e = 0; e < n_tets; ++e) {
    int32_t v[4];
    do {
      for (auto& k : v) k = node(rng);
    } while (v[0] == v[1] || v[0] == v[2] || v[0] == v[3] || v[1] == v[2] || v[1] == v[3] || v[2] == v[3]);
    m.tets.insert(m.tets.end(), v, v + 4);
    Eigen::Matrix<double, 3, 4> x;
    for (int k = 0; k < 4; ++k) x.col(k) = Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * v[k]]);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> ft = edge_frame(x).transpose();
    m.frame_t.insert(m.frame_t.end(), ft.data(), ft.data() + 9);
  }
  m.el.n_tets = n_tets;
  m.el.tets = m.tets.data();
  m.el.rest = m.rest.data();
  m.el.rest_frame_t = m.frame_t.data();
  return m;
}

// Rest data (inverse edge matrices, volumes, Lame parameters) for the random mesh.
struct RestData {
  std::vector<double> inv_dm, volume, lambda, mu;
};
RestData rest_data(Mesh& m) {
  RestData d;
  for (int32_t e = 0; e < m.el.n_tets; ++e) {
    Eigen::Vector3d x[4];
    for (int k = 0; k < 4; ++k) x[k] = Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * m.tets[4 * e + k]]);
    Mat3 inv;
    double vol;
    tet_rest_data(x[0], x[1], x[2], x[3], inv, vol);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> rm = inv;
    d.inv_dm.insert(d.inv_dm.end(), rm.data(), rm.data() + 9);
    d.volume.push_back(std::abs(vol));
    d.lambda.push_back(100.0 + e % 7);
    d.mu.push_back(30.0 + e % 5);
  }
  m.el.inv_dm = d.inv_dm.data();
  m.el.volume = d.volume.data();
  m.el.lambda = d.lambda.data();
  m.el.mu = d.mu.data();
  return d;
}

}  // namespace

TEST(RotationLoop, LargeMatchesTheOneElementReference) {
  for (int32_t n : {1, 3, 4, 5, 13, 4099}) {
    const Mesh m = random_mesh(n, 7u + unsigned(n));
    std::vector<double> rot(9 * std::size_t(n), -7.0);
    compute_rotations(m.el, RotationMethod::Large, m.u.data(), rot.data());
    for (int32_t e = 0; e < n; ++e) {
      Eigen::Matrix<double, 3, 4> x;
      for (int k = 0; k < 4; ++k) {
        const int32_t v = m.tets[4 * e + k];
        for (int a = 0; a < 3; ++a) x(a, k) = m.rest[3 * v + a] + m.u[3 * v + a];
      }
      const Eigen::Matrix3d ref =
          large_rotation(x, Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&m.frame_t[9 * e]));
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> got(&rot[9 * e]);
      ASSERT_LT((got - ref).cwiseAbs().maxCoeff(), 1e-14) << "n " << n << " element " << e;
      ASSERT_LT((got.transpose() * got - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-13);
      ASSERT_NEAR(got.determinant(), 1.0, 1e-13);
    }
  }
}

TEST(RotationLoop, SerialAndParallelGiveTheSameBits) {
  const Mesh m = random_mesh(20003, 11u);
  std::vector<double> parallel(9 * 20003), serial(9 * 20003);
  compute_rotations(m.el, RotationMethod::Large, m.u.data(), parallel.data());
  {
    const SerialKernelsScope one_thread;
    compute_rotations(m.el, RotationMethod::Large, m.u.data(), serial.data());
  }
  EXPECT_EQ(parallel, serial);
}

TEST(ForceLoop, MatchesThePerElementReferenceCorotationalAndLinear) {
  for (int32_t n : {1, 6, 13, 501}) {
    Mesh m = random_mesh(n, 3u + unsigned(n));
    const RestData d = rest_data(m);
    std::vector<double> rot(9 * std::size_t(n));
    compute_rotations(m.el, RotationMethod::Large, m.u.data(), rot.data());
    const ElementColoring colors = color_elements(60, m.tets.data(), n, 4);
    for (const double* r : {static_cast<const double*>(rot.data()), static_cast<const double*>(nullptr)}) {
      std::vector<double> force(180), ref(180, 0.0);
      assemble_forces_tangent(m.el, colors, ScatterMap{}, m.u.data(), r, 60, force.data(), nullptr, 0);
      double scale = 0;
      for (int32_t e = 0; e < n; ++e) {
        Eigen::Matrix<double, 3, 4> ue;
        for (int k = 0; k < 4; ++k) ue.col(k) = Eigen::Map<const Eigen::Vector3d>(&m.u[3 * m.tets[4 * e + k]]);
        const Eigen::Matrix<double, 3, 4> g = tet_gradients(&d.inv_dm[9 * e]);
        const Mat3 re = r ? Mat3(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r + 9 * e)) : Mat3::Identity();
        const Mat3 eps = corotated_strain_from_h(re, displacement_gradient(ue, g));
        const Mat3 sig = d.lambda[e] * eps.trace() * Mat3::Identity() + 2 * d.mu[e] * eps;
        const Eigen::Matrix<double, 3, 4> fe = element_forces(re, sig, d.volume[e], g);
        for (int k = 0; k < 4; ++k)
          for (int a = 0; a < 3; ++a) ref[3 * m.tets[4 * e + k] + a] += fe(a, k), scale = std::max(scale, std::abs(fe(a, k)));
      }
      for (int i = 0; i < 180; ++i) ASSERT_NEAR(force[i], ref[i], 1e-12 * scale) << "n " << n << (r ? " corotational" : " linear");
    }
  }
}

// The exact Jacobian product of method large as the engine forms it, tangent_multiply (the polar
// Hessian that is factored) plus the stored element defects (large_jacobian_defects, multiplied by
// element_matrices_multiply), against central finite differences of the assembled large forces
// (rotations recomputed at each side). Reference: the force loop above.
TEST(ForceLoop, LargeJacobianProductMatchesFiniteDifferences) {
  for (int32_t n : {1, 13, 501}) {
    Mesh m = random_mesh(n, 21u + unsigned(n));
    const RestData d = rest_data(m);
    const ElementColoring colors = color_elements(60, m.tets.data(), n, 4);
    std::mt19937 rng(5u + unsigned(n));
    std::uniform_real_distribution<double> unit(-1, 1);
    std::vector<double> v(180);
    for (double& x : v) x = unit(rng);
    auto forces = [&](const std::vector<double>& u) {
      std::vector<double> rot(9 * std::size_t(n)), f(180);
      compute_rotations(m.el, RotationMethod::Large, u.data(), rot.data());
      assemble_forces_tangent(m.el, colors, ScatterMap{}, u.data(), rot.data(), 60, f.data(), nullptr, 0);
      return f;
    };
    const double h = 1e-6;
    std::vector<double> up = m.u, um = m.u;
    for (int i = 0; i < 180; ++i) up[i] += h * v[i], um[i] -= h * v[i];
    const std::vector<double> fp = forces(up), fm = forces(um);
    std::vector<double> rot(9 * std::size_t(n));
    compute_rotations(m.el, RotationMethod::Large, m.u.data(), rot.data());
    for (bool project : {false, true}) {
      const TangentSpec spec{true, project, RotationMethod::Large};
      std::vector<double> kv(180), dv(180), mats(144 * std::size_t(n));
      tangent_multiply(m.el, colors, rot.data(), 60, v.data(), kv.data(), m.u.data(), spec);
      large_jacobian_defects(m.el, rot.data(), m.u.data(), spec, mats.data());
      element_matrices_multiply(m.el, colors, 60, mats.data(), v.data(), dv.data());
      double err = 0, scale = 0, defect = 0;
      for (int i = 0; i < 180; ++i) {
        const double fd = (fp[i] - fm[i]) / (2 * h);
        err = std::max(err, std::abs(kv[i] + dv[i] - fd));
        scale = std::max(scale, std::abs(fd));
        defect = std::max(defect, std::abs(dv[i]));
      }
      EXPECT_LT(err, 1e-6 * scale) << "n " << n << " project " << project;
      // the polar Hessian alone is not the large Jacobian away from rest: the defect is not zero
      EXPECT_GT(defect, 1e-3 * scale) << "n " << n;
    }
  }
}

// Invariants of the defects: at rest the large Jacobian is the rest stiffness K0, as the polar
// Hessian is (the rotation's derivative meets zero stress), so every defect vanishes; an element
// without a linear part (lambda = mu = 0, hyperelastic only) has none.
TEST(ForceLoop, LargeJacobianDefectsVanishAtRestAndWithoutALinearPart) {
  const int32_t n = 501;
  Mesh m = random_mesh(n, 33u);
  RestData d = rest_data(m);
  std::vector<double> rot(9 * std::size_t(n)), zero(180, 0.0), mats(144 * std::size_t(n));
  compute_rotations(m.el, RotationMethod::Large, zero.data(), rot.data());
  const TangentSpec spec{true, false, RotationMethod::Large};
  large_jacobian_defects(m.el, rot.data(), zero.data(), spec, mats.data());
  double dmax = 0, kmax = 0;
  for (double x : mats) dmax = std::max(dmax, std::abs(x));
  for (int32_t e = 0; e < n; ++e) kmax = std::max(kmax, d.volume[e] * (d.lambda[e] + 2 * d.mu[e]));
  EXPECT_LT(dmax, 1e-9 * kmax);  // K0's entries are of order V (lambda + 2 mu) |g|^2
  // displaced, the defects are there; with no linear part they are zero
  compute_rotations(m.el, RotationMethod::Large, m.u.data(), rot.data());
  large_jacobian_defects(m.el, rot.data(), m.u.data(), spec, mats.data());
  double displaced = 0;
  for (double x : mats) displaced = std::max(displaced, std::abs(x));
  EXPECT_GT(displaced, 1e-3 * kmax);
  d.lambda[7] = d.mu[7] = 0;
  large_jacobian_defects(m.el, rot.data(), m.u.data(), spec, mats.data());
  for (int k = 0; k < 144; ++k) EXPECT_EQ(mats[144 * 7 + k], 0.0);
}
