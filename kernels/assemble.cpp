#include "kernels/assemble.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

#include "kernels/material.hpp"
#include "kernels/tet_element.hpp"

namespace tendril::kernels {

namespace {

using Mat34 = Eigen::Matrix<double, 3, 4>;

// Below this many elements the loops run serially: a color's parallel_for costs more than it saves.
constexpr int32_t kSerialBelow = 2048;
constexpr std::size_t kGrain = 256;

thread_local bool t_serial = false;

inline Mat34 gather(const int32_t* t, const double* a) {
  Mat34 p;
  for (int i = 0; i < 4; ++i) p.col(i) = Eigen::Map<const Vec3>(a + 3 * t[i]);
  return p;
}

// sym(R^T F) - I with F = I + H (R = I when rot is null: the linear small strain sym(H)).
inline Mat3 element_strain(const Mat3& r, bool linear, const Mat3& h) {
  return linear ? Mat3(0.5 * (h + h.transpose())) : corotated_strain_from_h(r, h);
}

inline Mat3 stress_from_strain(const Mat3& eps, double lambda, double mu) { return linear_stress(eps, lambda, mu); }

// The hyperelastic part of element e (el.law[e] >= 0) at displacement u: its modes at F = I + H.
// False when the element is inverted.
inline bool hyper_element(const ElementArrays& el, int32_t e, const double* u, const Mat34& g, bool project,
                          HyperModes& hm) {
  const Mat3 f = Mat3::Identity() + displacement_gradient(gather(el.tets + 4 * e, u), g);
  return hyper_modes(el.laws[el.law[e]], f, project, hm);
}

// The same without the tangent: energy density and P only.
inline bool hyper_element_stress(const ElementArrays& el, int32_t e, const double* u, const Mat34& g, double& psi,
                                 Mat3& p) {
  const Mat3 f = Mat3::Identity() + displacement_gradient(gather(el.tets + 4 * e, u), g);
  return hyper_stress(el.laws[el.law[e]], f, psi, p);
}

inline bool is_hyper(const ElementArrays& el, int32_t e) { return el.law && el.law[e] >= 0; }

// w_m = (Q_m g_0; ...; Q_m g_3) per mode (12 x 9): the element Hessian is V sum_m value_m w_m w_m^T.
inline Eigen::Matrix<double, 12, 9> mode_vectors(const HyperModes& hm, const Mat34& g) {
  Eigen::Matrix<double, 12, 9> w;
  for (int m = 0; m < 9; ++m) {
    const Mat34 q = hm.mode[m] * g;
    w.col(m) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(q.data());
  }
  return w;
}

// Adds the upper triangle of the symmetric 12 x 12 k (node-major xyz) to the packed entries of
// tangent_entries' order.
inline void add_packed(const Eigen::Matrix<double, 12, 12>& k, double* out) {
  int n = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j)
      for (int a = 0; a < 3; ++a)
        for (int c = i == j ? a : 0; c < 3; ++c) out[n++] += k(3 * i + a, 3 * j + c);
}

inline Mat3 load_rotation(const double* rot, int32_t e) {
  if (!rot) return Mat3::Identity();
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rot + 9 * e);
}

// Runs body(begin, end) over every block of elements: color by color, the blocks of a color in
// parallel.
template <class Body>
void for_each_colored_block(const ElementColoring& colors, int32_t n_tets, const Body& body) {
  const bool serial = n_tets < kSerialBelow || t_serial;
  auto run_block = [&](int32_t blk) { body(colors.block_begin[blk], colors.block_begin[blk + 1]); };
  for (int32_t c = 0; c < colors.n_colors(); ++c) {
    const int32_t b = colors.color_offsets[c], end = colors.color_offsets[c + 1];
    if (serial) {
      for (int32_t k = b; k < end; ++k) run_block(colors.blocks[k]);
    } else {
      tbb::parallel_for(tbb::blocked_range<int32_t>(b, end, 1), [&](const auto& r) {
        for (int32_t k = r.begin(); k < r.end(); ++k) run_block(colors.blocks[k]);
      });
    }
  }
}

