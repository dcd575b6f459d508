#include "solvers/qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace tendril::solvers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFeasTol = 1e-9;
constexpr double kDualTol = 1e-9;
constexpr double kRankTol = 1e-10;
constexpr double kDependTol = 1e-9;

// Cyclic Jacobi on the symmetric k x k matrix a (leading dimension lda, destroyed):
// eigenvalues w, orthonormal eigenvectors as the columns of u (leading dimension ldu).
void jacobi_eigen(int k, double* a, int lda, double* w, double* u, int ldu) {
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) u[i + j * ldu] = i == j ? 1.0 : 0.0;
  double fro = 0;
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) fro += a[i + j * lda] * a[i + j * lda];
  const double stop = 1e-32 * fro;
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0;
    for (int q = 1; q < k; ++q)
      for (int p = 0; p < q; ++p) off += a[p + q * lda] * a[p + q * lda];
    if (off <= stop) break;
    for (int q = 1; q < k; ++q)
      for (int p = 0; p < q; ++p) {
        const double apq = a[p + q * lda];
        if (apq == 0) continue;
        const double theta = (a[q + q * lda] - a[p + p * lda]) / (2 * apq);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double cs = 1 / std::sqrt(t * t + 1), sn = t * cs;
        for (int r = 0; r < k; ++r) {
          const double arp = a[r + p * lda], arq = a[r + q * lda];
          a[r + p * lda] = cs * arp - sn * arq;
          a[r + q * lda] = sn * arp + cs * arq;
        }
        for (int r = 0; r < k; ++r) {
          const double apr = a[p + r * lda], aqr = a[q + r * lda];
          a[p + r * lda] = cs * apr - sn * aqr;
          a[q + r * lda] = sn * apr + cs * aqr;
        }
        for (int r = 0; r < k; ++r) {
          const double urp = u[r + p * ldu], urq = u[r + q * ldu];
          u[r + p * ldu] = cs * urp - sn * urq;
          u[r + q * ldu] = sn * urp + cs * urq;
        }
      }
  }
  for (int j = 0; j < k; ++j) w[j] = a[j + j * lda];
}

// A problem as the core sees it: nv variables, nr rows.
struct CoreProblem {
  int nv = 0, nr = 0;
  const double* q = nullptr;
  const double* c = nullptr;
  const double* lb = nullptr;
  const double* ub = nullptr;
  const double* a = nullptr;  // nr x nv col-major
  const double* lo = nullptr;
  const double* hi = nullptr;
  bool least_norm = true;
};

enum class CoreStatus { Optimal, Unbounded, MaxIterations, NeedStart };

// The lexicographic primal active-set method. Constraint j < nv is the bound on x_j, j >= nv
// the row j - nv; rows are normalized (unit norm) internally.
class Core {
 public:
  void reserve(int nv, int nc) {
    arow_.assign(static_cast<size_t>(nc) * nv, 0);
    lo_.assign(nc, 0);
    hi_.assign(nc, 0);
    norm_.assign(nc, 1);
    const size_t nn = static_cast<size_t>(nv) * nv;
    mat_.assign(nn, 0);
    qf_.assign(nn, 0);
    qz_.assign(nn, 0);
    h_.assign(nn, 0);
    u_.assign(nn, 0);
    for (auto* v : {&beta_, &rdiag_, &b_, &y_, &xp_, &g_, &xw_, &p_, &mu_, &eta_, &ev_, &zv_,
                    &w_, &tmp_})
      v->assign(nv, 0);
    ws_.reserve(nv);
  }

  // Stores the normalized constraints of pr.
  void prepare(const CoreProblem& pr, double ftol) {
    pr_ = pr;
    nv_ = pr.nv;
    nc_ = pr.nv + pr.nr;
    ftol_ = ftol;
    for (int j = 0; j < nv_; ++j) {
      double* r = &arow_[static_cast<size_t>(j) * nv_];
      std::fill(r, r + nv_, 0.0);
      r[j] = 1;
      norm_[j] = 1;
      lo_[j] = pr.lb[j];
      hi_[j] = pr.ub[j];
    }
    for (int i = 0; i < pr.nr; ++i) {
      const int j = nv_ + i;
      double* r = &arow_[static_cast<size_t>(j) * nv_];
      double s = 0;
      for (int l = 0; l < nv_; ++l) {
        r[l] = pr.a[i + static_cast<size_t>(l) * pr.nr];
        s += r[l] * r[l];
      }
      s = std::sqrt(s);
      norm_[j] = s > 0 ? s : 1;
      for (int l = 0; l < nv_; ++l) r[l] /= norm_[j];
      lo_[j] = pr.lo[i] / norm_[j];
      hi_[j] = pr.hi[i] / norm_[j];
    }
    qnorm_ = 0;
    qmax_ = 0;
    cmax_ = 0;
    for (size_t l = 0; l < static_cast<size_t>(nv_) * nv_; ++l) {
      qnorm_ += pr.q[l] * pr.q[l];
      qmax_ = std::max(qmax_, std::abs(pr.q[l]));
    }
    qnorm_ = std::sqrt(qnorm_);
    for (int l = 0; l < nv_; ++l) cmax_ = std::max(cmax_, std::abs(pr.c[l]));
  }

