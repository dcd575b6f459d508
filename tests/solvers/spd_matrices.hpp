#pragma once
// SPD test matrices with the sparsity of 3D elasticity (3 DOFs per node of a structured grid,
// coupled within every hex: a 27-point block stencil), plus Eigen references.
#include <Eigen/Dense>
#include <Eigen/Sparse>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "solvers/sparse.hpp"

namespace tendril::solvers::test {

struct TestMatrix {
  CscPattern pattern;
  std::vector<double> values;
  SymCsc view() const { return {&pattern, values.data()}; }
};

/// Upper-CSC pattern of the grid with nx*ny*nz nodes.
inline CscPattern grid_pattern(int nx, int ny, int nz) {
  CscPattern p;
  p.n = 3 * nx * ny * nz;
  p.colptr.assign(1, 0);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const int node = x + nx * (y + ny * z);
        for (int c = 0; c < 3; ++c) {
          const int col = 3 * node + c;
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int mx = x + dx, my = y + dy, mz = z + dz;
                if (mx < 0 || my < 0 || mz < 0 || mx >= nx || my >= ny || mz >= nz) continue;
                const int m = mx + nx * (my + ny * mz);
                for (int d = 0; d < 3; ++d)
                  if (3 * m + d <= col) p.rowind.push_back(3 * m + d);
              }
          p.colptr.push_back(static_cast<int32_t>(p.rowind.size()));
        }
      }
  return p;
}

/// Sum over hexes of k_e kron(I - 11^T/8, C) + 0.2 w_e w_e^T (w_e random), with the x = 0 face
/// clamped by a diagonal penalty. k_e is uniform in [1, 2], times (1 + perturbation * u_e)
/// with u_e uniform in [0, 1] from an independent stream (perturbation 0: the base matrix).
inline TestMatrix grid_spd(int nx, int ny, int nz, unsigned seed = 1, double perturbation = 0) {
  TestMatrix m;
  m.pattern = grid_pattern(nx, ny, nz);
  m.values.assign(m.pattern.nnz(), 0.0);
  std::mt19937 rng(seed), rng_perturb(seed + 7919);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto add = [&](int i, int j, double v) {
    if (i > j) std::swap(i, j);
    const auto first = m.pattern.rowind.begin() + m.pattern.colptr[j];
    const auto last = m.pattern.rowind.begin() + m.pattern.colptr[j + 1];
    m.values[std::lower_bound(first, last, i) - m.pattern.rowind.begin()] += v;
  };
  Eigen::Matrix3d c;
  c << 2.0, 0.5, 0.3, 0.5, 2.0, 0.4, 0.3, 0.4, 2.0;
  for (int z = 0; z + 1 < nz; ++z)
    for (int y = 0; y + 1 < ny; ++y)
      for (int x = 0; x + 1 < nx; ++x) {
        int dofs[24];
        for (int a = 0; a < 8; ++a) {
          const int node = (x + (a & 1)) + nx * ((y + ((a >> 1) & 1)) + ny * (z + (a >> 2)));
          for (int d = 0; d < 3; ++d) dofs[3 * a + d] = 3 * node + d;
        }
        const double k = (1.0 + uniform(rng)) * (1.0 + perturbation * uniform(rng_perturb));
        Eigen::Matrix<double, 24, 1> w;
        for (int i = 0; i < 24; ++i) w[i] = normal(rng) / std::sqrt(24.0);
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b)
            for (int d = 0; d < 3; ++d)
              for (int e = 0; e < 3; ++e) {
                const int i = 3 * a + d, j = 3 * b + e;
                if (dofs[i] > dofs[j]) continue;
                const double lap = (a == b ? 1.0 : 0.0) - 1.0 / 8.0;
                add(dofs[i], dofs[j], k * lap * c(d, e) + 0.2 * w[i] * w[j]);
              }
      }
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int d = 0; d < 3; ++d) {
        const int dof = 3 * (nx * (y + ny * z)) + d;
        add(dof, dof, 10.0);
      }
  return m;
}

/// The full symmetric matrix as an Eigen sparse matrix.
inline Eigen::SparseMatrix<double> to_eigen(const CscPattern& p, const double* values) {
  const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int32_t>> upper(
      p.n, p.n, static_cast<Eigen::Index>(p.nnz()), p.colptr.data(), p.rowind.data(), values);
  Eigen::SparseMatrix<double> full = upper.selfadjointView<Eigen::Upper>();
  return full;
}

/// A^-1 B by Eigen's SimplicialLDLT (AMD ordering): the independent reference.
inline Eigen::MatrixXd eigen_solve(const TestMatrix& a, const Eigen::MatrixXd& b) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(to_eigen(a.pattern, a.values.data()));
  return ldlt.solve(b);
}

/// An n x cols matrix of uniform [-1, 1] entries from a seeded generator.
inline Eigen::MatrixXd random_matrix(int32_t n, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd m(n, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
  return m;
}

inline double rel_error(const Eigen::MatrixXd& x, const Eigen::MatrixXd& ref) {
  return (x - ref).norm() / ref.norm();
}

}  // namespace tendril::solvers::test