// Runs body(e) over every element: color by color, the blocks of a color in parallel, the
// elements of a block in order.
template <class Body>
void for_each_colored(const ElementColoring& colors, int32_t n_tets, const Body& body) {
  for_each_colored_block(colors, n_tets, [&](int32_t begin, int32_t end) {
    for (int32_t e = begin; e < end; ++e) body(e);
  });
}

template <class Body>
void for_each_element(int32_t n_tets, const Body& body) {
  if (n_tets < kSerialBelow || t_serial) {
    for (int32_t e = 0; e < n_tets; ++e) body(e);
  } else {
    tbb::parallel_for(tbb::blocked_range<int32_t>(0, n_tets, kGrain), [&](const auto& r) {
      for (int32_t e = r.begin(); e < r.end(); ++e) body(e);
    });
  }
}

void parallel_zero(double* a, int64_t n) {
  if (n < 65536 || t_serial) {
    std::fill(a, a + n, 0.0);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, n, 32768),
                    [&](const auto& r) { std::fill(a + r.begin(), a + r.end(), 0.0); });
}


// SOFA's large rotation (large_rotation) of the kLanes elements from e0 at once, one element
// per SIMD lane; past the last element the lanes repeat it and are not stored. Every element
// is computed by this code whatever the block or thread, so results are bitwise reproducible.
constexpr int kLanes = 4;
void large_rotations_lanes(const ElementArrays& el, const double* u, double* rot, int32_t e0) {
  using Lane = Eigen::Array<double, kLanes, 1>;
  int32_t ids[kLanes];
  for (int l = 0; l < kLanes; ++l) ids[l] = std::min(e0 + l, el.n_tets - 1);
  Lane p[3][3];  // node k = 0..2 (the frame uses three), axis a
  for (int l = 0; l < kLanes; ++l) {
    const int32_t* t = el.tets + 4 * ids[l];
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[k][a][l] = el.rest[3 * t[k] + a] + u[3 * t[k] + a];
  }
  Lane ex[3], b[3], ez[3], ey[3];
  for (int a = 0; a < 3; ++a) ex[a] = p[1][a] - p[0][a], b[a] = p[2][a] - p[0][a];
  ez[0] = ex[1] * b[2] - ex[2] * b[1];
  ez[1] = ex[2] * b[0] - ex[0] * b[2];
  ez[2] = ex[0] * b[1] - ex[1] * b[0];
  const Lane sx = 1.0 / (ex[0] * ex[0] + ex[1] * ex[1] + ex[2] * ex[2]).sqrt();
  const Lane sz = 1.0 / (ez[0] * ez[0] + ez[1] * ez[1] + ez[2] * ez[2]).sqrt();
  for (int a = 0; a < 3; ++a) ex[a] *= sx, ez[a] *= sz;
  ey[0] = ez[1] * ex[2] - ez[2] * ex[1];
  ey[1] = ez[2] * ex[0] - ez[0] * ex[2];
  ey[2] = ez[0] * ex[1] - ez[1] * ex[0];
  Lane rf[9];  // rest_frame_t, row-major
  for (int l = 0; l < kLanes; ++l)
    for (int k = 0; k < 9; ++k) rf[k][l] = el.rest_frame_t[9 * ids[l] + k];
  Lane r[9];  // R = [ex ey ez] rest_frame_t, row-major
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r[3 * i + k] = ex[i] * rf[k] + ey[i] * rf[3 + k] + ez[i] * rf[6 + k];
  for (int l = 0; l < kLanes && e0 + l < el.n_tets; ++l)
    for (int k = 0; k < 9; ++k) rot[9 * (std::size_t(e0) + l) + k] = r[k][l];
}