  bool feasible(const double* x) const {
    for (int j = 0; j < nc_; ++j) {
      const double r = dot_row(j, x);
      if (r < lo_[j] - ftol_ || r > hi_[j] + ftol_) return false;
    }
    return true;
  }

  // Runs from x (feasible when x_feasible; else the first iterate is the minimizer on the
  // initial working set, and NeedStart is returned when that is infeasible). state (nc) holds
  // the initial working set on entry (kept where consistent) and the final one on exit;
  // mult (nc) receives the raw-row multipliers.
  CoreStatus run(double* x, bool x_feasible, int8_t* state, double* mult, int max_iter,
                 int* iterations) {
    cur_state_ = state;
    eta_drops_ = 0;
    eta_capped_ = false;
    build_working_set(x, x_feasible, state);
    bool have_x = x_feasible;
    CoreStatus status = CoreStatus::MaxIterations;
    int it = 0;
    while (it < max_iter) {
      ++it;
      const int k = static_cast<int>(ws_.size());
      const int nz = nv_ - k;
      factor_working_set();
      // xp = Y R^-T b: the least-norm point on the working affine set.
      for (int i = 0; i < k; ++i) {
        double s = b_[i];
        for (int l = 0; l < i; ++l) s -= mat_[l + static_cast<size_t>(i) * nv_] * y_[l];
        y_[i] = s / rdiag_[i];
      }
      for (int r = 0; r < nv_; ++r) {
        double s = 0;
        for (int l = 0; l < k; ++l) s += qf_[r + static_cast<size_t>(l) * nv_] * y_[l];
        xp_[r] = s;
      }
      gradient(xp_.data(), tmp_.data());
      reduced_hessian(k);
      project_z(k, tmp_.data(), g_.data());
      const double gtol = dual_tol(xp_.data());
      const double null_norm = reduced_solve(nz, g_.data(), zv_.data(), ev_.data());
      bool ray = null_norm > gtol;
      if (ray) {
        if (!have_x) {
          *iterations += it;
          return CoreStatus::NeedStart;
        }
        lift_z(k, ev_.data(), p_.data());
        for (int r = 0; r < nv_; ++r) p_[r] = -p_[r];
      } else {
        lift_z(k, zv_.data(), xw_.data());
        for (int r = 0; r < nv_; ++r) xw_[r] += xp_[r];
        if (!have_x) {
          if (!feasible(xw_.data())) {
            *iterations += it;
            return CoreStatus::NeedStart;
          }
          std::copy(xw_.begin(), xw_.begin() + nv_, x);
          have_x = true;
        }
        for (int r = 0; r < nv_; ++r) p_[r] = xw_[r] - x[r];
      }
      int block = -1;
      int8_t side = 0;
      double step = ratio_test(x, ray, &block, &side);
      if (block < 0 && ray) {
        status = CoreStatus::Unbounded;
        break;
      }
      if (block >= 0) {
        for (int r = 0; r < nv_; ++r) x[r] += step * p_[r];
        state[block] = (lo_[block] == hi_[block]) ? kQpEquality : side;
        ws_.push_back(block);
        continue;
      }
      std::copy(xw_.begin(), xw_.begin() + nv_, x);
      const int drop = choose_drop(x, k, nz, state);
      if (drop < 0) {
        status = CoreStatus::Optimal;
        break;
      }
      state[ws_[drop]] = kQpFree;
      ws_.erase(ws_.begin() + drop);
    }
    *iterations += it;
    std::fill(mult, mult + nc_, 0.0);
    // mu_ holds the oriented multipliers of the last factored working set when Optimal.
    if (status == CoreStatus::Optimal)
      for (size_t l = 0; l < ws_.size(); ++l) {
        const int j = ws_[l];
        const double sg = state[j] == kQpUpper ? -1.0 : 1.0;
        mult[j] = sg * mu_[l] / norm_[j];
      }
    return status;
  }

 private:
  double dot_row(int j, const double* x) const {
    const double* r = &arow_[static_cast<size_t>(j) * nv_];
    if (j < nv_) return x[j];
    double s = 0;
    for (int l = 0; l < nv_; ++l) s += r[l] * x[l];
    return s;
  }

