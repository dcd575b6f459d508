#include "solvers/robustness.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace tendril::solvers {

namespace {

using Matrix3 = Eigen::Matrix3d;
using Matrix4 = Eigen::Matrix4d;

constexpr double kPi = 3.14159265358979323846;

// Q of 4.38 for any coordinates of the state.
Matrix3 q_matrix(const Eigen::Matrix2d& c, const Eigen::Vector2d& d, const Eigen::RowVector2d& f,
                 const Eigen::Matrix2d& p, double alpha, double gamma) {
  Matrix3 q;
  q.topLeftCorner<2, 2>() = c.transpose() * p * c - p + alpha * gamma * gamma * f.transpose() * f;
  q.topRightCorner<2, 1>() = c.transpose() * p * d;
  q.bottomLeftCorner<1, 2>() = (c.transpose() * p * d).transpose();
  q(2, 2) = d.dot(p * d) - alpha;
  return q;
}

// The largest eigenvalue of Q scaled to a unit diagonal (+inf when a diagonal entry is >= 0:
// then Q is not negative definite).
double normalized_max(const Matrix3& q) {
  Eigen::Vector3d s;
  for (int i = 0; i < 3; ++i) {
    if (!(q(i, i) < 0)) return std::numeric_limits<double>::infinity();
    s[i] = 1 / std::sqrt(-q(i, i));
  }
  const Matrix3 n = s.asDiagonal() * q * s.asDiagonal();
  return Eigen::SelfAdjointEigenSolver<Matrix3>(n, Eigen::EigenvaluesOnly).eigenvalues()[2];
}

// The loop in coordinates [e; ki h] (t = diag(1, ki)): e and ki h have one scale, where h alone
// is about 1/ki times e.
struct Balanced {
  Eigen::Matrix2d c, t;
  Eigen::Vector2d d;
  Eigen::RowVector2d f;
};
Balanced balanced(double kp, double ki) {
  const PiLoop l = pi_loop(kp, ki);
  Balanced b;
  b.t = Eigen::Vector2d(1, ki).asDiagonal();
  const Eigen::Matrix2d ti = Eigen::Vector2d(1, 1 / ki).asDiagonal();
  b.c = b.t * l.C * ti;
  b.d = b.t * l.D;
  b.f = l.F * ti;
  return b;
}

// The stabilizing solution of P = C^T P C + W + C^T P D (1 - D^T P D)^-1 D^T P C (W = gamma^2
// F^T F + eps I), with 1 - D^T P D > 0: the stable invariant subspace of the symplectic matrix of
// the equation (R = -1). None when C is singular or the subspace does not exist (eigenvalues on
// the unit circle: gamma at or above 1 / ||g||_inf).
std::optional<Eigen::Matrix2d> riccati(const Balanced& b, double gamma, double eps) {
  const Eigen::Matrix2d& a = b.c;
  if (std::abs(a.determinant()) < 1e-12) return std::nullopt;
  const Eigen::Matrix2d w = gamma * gamma * b.f.transpose() * b.f + eps * Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d g = -b.d * b.d.transpose();  // B R^-1 B^T with R = -1
  const Eigen::Matrix2d ait = a.inverse().transpose();
  Matrix4 z;
  z.topLeftCorner<2, 2>() = a + g * ait * w;
  z.topRightCorner<2, 2>() = -g * ait;
  z.bottomLeftCorner<2, 2>() = -ait * w;
  z.bottomRightCorner<2, 2>() = ait;
  Eigen::EigenSolver<Matrix4> es(z);
  if (es.info() != Eigen::Success) return std::nullopt;
  std::array<int, 4> order{0, 1, 2, 3};
  std::sort(order.begin(), order.end(),
            [&](int i, int j) { return std::abs(es.eigenvalues()[i]) < std::abs(es.eigenvalues()[j]); });
  Eigen::Matrix<std::complex<double>, 4, 2> v;
  for (int k = 0; k < 2; ++k) {
    if (!(std::abs(es.eigenvalues()[order[k]]) < 1 - 1e-12)) return std::nullopt;
    v.col(k) = es.eigenvectors().col(order[k]);
  }
  const Eigen::Matrix2cd u1 = v.topRows<2>(), u2 = v.bottomRows<2>();
  if (std::abs(u1.determinant()) < 1e-300) return std::nullopt;
  const Eigen::Matrix2cd pc = u2 * u1.inverse();
  Eigen::Matrix2d p = pc.real();
  if (!p.allFinite() || pc.imag().norm() > 1e-8 * (1 + p.norm())) return std::nullopt;
  p = 0.5 * (p + p.transpose()).eval();
  if (!(1 - b.d.dot(p * b.d) > 0)) return std::nullopt;
  return p;
}

// Nelder-Mead on a 3-vector (fixed start simplex, a fixed number of iterations at most:
// deterministic), minimizing `cost`.
template <class Cost>
Eigen::Vector3d nelder_mead(const Eigen::Vector3d& x0, const Eigen::Vector3d& step, Cost cost, int iterations) {
  std::array<Eigen::Vector3d, 4> x;
  std::array<double, 4> fx;
  x[0] = x0;
  for (int k = 0; k < 3; ++k) {
    x[k + 1] = x0;
    x[k + 1][k] += step[k];
  }
  for (int k = 0; k < 4; ++k) fx[k] = cost(x[k]);
  for (int it = 0; it < iterations; ++it) {
    std::array<int, 4> o{0, 1, 2, 3};
    std::sort(o.begin(), o.end(), [&](int i, int j) { return fx[i] < fx[j]; });
    if (std::abs(fx[o[3]] - fx[o[0]]) <= 1e-15 * (1 + std::abs(fx[o[0]]))) break;
    const Eigen::Vector3d centroid = (x[o[0]] + x[o[1]] + x[o[2]]) / 3;
    const int worst = o[3];
    const Eigen::Vector3d r = centroid + (centroid - x[worst]);
    const double fr = cost(r);
    if (fr < fx[o[0]]) {
      const Eigen::Vector3d e = centroid + 2 * (centroid - x[worst]);
      const double fe = cost(e);
      if (fe < fr) {
        x[worst] = e;
        fx[worst] = fe;
      } else {
        x[worst] = r;
        fx[worst] = fr;
      }
    } else if (fr < fx[o[2]]) {
      x[worst] = r;
      fx[worst] = fr;
    } else {
      const Eigen::Vector3d k = centroid + 0.5 * (x[worst] - centroid);
      const double fk = cost(k);
      if (fk < fx[worst]) {
        x[worst] = k;
        fx[worst] = fk;
      } else {  // shrink towards the best
        for (int i = 1; i < 4; ++i) {
          x[o[i]] = x[o[0]] + 0.5 * (x[o[i]] - x[o[0]]);
          fx[o[i]] = cost(x[o[i]]);
        }
      }
    }
  }
  int best = 0;
  for (int k = 1; k < 4; ++k)
    if (fx[k] < fx[best]) best = k;
  return x[best];
}

// |N(e^{i theta})|^2 = a + b c and |D(e^{i theta})|^2 = A + B c + E c^2 (c = cos theta) for
// g = N / D, N(z) = kp z + (ki - kp), D(z) = z^2 + (kp - 2) z + (1 - kp + ki).
struct GainSquared {
  double a, b, A, B, E;
  double at(double c) const { return (a + b * c) / (A + B * c + E * c * c); }
};
GainSquared gain_squared(double kp, double ki) {
  const double n0 = ki - kp, n1 = kp, d0 = 1 - kp + ki, d1 = kp - 2, d2 = 1;
  return {n0 * n0 + n1 * n1, 2 * n0 * n1, d0 * d0 + d1 * d1 + d2 * d2 - 2 * d0 * d2, 2 * (d0 * d1 + d1 * d2),
          4 * d0 * d2};
}

}  // namespace