// Internal forces of the elements e0 .. e0 + n - 1 (n <= kLanes), one per lane: fe[l] holds the
// 3x4 force matrix of element e0 + l (column-major, column i = node i): element_forces of the
// corotated small-strain stress (rot null: R = I, the linear strain). Per element the arithmetic
// is the same whatever the lane or block.
void element_forces_lanes(const ElementArrays& el, const double* u, const double* rot, int32_t e0, int n,
                          double (*fe)[12]) {
  using Lane = Eigen::Array<double, kLanes, 1>;
  int32_t ids[kLanes];
  for (int l = 0; l < kLanes; ++l) ids[l] = e0 + std::min(l, n - 1);
  Lane g[3][4], uu[3][4], r[3][3], v, lam, mu;
  for (int l = 0; l < kLanes; ++l) {
    const int32_t e = ids[l];
    const double* inv = el.inv_dm + 9 * e;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) g[c][i + 1][l] = inv[3 * i + c];
    const int32_t* t = el.tets + 4 * e;
    for (int i = 0; i < 4; ++i)
      for (int a = 0; a < 3; ++a) uu[a][i][l] = u[3 * t[i] + a];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) r[a][b][l] = rot ? rot[9 * e + 3 * a + b] : double(a == b);
    v[l] = el.volume[e], lam[l] = el.lambda[e], mu[l] = el.mu[e];
  }
  for (int c = 0; c < 3; ++c) g[c][0] = -(g[c][1] + g[c][2] + g[c][3]);
  Lane h[3][3];  // H = U G^T
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) h[a][b] = uu[a][0] * g[b][0] + uu[a][1] * g[b][1] + uu[a][2] * g[b][2] + uu[a][3] * g[b][3];
  Lane m[3][3];  // A = (R^T - I) + R^T H
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q)
      m[p][q] = (r[q][p] - double(p == q)) + (r[0][p] * h[0][q] + r[1][p] * h[1][q] + r[2][p] * h[2][q]);
  Lane eps[3][3], s[3][3];  // eps = sym(A), sigma by the linear law
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q) eps[p][q] = 0.5 * (m[p][q] + m[q][p]);
  linear_stress(eps, lam, mu, s);
  Lane w[3][3];  // V R sigma
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) w[a][b] = v * (r[a][0] * s[0][b] + r[a][1] * s[1][b] + r[a][2] * s[2][b]);
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i < 4; ++i) {
      const Lane f = w[a][0] * g[0][i] + w[a][1] * g[1][i] + w[a][2] * g[2][i];
      for (int l = 0; l < n; ++l) fe[l][3 * i + a] = f[l];
    }
}

// The tangent's rotation r and, for a consistent spec, the rotational stiffness n of element e
// at displacement u (rot: the stored rotations, null for the linear formulation).
inline bool element_tangent_frame(const ElementArrays& el, const TangentSpec& spec, const double* u,
                                  const double* rot, int32_t e, const Mat34& g, Mat3& r, Mat3& n) {
  r = load_rotation(rot, e);
  if (!spec.consistent || !rot) {
    n.setZero();
    return false;
  }
  const Mat3 h = displacement_gradient(gather(el.tets + 4 * e, u), g);
  if (spec.method == RotationMethod::Large) r = polar_rotation(Mat3::Identity() + h);
  n = rotational_stiffness(r, corotated_strain_from_h(r, h), el.lambda[e], el.mu[e], spec.project);
  return true;
}

}  // namespace

SerialKernelsScope::SerialKernelsScope() : previous_(t_serial) { t_serial = true; }
SerialKernelsScope::~SerialKernelsScope() { t_serial = previous_; }

void compute_rotations(const ElementArrays& el, RotationMethod method, const double* u, double* rot) {
  if (method == RotationMethod::Large) {
    const int32_t n_groups = (el.n_tets + kLanes - 1) / kLanes;
    for_each_element(n_groups, [&](int32_t g) { large_rotations_lanes(el, u, rot, g * kLanes); });
    return;
  }
  for_each_element(el.n_tets, [&](int32_t e) {
    const int32_t* t = el.tets + 4 * e;
    const Mat34 ue = gather(t, u);
    Mat3 r;
    if (method == RotationMethod::Large) {
      r = large_rotation(gather(t, el.rest) + ue, Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
                                                      el.rest_frame_t + 9 * e));
    } else {
      r = polar_rotation(Mat3::Identity() + displacement_gradient(ue, tet_gradients(el.inv_dm + 9 * e)));
    }
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(rot + 9 * e) = r;
  });
}