  void gradient(const double* x, double* out) const {
    for (int r = 0; r < nv_; ++r) out[r] = pr_.c[r];
    for (int l = 0; l < nv_; ++l) {
      const double xl = x[l];
      if (xl == 0) continue;
      const double* col = pr_.q + static_cast<size_t>(l) * nv_;
      for (int r = 0; r < nv_; ++r) out[r] += col[r] * xl;
    }
  }

  double dual_tol(const double* x) const {
    double xs = 1;
    for (int l = 0; l < nv_; ++l) xs = std::max(xs, std::abs(x[l]));
    return kDualTol * std::max(qmax_ * xs * nv_ + cmax_, 1e-300);
  }

  // Keeps, in order (equalities first), the consistent and linearly independent entries of
  // state, active at x when x_feasible.
  void build_working_set(const double* x, bool x_feasible, int8_t* state) {
    ws_.clear();
    for (int pass = 0; pass < 2; ++pass)
      for (int j = 0; j < nc_; ++j) {
        if (pass == 0) {
          if (lo_[j] != hi_[j] || !std::isfinite(lo_[j])) continue;
          state[j] = kQpEquality;
        } else {
          if (state[j] == kQpEquality && lo_[j] != hi_[j]) state[j] = kQpFree;
          if (state[j] == kQpFree || state[j] == kQpEquality) continue;
          const double bound = state[j] == kQpLower ? lo_[j] : hi_[j];
          if (!std::isfinite(bound) ||
              (x_feasible && std::abs(dot_row(j, x) - bound) > ftol_)) {
            state[j] = kQpFree;
            continue;
          }
        }
        if (static_cast<int>(ws_.size()) < nv_ && independent(j))
          ws_.push_back(j);
        else
          state[j] = kQpFree;
      }
  }

  // Gram-Schmidt test of row j against the rows already in ws_ (orthonormal basis in u_).
  bool independent(int j) {
    const int k = static_cast<int>(ws_.size());
    double* v = &u_[static_cast<size_t>(k) * nv_];
    const double* r = &arow_[static_cast<size_t>(j) * nv_];
    std::copy(r, r + nv_, v);
    for (int rep = 0; rep < 2; ++rep)
      for (int l = 0; l < k; ++l) {
        const double* ql = &u_[static_cast<size_t>(l) * nv_];
        double s = 0;
        for (int i = 0; i < nv_; ++i) s += ql[i] * v[i];
        for (int i = 0; i < nv_; ++i) v[i] -= s * ql[i];
      }
    double s = 0;
    for (int i = 0; i < nv_; ++i) s += v[i] * v[i];
    s = std::sqrt(s);
    if (s <= kDependTol) return false;
    for (int i = 0; i < nv_; ++i) v[i] /= s;
    return true;
  }

  // Householder QR of the oriented working rows as columns: [rows]^T = qf [R; 0]; R's strict
  // upper part stays in mat_, its diagonal in rdiag_; b_ the oriented right-hand sides.
  void factor_working_set() {
    const int k = static_cast<int>(ws_.size());
    const int n = nv_;
    for (int l = 0; l < k; ++l) {
      const int j = ws_[l];
      const bool up = state_upper(j);
      const double sg = up ? -1.0 : 1.0;
      const double* r = &arow_[static_cast<size_t>(j) * n];
      for (int i = 0; i < n; ++i) mat_[i + static_cast<size_t>(l) * n] = sg * r[i];
      b_[l] = up ? -hi_[j] : lo_[j];
    }
    for (int l = 0; l < k; ++l) {
      double* col = &mat_[static_cast<size_t>(l) * n];
      double s = 0;
      for (int i = l; i < n; ++i) s += col[i] * col[i];
      const double nrm = std::sqrt(s);
      const double alpha = col[l] >= 0 ? -nrm : nrm;
      const double v0 = col[l] - alpha;
      const double vv = s - col[l] * col[l] + v0 * v0;
      col[l] = v0;
      beta_[l] = vv > 0 ? 2 / vv : 0;
      rdiag_[l] = alpha;
      for (int c = l + 1; c < k; ++c) {
        double* cc = &mat_[static_cast<size_t>(c) * n];
        double d = 0;
        for (int i = l; i < n; ++i) d += col[i] * cc[i];
        d *= beta_[l];
        for (int i = l; i < n; ++i) cc[i] -= d * col[i];
      }
    }
    for (int c = 0; c < n; ++c)
      for (int i = 0; i < n; ++i) qf_[i + static_cast<size_t>(c) * n] = i == c ? 1.0 : 0.0;
    for (int l = k - 1; l >= 0; --l) {
      const double* v = &mat_[static_cast<size_t>(l) * n];
      for (int c = l; c < n; ++c) {
        double* qc = &qf_[static_cast<size_t>(c) * n];
        double d = 0;
        for (int i = l; i < n; ++i) d += v[i] * qc[i];
        d *= beta_[l];
        for (int i = l; i < n; ++i) qc[i] -= d * v[i];
      }
    }
  }