PiLoop pi_loop(double kp, double ki) {
  PiLoop l;
  l.C << 1 - kp, -ki, 1, 1;
  l.D << 1, 0;
  l.F << kp, ki;
  return l;
}

double loop_gain(double kp, double ki, double theta) {
  const std::complex<double> z = std::polar(1.0, theta);
  return std::abs((kp * (z - 1.0) + ki) / ((z - 1.0) * (z - 1.0 + kp) + ki));
}

Certificate check_certificate(double kp, double ki, double gamma, const Eigen::Matrix2d& p, double alpha,
                              double margin) {
  const PiLoop l = pi_loop(kp, ki);
  Certificate c;
  c.gamma = gamma;
  c.P = p;
  c.alpha = alpha;
  const Eigen::Matrix2d ps = 0.5 * (p + p.transpose());
  c.p_eigenvalues = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(ps, Eigen::EigenvaluesOnly).eigenvalues();
  const Matrix3 q = q_matrix(l.C, l.D, l.F, ps, alpha, gamma);
  c.q_eigenvalues = Eigen::SelfAdjointEigenSolver<Matrix3>(q, Eigen::EigenvaluesOnly).eigenvalues();
  c.normalized_max = normalized_max(q);
  c.valid = alpha > 0 && c.p_eigenvalues[0] > 0 && c.q_eigenvalues[2] < 0 && c.normalized_max <= -margin &&
            (p - p.transpose()).norm() <= 1e-12 * p.norm();
  return c;
}