void assemble_forces_tangent(const ElementArrays& el, const ElementColoring& colors,
                             const ScatterMap& scatter, const double* u, const double* rot,
                             int32_t n_nodes, double* force, double* values, int64_t nnz,
                             const TangentSpec& spec) {
  if (force) parallel_zero(force, int64_t(n_nodes) * 3);
  if (values) parallel_zero(values, nnz);
  // forces kLanes elements at a time (lane groups fixed within each block), scattered in element
  // order; the tangent element by element
  for_each_colored_block(colors, el.n_tets, [&](int32_t begin, int32_t end) {
    for (int32_t e0 = begin; e0 < end; e0 += kLanes) {
      const int n = std::min<int32_t>(kLanes, end - e0);
      alignas(64) double fe[kLanes][12];
      if (force) element_forces_lanes(el, u, rot, e0, n, fe);
      for (int l = 0; l < n; ++l) {
        const int32_t e = e0 + l;
        const int32_t* t = el.tets + 4 * e;
        const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
        HyperModes hm;
        const bool hyper = is_hyper(el, e);
        // the tangent's modes only when the tangent is assembled; a force-only pass needs P alone
        double psi = 0;
        Mat3 p_only = Mat3::Zero();
        const bool hyper_ok = hyper && (values ? hyper_element(el, e, u, g, spec.project, hm)
                                               : hyper_element_stress(el, e, u, g, psi, p_only));
        if (force && hyper) {
          // the hyperelastic part V P g_i; an inverted element has no energy: NaN forces make the
          // step fail (and be cut back) instead of producing a finite wrong answer
          const Mat3& p = values ? hm.p : p_only;
          const Mat34 fh = hyper_ok ? Mat34((el.volume[e] * p) * g) : Mat34::Constant(std::nan(""));
          for (int i = 0; i < 4; ++i)
            for (int a = 0; a < 3; ++a) fe[l][3 * i + a] += fh(a, i);
        }
        for (int i = 0; i < 4 && force; ++i) {
          double* fi = force + 3 * t[i];
          fi[0] += fe[l][3 * i];
          fi[1] += fe[l][3 * i + 1];
          fi[2] += fe[l][3 * i + 2];
        }
        if (!values) continue;
        alignas(64) double entries[kTetEntries];
        Mat3 r, rn;
        const bool rotational = element_tangent_frame(el, spec, u, rot, e, g, r, rn);
        tangent_entries(r * g, el.volume[e], el.lambda[e], el.mu[e], entries, rotational ? &rn : nullptr);
        if (hyper_ok) {
          const Eigen::Matrix<double, 12, 9> w = mode_vectors(hm, g);
          const Eigen::Matrix<double, 12, 12> k =
              el.volume[e] * (w * Eigen::Map<const Eigen::Matrix<double, 9, 1>>(hm.value).asDiagonal() * w.transpose());
          add_packed(k, entries);
        } else if (hyper) {
          std::fill(entries, entries + kTetEntries, std::nan(""));
        }
        const int32_t* s = scatter.slot + int64_t(kTetEntries) * e;
        for (int k = 0; k < kTetEntries; ++k)
          if (s[k] >= 0) values[s[k]] += entries[k];
      }
    }
  });
}

void force_magnitudes(const ElementArrays& el, const double* u, const double* rot, int32_t n_nodes, double* absf) {
  std::fill(absf, absf + 3 * std::size_t(n_nodes), 0.0);
  for (int32_t e = 0; e < el.n_tets; ++e) {
    const int32_t* t = el.tets + 4 * e;
    const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
    const Mat3 r = load_rotation(rot, e);
    const Mat3 eps = element_strain(r, rot == nullptr, displacement_gradient(gather(t, u), g));
    Mat34 f = element_forces(r, stress_from_strain(eps, el.lambda[e], el.mu[e]), el.volume[e], g);
    double psi;
    Mat3 p;
    if (is_hyper(el, e) && hyper_element_stress(el, e, u, g, psi, p)) {
      // P's round-off is that of the moduli (its terms cancel at small strain): the stiffness
      // scale V (mu0 + K0) |g| counts besides the force itself
      const HyperLaw& law = el.laws[el.law[e]];
      const double scale = el.volume[e] * (law.shear_modulus() + law.bulk_modulus());
      f = f.cwiseAbs() + ((el.volume[e] * p) * g).cwiseAbs() + scale * g.cwiseAbs();
    }
    for (int i = 0; i < 4; ++i)
      for (int a = 0; a < 3; ++a) absf[3 * t[i] + a] += std::abs(f(a, i));
  }
}