  bool state_upper(int j) const { return cur_state_ && cur_state_[j] == kQpUpper; }

  // qz_ = Q Z (n x nz), h_ = Z^T Q Z factored: Cholesky in h_ (chol_ true) or eigenpairs.
  void reduced_hessian(int k) {
    const int n = nv_, nz = n - k;
    const double* z = &qf_[static_cast<size_t>(k) * n];
    for (int c = 0; c < nz; ++c) {
      double* out = &qz_[static_cast<size_t>(c) * n];
      std::fill(out, out + n, 0.0);
      for (int l = 0; l < n; ++l) {
        const double zl = z[l + static_cast<size_t>(c) * n];
        if (zl == 0) continue;
        const double* col = pr_.q + static_cast<size_t>(l) * n;
        for (int r = 0; r < n; ++r) out[r] += col[r] * zl;
      }
    }
    for (int c = 0; c < nz; ++c)
      for (int r = 0; r <= c; ++r) {
        const double* zr = &z[static_cast<size_t>(r) * n];
        const double* qc = &qz_[static_cast<size_t>(c) * n];
        double s = 0;
        for (int i = 0; i < n; ++i) s += zr[i] * qc[i];
        h_[r + static_cast<size_t>(c) * nz] = s;
        h_[c + static_cast<size_t>(r) * nz] = s;
      }
    const double tol = kRankTol * qnorm_;
    chol_ = nz > 0;
    for (int j = 0; j < nz && chol_; ++j) {
      double d = h_[j + static_cast<size_t>(j) * nz];
      for (int l = 0; l < j; ++l) d -= u_[j + static_cast<size_t>(l) * nz] * u_[j + static_cast<size_t>(l) * nz];
      if (!(d > 1e3 * tol) || d <= 0) {
        chol_ = false;
        break;
      }
      const double ljj = std::sqrt(d);
      u_[j + static_cast<size_t>(j) * nz] = ljj;
      for (int i = j + 1; i < nz; ++i) {
        double s = h_[i + static_cast<size_t>(j) * nz];
        for (int l = 0; l < j; ++l) s -= u_[i + static_cast<size_t>(l) * nz] * u_[j + static_cast<size_t>(l) * nz];
        u_[i + static_cast<size_t>(j) * nz] = s / ljj;
      }
    }
    if (!chol_ && nz > 0) {
      jacobi_eigen(nz, h_.data(), nz, w_.data(), u_.data(), nz);
    }
  }

  // out = -pinv(H) g; null (nz) = the component of g in null(H); returns its norm.
  double reduced_solve(int nz, const double* g, double* out, double* null) {
    if (nz == 0) return 0;
    if (chol_) {
      for (int i = 0; i < nz; ++i) {
        double s = g[i];
        for (int l = 0; l < i; ++l) s -= u_[i + static_cast<size_t>(l) * nz] * out[l];
        out[i] = s / u_[i + static_cast<size_t>(i) * nz];
      }
      for (int i = nz - 1; i >= 0; --i) {
        double s = out[i];
        for (int l = i + 1; l < nz; ++l) s -= u_[l + static_cast<size_t>(i) * nz] * out[l];
        out[i] = s / u_[i + static_cast<size_t>(i) * nz];
      }
      for (int i = 0; i < nz; ++i) {
        out[i] = -out[i];
        null[i] = 0;
      }
      return 0;
    }
    const double tol = kRankTol * qnorm_;
    std::fill(out, out + nz, 0.0);
    std::fill(null, null + nz, 0.0);
    double nn = 0;
    for (int e = 0; e < nz; ++e) {
      const double* ue = &u_[static_cast<size_t>(e) * nz];
      double s = 0;
      for (int i = 0; i < nz; ++i) s += ue[i] * g[i];
      if (w_[e] > tol) {
        const double f = -s / w_[e];
        for (int i = 0; i < nz; ++i) out[i] += f * ue[i];
      } else {
        nn += s * s;
        for (int i = 0; i < nz; ++i) null[i] += s * ue[i];
      }
    }
    return std::sqrt(nn);
  }

  // out (nz) = Z^T v.
  void project_z(int k, const double* v, double* out) const {
    for (int c = k; c < nv_; ++c) {
      const double* zc = &qf_[static_cast<size_t>(c) * nv_];
      double s = 0;
      for (int i = 0; i < nv_; ++i) s += zc[i] * v[i];
      out[c - k] = s;
    }
  }