std::optional<Certificate> find_certificate(double kp, double ki, double gamma, double margin) {
  const Balanced b = balanced(kp, ki);
  // the margin (invariant under the diagonal change of coordinates) as a function of P (alpha = 1)
  auto cost = [&](const Eigen::Vector3d& x) {
    Eigen::Matrix2d p;
    p << x[0], x[1], x[1], x[2];
    const double pmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(p, Eigen::EigenvaluesOnly).eigenvalues()[0];
    if (!(pmin > 0)) return 1e3 - pmin;
    const double v = normalized_max(q_matrix(b.c, b.d, b.f, p, 1.0, gamma));
    return std::isfinite(v) ? v : 1e3;
  };
  // Starts: the Riccati solutions for Schur complements -eps I, eps from 1e-10 up while they
  // exist (the smallest is on the edge of the feasible set, larger ones further inside).
  std::optional<Eigen::Vector3d> start;
  double start_cost = INFINITY;
  for (double eps = 1e-10; eps <= 10; eps *= 10) {
    const std::optional<Eigen::Matrix2d> p = riccati(b, gamma, eps);
    if (!p) break;
    const Eigen::Vector3d x((*p)(0, 0), (*p)(0, 1), (*p)(1, 1));
    const double v = cost(x);
    if (v < start_cost) start_cost = v, start = x;
  }
  if (!start) return std::nullopt;
  // then the margin maximized by Nelder-Mead, restarted with smaller simplices
  Eigen::Vector3d x = *start;
  for (double rel : {0.05, 5e-3, 5e-4, 5e-5}) {
    const Eigen::Vector3d step = rel * x.cwiseAbs() + Eigen::Vector3d::Constant(1e-12 * x.cwiseAbs().maxCoeff());
    const Eigen::Vector3d y = nelder_mead(x, step, cost, 2000);
    if (cost(y) <= cost(x)) x = y;
  }
  Eigen::Matrix2d pt;
  pt << x[0], x[1], x[1], x[2];
  const Eigen::Matrix2d p = b.t.transpose() * pt * b.t;  // back to [e; h]
  Certificate c = check_certificate(kp, ki, gamma, p, 1.0, margin);
  if (!c.valid) return std::nullopt;
  return c;
}