int64_t count_inverted(const ElementArrays& el, const double* u) {
  if (!el.law) return 0;
  int64_t n = 0;
  for (int32_t e = 0; e < el.n_tets; ++e)
    if (el.law[e] >= 0) {
      const Mat3 f = Mat3::Identity() + displacement_gradient(gather(el.tets + 4 * e, u), tet_gradients(el.inv_dm + 9 * e));
      n += !(f.determinant() > 0);
    }
  return n;
}

double elastic_energy(const ElementArrays& el, const double* u, const double* rot) {
  double energy = 0;
  for (int32_t e = 0; e < el.n_tets; ++e) {
    const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
    const Mat3 eps = element_strain(load_rotation(rot, e), rot == nullptr, displacement_gradient(gather(el.tets + 4 * e, u), g));
    energy += el.volume[e] * linear_energy_density(eps, el.lambda[e], el.mu[e]);
    if (is_hyper(el, e)) {
      double psi;
      Mat3 p;
      // an inverted element has no energy: +inf rejects the step in a line search
      energy += hyper_element_stress(el, e, u, g, psi, p) ? el.volume[e] * psi : INFINITY;
    }
  }
  return energy;
}

void tangent_multiply(const ElementArrays& el, const ElementColoring& colors, const double* rot,
                      int32_t n_nodes, const double* v, double* y, const double* u, const TangentSpec& spec) {
  // K_e v_e: with r_i = R g_i and G = sum_j v_j r_j^T, node i gets V [lambda tr(G) + mu (G + G^T)] r_i;
  // the rotational blocks add V (N w) x r_i with w = sum_j r_j x v_j.
  parallel_zero(y, int64_t(n_nodes) * 3);
  for_each_colored(colors, el.n_tets, [&](int32_t e) {
    const int32_t* t = el.tets + 4 * e;
    const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
    const Mat34 ve = gather(t, v);
    Mat3 r, n;
    const bool rotational = element_tangent_frame(el, spec, u, rot, e, g, r, n);
    const Mat34 rg = r * g;
    const Mat3 grad = ve * rg.transpose();
    const Mat3 s = linear_stress(Mat3(0.5 * (grad + grad.transpose())), el.lambda[e], el.mu[e]);
    Mat34 ye = (el.volume[e] * s) * rg;
    if (is_hyper(el, e)) {
      // V sum_m value_m w_m (w_m . v_e); the displacement u is required here
      HyperModes hm;
      if (hyper_element(el, e, u, g, spec.project, hm)) {
        const Eigen::Matrix<double, 12, 9> w = mode_vectors(hm, g);
        const Eigen::Matrix<double, 9, 1> c =
            el.volume[e] * Eigen::Map<const Eigen::Matrix<double, 9, 1>>(hm.value).cwiseProduct(
                               w.transpose() * Eigen::Map<const Eigen::Matrix<double, 12, 1>>(ve.data()));
        const Eigen::Matrix<double, 12, 1> yh = w * c;
        ye += Eigen::Map<const Mat34>(yh.data());
      } else {
        ye.setConstant(std::nan(""));
      }
    }
    if (rotational) {
      Vec3 w = Vec3::Zero();
      for (int j = 0; j < 4; ++j) w += rg.col(j).cross(ve.col(j));
      const Vec3 nw = el.volume[e] * (n * w);
      for (int i = 0; i < 4; ++i) ye.col(i) += nw.cross(rg.col(i));
    }
    for (int i = 0; i < 4; ++i) {
      double* yi = y + 3 * t[i];
      yi[0] += ye(0, i);
      yi[1] += ye(1, i);
      yi[2] += ye(2, i);
    }
  });
}