  // out (n) = Z v.
  void lift_z(int k, const double* v, double* out) const {
    std::fill(out, out + nv_, 0.0);
    for (int c = k; c < nv_; ++c) {
      const double* zc = &qf_[static_cast<size_t>(c) * nv_];
      const double f = v[c - k];
      for (int i = 0; i < nv_; ++i) out[i] += f * zc[i];
    }
  }

  // Largest step in [0, 1] (any length for a ray) along p_ keeping the constraints off the
  // working set satisfied; the first blocking constraint (lowest index on ties).
  double ratio_test(const double* x, bool ray, int* block, int8_t* side) {
    double pn = 0;
    for (int r = 0; r < nv_; ++r) pn = std::max(pn, std::abs(p_[r]));
    double best = ray ? kInf : 1.0;
    double xs = 1;
    for (int r = 0; r < nv_; ++r) xs = std::max(xs, std::abs(x[r]));
    if (pn <= 1e-14 * xs && !ray) return best;
    for (int j = 0; j < nc_; ++j) {
      if (cur_state_[j] != kQpFree) continue;
      const double ap = dot_row(j, p_.data());
      if (std::abs(ap) <= 1e-10 * pn) continue;
      const double ax = dot_row(j, x);
      double t;
      int8_t sd;
      if (ap < 0) {
        if (!std::isfinite(lo_[j])) continue;
        t = std::max(0.0, (ax - lo_[j]) / -ap);
        sd = kQpLower;
      } else {
        if (!std::isfinite(hi_[j])) continue;
        t = std::max(0.0, (hi_[j] - ax) / ap);
        sd = kQpUpper;
      }
      if (t < best) {
        best = t;
        *block = j;
        *side = sd;
      }
    }
    if (*block >= 0 && static_cast<int>(ws_.size()) >= nv_) *block = -1;
    return best;
  }

  // Multipliers at the minimizer x on the working set: mu_ (order 1) and, where needed,
  // eta_ (order eps). Returns the position in ws_ of the constraint to drop, or -1.
  int choose_drop(const double* x, int k, int nz, const int8_t* state) {
    if (k == 0) return -1;
    gradient(x, tmp_.data());
    back_solve_y(k, tmp_.data(), mu_.data());
    const double gtol = dual_tol(x);
    int drop = -1;
    double worst = -gtol;
    bool weak = false;
    for (int l = 0; l < k; ++l) {
      if (state[ws_[l]] == kQpEquality) continue;
      if (mu_[l] < worst) {
        worst = mu_[l];
        drop = l;
      }
      if (std::abs(mu_[l]) <= gtol) weak = true;
    }
    if (drop >= 0 || !weak || !pr_.least_norm) return drop;
    if (eta_drops_ >= nc_) {  // capped: optimal at order 1, least norm not certified
      eta_capped_ = true;
      return drop;
    }
    // Order eps: r = x + Q Z w with H w = -Z^T x, then eta = R^-1 Y^T r.
    project_z(k, x, y_.data());
    reduced_solve(nz, y_.data(), zv_.data(), ev_.data());
    for (int r = 0; r < nv_; ++r) tmp_[r] = x[r];
    for (int c = 0; c < nz; ++c) {
      const double* qc = &qz_[static_cast<size_t>(c) * nv_];
      for (int r = 0; r < nv_; ++r) tmp_[r] += qc[r] * zv_[c];
    }
    back_solve_y(k, tmp_.data(), eta_.data());
    double xs = 1;
    for (int r = 0; r < nv_; ++r) xs = std::max(xs, std::abs(x[r]));
    double worst_eta = -kDualTol * xs;
    for (int l = 0; l < k; ++l) {
      if (state[ws_[l]] == kQpEquality || std::abs(mu_[l]) > gtol) continue;
      if (eta_[l] < worst_eta) {
        worst_eta = eta_[l];
        drop = l;
      }
    }
    eta_drops_ += drop >= 0;
    return drop;
  }

  // out = R^-1 Y^T v.
  void back_solve_y(int k, const double* v, double* out) const {
    for (int l = 0; l < k; ++l) {
      const double* yl = &qf_[static_cast<size_t>(l) * nv_];
      double s = 0;
      for (int i = 0; i < nv_; ++i) s += yl[i] * v[i];
      out[l] = s;
    }
    for (int i = k - 1; i >= 0; --i) {
      double s = out[i];
      for (int l = i + 1; l < k; ++l) s -= mat_[i + static_cast<size_t>(l) * nv_] * out[l];
      out[i] = s / rdiag_[i];
    }
  }