RobustnessResult robustness_bound(double kp, double ki, double margin) {
  RobustnessResult r;
  r.kp = kp;
  r.ki = ki;
  // poles: z^2 - (2 - kp) z + (1 - kp + ki) = 0
  const std::complex<double> half(0.5 * (2 - kp), 0.0);
  const std::complex<double> root = std::sqrt(half * half - std::complex<double>(1 - kp + ki, 0.0));
  r.poles[0] = half + root;
  r.poles[1] = half - root;
  if (std::abs(r.poles[1]) > std::abs(r.poles[0])) std::swap(r.poles[0], r.poles[1]);
  r.spectral_radius = std::abs(r.poles[0]);
  char buf[200];
  if (std::abs(r.spectral_radius - 1) <= 1e-12) {
    std::snprintf(buf, sizeof buf, "marginally stable: a pole on the unit circle (|z| = %.15g)%s", r.spectral_radius,
                  ki == 0 ? ", ki = 0 leaves the integral unobserved" : "");
    r.nominal = buf;
    return r;
  }
  if (r.spectral_radius > 1) {
    std::snprintf(buf, sizeof buf, "unstable: a pole at |z| = %.6g outside the unit circle", r.spectral_radius);
    r.nominal = buf;
    return r;
  }
  r.nominal_stable = true;
  r.nominal = "stable";

  // ||g||_inf (1): a log-spaced sweep of theta in (0, pi] plus theta = 0, refined by golden
  // sections on the bracket of the largest sample.
  constexpr int kGrid = 4096;
  std::vector<double> theta(kGrid + 1);
  theta[0] = 0;
  for (int k = 1; k <= kGrid; ++k) theta[k] = kPi * std::pow(1e-9, double(kGrid - k) / (kGrid - 1));
  int best = 0;
  double best_gain = -1;
  for (int k = 0; k <= kGrid; ++k) {
    const double v = loop_gain(kp, ki, theta[k]);
    if (v > best_gain) best_gain = v, best = k;
  }
  double lo = theta[std::max(best - 1, 0)], hi = theta[std::min(best + 1, kGrid)];
  const double phi = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
  double f1 = loop_gain(kp, ki, x1), f2 = loop_gain(kp, ki, x2);
  for (int it = 0; it < 200 && hi - lo > 1e-15 * (1 + hi); ++it) {
    if (f1 > f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - phi * (hi - lo), f1 = loop_gain(kp, ki, x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + phi * (hi - lo), f2 = loop_gain(kp, ki, x2);
    }
  }
  r.hinf_theta = f1 > f2 ? x1 : x2;
  r.hinf_norm = std::max({f1, f2, best_gain});
  if (best_gain >= std::max(f1, f2)) r.hinf_theta = theta[best];

  // ||g||_inf (2): |g|^2 = (a + b c) / (A + B c + E c^2) in c = cos(theta) is largest at c = +-1
  // or where its derivative vanishes: b E c^2 + 2 a E c + (a B - b A) = 0.
  const GainSquared gs = gain_squared(kp, ki);
  double fmax = std::max(gs.at(1), gs.at(-1));
  const double qa = gs.b * gs.E, qb = 2 * gs.a * gs.E, qc = gs.a * gs.B - gs.b * gs.A;
  std::vector<double> cands;
  if (qa != 0) {
    const double disc = qb * qb - 4 * qa * qc;
    if (disc >= 0) {
      const double sq = std::sqrt(disc), t = -0.5 * (qb + (qb >= 0 ? sq : -sq));  // no cancellation
      if (t != 0) cands.push_back(qc / t);
      cands.push_back(t / qa);
    }
  } else if (qb != 0) {
    cands.push_back(-qc / qb);
  }
  for (double c : cands)
    if (c >= -1 && c <= 1) fmax = std::max(fmax, gs.at(c));
  r.hinf_norm_exact = std::sqrt(fmax);
  r.max_gamma = 1 / r.hinf_norm_exact;

  // the largest gamma with a certificate of the required margin: bisection below max_gamma
  double g_lo = 0, g_hi = r.max_gamma;
  std::optional<Certificate> at_lo = find_certificate(kp, ki, 0.5 * r.max_gamma, margin);
  if (at_lo) {
    g_lo = 0.5 * r.max_gamma;
    for (int it = 0; it < 60 && g_hi - g_lo > 1e-10; ++it) {
      const double mid = 0.5 * (g_lo + g_hi);
      std::optional<Certificate> c = find_certificate(kp, ki, mid, margin);
      if (c) {
        g_lo = mid;
        at_lo = c;
      } else {
        g_hi = mid;
      }
    }
    r.max_gamma_certified = g_lo;
    r.certificate = at_lo;
  }
  return r;
}

}  // namespace tendril::solvers