void large_jacobian_defects(const ElementArrays& el, const double* rot, const double* u, const TangentSpec& spec,
                            double* defects) {
  for_each_element(el.n_tets, [&](int32_t e) {
    Eigen::Map<Eigen::Matrix<double, 12, 12>> d(defects + 144 * std::size_t(e));
    if (el.lambda[e] == 0 && el.mu[e] == 0) {
      d.setZero();
      return;
    }
    const int32_t* t = el.tets + 4 * e;
    const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
    d = large_force_jacobian(gather(t, el.rest) + gather(t, u),
                             Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(el.rest_frame_t + 9 * e), g,
                             el.volume[e], el.lambda[e], el.mu[e]);
    // less the assembled linear block, unpacked from tangent_entries' upper triangle
    Mat3 r, n;
    const bool rotational = element_tangent_frame(el, spec, u, rot, e, g, r, n);
    double entries[kTetEntries];
    tangent_entries(r * g, el.volume[e], el.lambda[e], el.mu[e], entries, rotational ? &n : nullptr);
    int k = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i; j < 4; ++j)
        for (int a = 0; a < 3; ++a)
          for (int c = i == j ? a : 0; c < 3; ++c) {
            const double v = entries[k++];
            d(3 * i + a, 3 * j + c) -= v;
            if (3 * i + a != 3 * j + c) d(3 * j + c, 3 * i + a) -= v;
          }
  });
}

void element_matrices_multiply(const ElementArrays& el, const ElementColoring& colors, int32_t n_nodes,
                               const double* mats, const double* v, double* y) {
  parallel_zero(y, int64_t(n_nodes) * 3);
  for_each_colored(colors, el.n_tets, [&](int32_t e) {
    const int32_t* t = el.tets + 4 * e;
    Eigen::Matrix<double, 12, 1> ve;
    for (int i = 0; i < 4; ++i)
      for (int a = 0; a < 3; ++a) ve(3 * i + a) = v[3 * t[i] + a];
    const Eigen::Matrix<double, 12, 1> ye = Eigen::Map<const Eigen::Matrix<double, 12, 12>>(mats + 144 * std::size_t(e)) * ve;
    for (int i = 0; i < 4; ++i)
      for (int a = 0; a < 3; ++a) y[3 * t[i] + a] += ye(3 * i + a);
  });
}

void tangent_diagonal(const ElementArrays& el, const ElementColoring& colors, const double* rot,
                      int32_t n_nodes, double* diag, const double* u, const TangentSpec& spec) {
  parallel_zero(diag, int64_t(n_nodes) * 3);
  for_each_colored(colors, el.n_tets, [&](int32_t e) {
    const int32_t* t = el.tets + 4 * e;
    const Mat34 g = tet_gradients(el.inv_dm + 9 * e);
    Mat3 r, n;
    const bool rotational = element_tangent_frame(el, spec, u, rot, e, g, r, n);
    const Mat34 rg = r * g;
    const double v = el.volume[e], lam = el.lambda[e], mu = el.mu[e];
    for (int i = 0; i < 4; ++i) {
      const Vec3 ri = rg.col(i);
      const double sq = ri.squaredNorm();
      for (int a = 0; a < 3; ++a) diag[3 * t[i] + a] += linear_stiffness_diagonal(ri(a), sq, v, lam, mu);
      if (rotational) {
        const Mat3 b = rotational_block(ri, ri, v, n);
        for (int a = 0; a < 3; ++a) diag[3 * t[i] + a] += b(a, a);
      }
    }
    if (is_hyper(el, e)) {
      HyperModes hm;
      if (hyper_element(el, e, u, g, spec.project, hm)) {
        const Eigen::Matrix<double, 12, 9> w = mode_vectors(hm, g);
        const Eigen::Matrix<double, 12, 1> d =
            v * (w.cwiseProduct(w) * Eigen::Map<const Eigen::Matrix<double, 9, 1>>(hm.value));
        for (int i = 0; i < 4; ++i)
          for (int a = 0; a < 3; ++a) diag[3 * t[i] + a] += d(3 * i + a);
      } else {
        for (int i = 0; i < 4; ++i)
          for (int a = 0; a < 3; ++a) diag[3 * t[i] + a] = std::nan("");
      }
    }
  });
}

double max_rotation_drift(const double* rot, const double* rot_ref, int64_t n_tets) {
  // tr(R_ref^T R) = sum of the entrywise products = 1 + 2 cos(angle); the smallest wins.
  double min_trace = 3.0;
  for (int64_t e = 0; e < n_tets; ++e) {
    const double* a = rot + 9 * e;
    const double* b = rot_ref + 9 * e;
    double t = 0;
    for (int k = 0; k < 9; ++k) t += a[k] * b[k];
    min_trace = std::min(min_trace, t);
  }
  return std::acos(std::clamp(0.5 * (min_trace - 1.0), -1.0, 1.0));
}

}  // namespace tendril::kernels