  int nv_ = 0, nc_ = 0;
  double ftol_ = 0, qnorm_ = 0, qmax_ = 0, cmax_ = 0;
  bool chol_ = false;
  int eta_drops_ = 0;  // order-eps drops in this run, capped at nc_ against rounding cycles
  bool eta_capped_ = false;  // the cap ended a run that the order-eps test had not finished

 public:
  /// The last run ended Optimal only because the order-eps drops hit their cap.
  bool refinement_capped() const { return eta_capped_; }

 private:
  CoreProblem pr_;
  const int8_t* cur_state_ = nullptr;
  std::vector<double> arow_, lo_, hi_, norm_;
  std::vector<double> mat_, qf_, qz_, h_, u_;
  std::vector<double> beta_, rdiag_, b_, y_, xp_, g_, xw_, p_, mu_, eta_, ev_, zv_, w_, tmp_;
  std::vector<int> ws_;
};

double clean_lower(double v) { return std::isnan(v) ? -kInf : v; }
double clean_upper(double v) { return std::isnan(v) ? kInf : v; }

// Replaces a crossed pair by its midpoint (or the finite end).
void uncross(double& lo, double& hi) {
  if (lo <= hi) return;
  const double mid = std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi)
                     : std::isfinite(lo)                    ? lo
                     : std::isfinite(hi)                    ? hi
                                                            : 0.0;
  lo = hi = mid;
}

}  // namespace

std::string check_qp_bounds(const QpProblem& p) {
  std::ostringstream msg;
  const size_t n = static_cast<size_t>(p.n), m = static_cast<size_t>(p.m);
  for (size_t l = 0; p.q && l < n * n; ++l)
    if (std::isnan(p.q[l])) return (msg << "q[" << l << "] is NaN", msg.str());
  for (size_t i = 0; p.c && i < n; ++i)
    if (std::isnan(p.c[i])) return (msg << "c[" << i << "] is NaN", msg.str());
  for (size_t l = 0; p.a && l < m * n; ++l)
    if (std::isnan(p.a[l])) return (msg << "a[" << l << "] is NaN", msg.str());
  for (size_t i = 0; i < n; ++i) {
    const double lo = p.lb ? p.lb[i] : -kInf, hi = p.ub ? p.ub[i] : kInf;
    if (std::isnan(lo) || std::isnan(hi)) return (msg << "bound " << i << " is NaN", msg.str());
    if (lo > hi) return (msg << "bound " << i << ": lb " << lo << " > ub " << hi, msg.str());
  }
  for (size_t i = 0; i < m; ++i) {
    const double lo = p.a_lo ? p.a_lo[i] : -kInf, hi = p.a_hi ? p.a_hi[i] : kInf;
    if (std::isnan(lo) || std::isnan(hi)) return (msg << "row " << i << " limit is NaN", msg.str());
    if (lo > hi) return (msg << "row " << i << ": a_lo " << lo << " > a_hi " << hi, msg.str());
  }
  return {};
}

struct QpSolver::Impl {
  Core core;
  int n = -1, m = -1, allocations = 0;
  bool have_state = false;
  std::vector<int8_t> bstate, rstate, state, init, estate;
  std::vector<double> mult, emult, lb, ub, lo, hi, lo2, hi2, x0;
  std::vector<double> qe, ce, lbe, ube, ae, xe;

  void size(int nn, int mm) {
    if (nn == n && mm == m) return;
    n = nn;
    m = mm;
    ++allocations;
    have_state = false;
    const int ne = n + m;
    core.reserve(ne, ne + m);
    bstate.assign(n, 0);
    rstate.assign(m, 0);
    state.assign(n + m, 0);
    init.assign(n + m, 0);
    estate.assign(ne + m, 0);
    mult.assign(n + m, 0);
    emult.assign(ne + m, 0);
    for (auto* v : {&lb, &ub, &x0}) v->assign(n, 0);
    for (auto* v : {&lo, &hi, &lo2, &hi2}) v->assign(m, 0);
    qe.assign(static_cast<size_t>(ne) * ne, 0);
    ce.assign(ne, 0);
    lbe.assign(ne, 0);
    ube.assign(ne, 0);
    ae.assign(static_cast<size_t>(m) * ne, 0);
    xe.assign(ne, 0);
  }

  double feas_tol(const QpProblem& p) const {
    double s = 1;
    for (int i = 0; i < n; ++i)
      for (double v : {lb[i], ub[i]})
        if (std::isfinite(v)) s = std::max(s, std::abs(v));
    for (int i = 0; i < m; ++i) {
      double an = 0;
      for (int l = 0; l < n; ++l) an += p.a[i + static_cast<size_t>(l) * m] * p.a[i + static_cast<size_t>(l) * m];
      an = std::sqrt(an);
      if (an == 0) continue;
      for (double v : {lo[i], hi[i]})
        if (std::isfinite(v)) s = std::max(s, std::abs(v) / an);
    }
    return kFeasTol * s;
  }
};

QpSolver::QpSolver() : impl_(std::make_unique<Impl>()) {}
QpSolver::~QpSolver() = default;
QpSolver::QpSolver(QpSolver&&) noexcept = default;
QpSolver& QpSolver::operator=(QpSolver&&) noexcept = default;

void QpSolver::set_working_set(int n, int m, const int8_t* bounds, const int8_t* rows) {
  Impl& s = *impl_;
  s.size(n, m);
  std::copy(bounds, bounds + n, s.bstate.begin());
  std::copy(rows, rows + m, s.rstate.begin());
  s.have_state = true;
}

QpResult QpSolver::solve(const QpProblem& p, double* x, bool warm_start) {
  Impl& s = *impl_;
  s.size(p.n, p.m);
  const int n = p.n, m = p.m;
  const bool warm = warm_start && s.have_state;
  for (int i = 0; i < n; ++i) {
    s.lb[i] = clean_lower(p.lb ? p.lb[i] : -kInf);
    s.ub[i] = clean_upper(p.ub ? p.ub[i] : kInf);
    uncross(s.lb[i], s.ub[i]);
  }
  for (int i = 0; i < m; ++i) {
    s.lo[i] = clean_lower(p.a_lo ? p.a_lo[i] : -kInf);
    s.hi[i] = clean_upper(p.a_hi ? p.a_hi[i] : kInf);
    uncross(s.lo[i], s.hi[i]);
  }
  const double ftol = s.feas_tol(p);
  for (int i = 0; i < n; ++i) s.init[i] = warm ? s.bstate[i] : kQpFree;
  for (int i = 0; i < m; ++i) s.init[n + i] = warm ? s.rstate[i] : kQpFree;
  const int max_iter = 10 * (2 * n + 2 * m) + 50;

  CoreProblem prob{n, m, p.q, p.c, s.lb.data(), s.ub.data(), p.a, s.lo.data(), s.hi.data(), p.least_norm};
  Core& core = s.core;
  core.prepare(prob, ftol);
  QpResult res;
  bool shifted = false;
  std::copy(s.init.begin(), s.init.end(), s.state.begin());
  CoreStatus st = core.run(x, false, s.state.data(), s.mult.data(), max_iter, &res.iterations);
  if (st == CoreStatus::NeedStart) {
    for (int i = 0; i < n; ++i) s.x0[i] = std::clamp(warm ? x[i] : 0.0, s.lb[i], s.ub[i]);
    std::copy(s.init.begin(), s.init.end(), s.state.begin());
    if (core.feasible(s.x0.data())) {
      std::copy(s.x0.begin(), s.x0.end(), x);
      st = core.run(x, true, s.state.data(), s.mult.data(), max_iter, &res.iterations);
    } else {
      // Phase 1: min 1/2 ||s||^2 over (x, s) with lb <= x <= ub, lo <= A x + s <= hi.
      const int ne = n + m;
      std::fill(s.qe.begin(), s.qe.end(), 0.0);
      for (int i = 0; i < m; ++i) s.qe[(n + i) + static_cast<size_t>(n + i) * ne] = 1;
      std::fill(s.ce.begin(), s.ce.end(), 0.0);
      for (int i = 0; i < n; ++i) {
        s.lbe[i] = s.lb[i];
        s.ube[i] = s.ub[i];
        s.xe[i] = s.x0[i];
      }
      std::fill(s.ae.begin(), s.ae.end(), 0.0);
      for (int i = 0; i < m; ++i) {
        s.lbe[n + i] = -kInf;
        s.ube[n + i] = kInf;
        for (int l = 0; l < n; ++l) s.ae[i + static_cast<size_t>(l) * m] = p.a[i + static_cast<size_t>(l) * m];
        s.ae[i + static_cast<size_t>(n + i) * m] = 1;
      }
      std::fill(s.estate.begin(), s.estate.end(), kQpFree);
      for (int i = 0; i < n; ++i) s.estate[i] = s.init[i];
      for (int i = 0; i < m; ++i) {
        double ax = 0;
        for (int l = 0; l < n; ++l) ax += p.a[i + static_cast<size_t>(l) * m] * s.x0[l];
        const double pr = std::clamp(ax, s.lo[i], s.hi[i]);
        s.xe[n + i] = pr - ax;
        s.estate[ne + i] = pr > ax ? kQpLower : pr < ax ? kQpUpper : s.init[n + i];
      }
      CoreProblem eprob{ne, m, s.qe.data(), s.ce.data(), s.lbe.data(), s.ube.data(), s.ae.data(),
                        s.lo.data(), s.hi.data()};
      core.prepare(eprob, ftol);
      const int emax = 10 * (2 * ne + 2 * m) + 50;
      st = core.run(s.xe.data(), true, s.estate.data(), s.emult.data(), emax, &res.iterations);
      shifted = false;
      for (int i = 0; i < m; ++i) {
        double an = 0;
        for (int l = 0; l < n; ++l) an += p.a[i + static_cast<size_t>(l) * m] * p.a[i + static_cast<size_t>(l) * m];
        const double v = s.xe[n + i];
        if (std::abs(v) > 10 * ftol * std::max(std::sqrt(an), 1e-300)) shifted = true;
      }
      for (int i = 0; i < m; ++i) {
        s.lo2[i] = s.lo[i] - (shifted ? s.xe[n + i] : 0.0);
        s.hi2[i] = s.hi[i] - (shifted ? s.xe[n + i] : 0.0);
        if (s.lo[i] == s.hi[i]) s.hi2[i] = s.lo2[i];
      }
      std::copy(s.xe.begin(), s.xe.begin() + n, x);
      for (int i = 0; i < n; ++i) s.state[i] = s.estate[i];
      for (int i = 0; i < m; ++i) s.state[n + i] = s.estate[ne + i];
      CoreProblem prob2{n, m, p.q, p.c, s.lb.data(), s.ub.data(), p.a, s.lo2.data(), s.hi2.data()};
      core.prepare(prob2, 10 * ftol);
          if (st != CoreStatus::MaxIterations)
        st = core.run(x, true, s.state.data(), s.mult.data(), max_iter, &res.iterations);
    }
  }
  for (int i = 0; i < n; ++i) s.bstate[i] = s.state[i];
  for (int i = 0; i < m; ++i) s.rstate[i] = s.state[n + i];
  s.have_state = true;

  double f = 0, v2 = 0;
  for (int j = 0; j < n; ++j) {
    double qx = 0;
    for (int i = 0; i < n; ++i) qx += p.q[i + static_cast<size_t>(j) * n] * x[i];
    f += x[j] * (0.5 * qx + p.c[j]);
    const double lo = p.lb ? p.lb[j] : -kInf, hi = p.ub ? p.ub[j] : kInf;
    const double d = std::max({0.0, lo - x[j], x[j] - hi});
    if (std::isfinite(d)) v2 += d * d;
  }
  for (int i = 0; i < m; ++i) {
    double ax = 0;
    for (int l = 0; l < n; ++l) ax += p.a[i + static_cast<size_t>(l) * m] * x[l];
    const double lo = p.a_lo ? p.a_lo[i] : -kInf, hi = p.a_hi ? p.a_hi[i] : kInf;
    const double d = std::max({0.0, lo - ax, ax - hi});
    if (std::isfinite(d)) v2 += d * d;
  }
  res.objective = f;
  res.violation = std::sqrt(v2);
  res.status = st == CoreStatus::Optimal     ? QpStatus::Optimal
               : st == CoreStatus::Unbounded ? QpStatus::Unbounded
                                             : QpStatus::MaxIterations;
  bool crossed = false;
  for (int i = 0; i < n; ++i) crossed |= p.lb && p.ub && p.lb[i] > p.ub[i];
  for (int i = 0; i < m; ++i) crossed |= p.a_lo && p.a_hi && p.a_lo[i] > p.a_hi[i];
  if (st == CoreStatus::Optimal && (shifted || crossed)) res.status = QpStatus::Infeasible;
  else if (st == CoreStatus::Optimal && core.refinement_capped()) res.status = QpStatus::NotLeastNorm;
  return res;
}

const char* qp_status_name(QpStatus s) {
  switch (s) {
    case QpStatus::Optimal: return "optimal";
    case QpStatus::Infeasible: return "infeasible";
    case QpStatus::Unbounded: return "unbounded";
    case QpStatus::MaxIterations: return "max_iterations";
    case QpStatus::NotLeastNorm: return "not_least_norm";
  }
  return "unknown";
}

const std::vector<int8_t>& QpSolver::bound_state() const { return impl_->bstate; }
const std::vector<int8_t>& QpSolver::row_state() const { return impl_->rstate; }
const double* QpSolver::multipliers_bounds() const { return impl_->mult.data(); }
const double* QpSolver::multipliers_rows() const { return impl_->mult.data() + impl_->n; }
int QpSolver::workspace_allocations() const { return impl_->allocations; }

}  // namespace tendril::solvers
