#include "solvers/supernodal.hpp"

// Eigen's GEMM must not open OpenMP teams inside TBB workers.
#ifndef EIGEN_DONT_PARALLELIZE
#define EIGEN_DONT_PARALLELIZE
#endif
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace tendril::solvers::detail {

namespace {

using Panel = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using ConstPanel = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

// Supernodes up to this many columns factor their whole panel (diagonal block and the rows
// below) in one right-looking column sweep with contiguous, vectorized column updates; wider
// ones use Eigen's blocked LL^T on the diagonal block and a triangular solve for the rest.
// bench_factorization, Diamond: Eigen's OnTheRight triangular solve was 17% of the
// factorization at a mean width of 12 columns.
constexpr int32_t kColumnSweepMaxWidth = 32;

// L of the nsrow x nscol panel x (leading dimension nsrow) in place; -1 or the failed column.
int32_t factor_panel_columns(double* x, int32_t nsrow, int32_t nscol) {
  for (int32_t j = 0; j < nscol; ++j) {
    double* cj = x + int64_t(j) * nsrow;
    const double d = cj[j];
    if (!(d > 0) || !std::isfinite(d)) return j;
    const double root = std::sqrt(d), inv = 1.0 / root;
    cj[j] = root;
    for (int32_t i = j + 1; i < nsrow; ++i) cj[i] *= inv;
    for (int32_t k = j + 1; k < nscol; ++k) {
      double* ck = x + int64_t(k) * nsrow;
      const double f = cj[k];
      for (int32_t i = k; i < nsrow; ++i) ck[i] -= f * cj[i];
    }
  }
  return -1;
}

int32_t factor_panel(double* x, int32_t nsrow, int32_t nscol, dense::Pack pack) {
  if (nscol <= kColumnSweepMaxWidth) return factor_panel_columns(x, nsrow, nscol);
  return int32_t(dense::panel_llt(x, nsrow, nscol, pack));
}

}  // namespace

SupernodalPlan make_supernodal_plan(int32_t nsuper, const int32_t* super, const int32_t* pi, const int32_t* s,
                                    const CscPattern& lower, const std::vector<int32_t>& a_scatter) {
  SupernodalPlan p;
  const int32_t n = lower.n;
  p.n = n;
  p.nsuper = nsuper;
  p.super.assign(super, super + nsuper + 1);
  p.rowptr.assign(pi, pi + nsuper + 1);
  p.rows.assign(s, s + pi[nsuper]);
  if (p.super[nsuper] != n) throw std::runtime_error("supernodal plan: the supernodes do not cover the matrix");

  std::vector<int32_t> col_super(n);
  p.xptr.assign(nsuper + 1, 0);
  for (int32_t t = 0; t < nsuper; ++t) {
    const int32_t nscol = super[t + 1] - super[t], nsrow = pi[t + 1] - pi[t];
    for (int32_t k = super[t]; k < super[t + 1]; ++k) col_super[k] = t;
    for (int32_t j = 0; j < nscol; ++j)
      if (s[pi[t] + j] != super[t] + j) throw std::runtime_error("supernodal plan: a supernode's rows do not start with its columns");
    p.xptr[t + 1] = p.xptr[t] + int64_t(nsrow) * nscol;
    p.max_below = std::max<std::size_t>(p.max_below, std::size_t(nsrow - nscol));
  }

  // The updates, bucketed by target in increasing source order (a fixed summation order).
  struct Raw {
    int32_t target, source, first, ncols;
  };
  std::vector<Raw> raw;
  for (int32_t d = 0; d < nsuper; ++d) {
    const int32_t nscol = super[d + 1] - super[d], r0 = pi[d], r1 = pi[d + 1];
    for (int32_t i = r0 + nscol; i < r1;) {
      const int32_t t = col_super[s[i]];
      int32_t j = i;
      while (j < r1 && s[j] < super[t + 1]) ++j;
      raw.push_back({t, d, i - r0, j - i});
      i = j;
    }
  }
  p.uptr.assign(nsuper + 1, 0);
  for (const Raw& r : raw) ++p.uptr[r.target + 1];
  for (int32_t t = 0; t < nsuper; ++t) p.uptr[t + 1] += p.uptr[t];
  p.updates.resize(raw.size());
  {
    std::vector<int32_t> next(p.uptr.begin(), p.uptr.end() - 1);
    for (const Raw& r : raw) {
      SupernodalUpdate& u = p.updates[next[r.target]++];
      u.source = r.source;
      u.first = r.first;
      u.ncols = r.ncols;
      u.nrows = (pi[r.source + 1] - pi[r.source]) - r.first;
    }
  }
  std::vector<int32_t> map(n, -1);
  for (int32_t t = 0; t < nsuper; ++t) {
    for (int32_t i = pi[t]; i < pi[t + 1]; ++i) map[s[i]] = i - pi[t];
    for (int32_t k = p.uptr[t]; k < p.uptr[t + 1]; ++k) {
      SupernodalUpdate& u = p.updates[k];
      const int32_t* src = s + pi[u.source] + u.first;
      bool contiguous = true;
      for (int32_t i = 0; i < u.nrows; ++i) {
        if (map[src[i]] < 0) throw std::runtime_error("supernodal plan: an update row is missing from its target");
        contiguous = contiguous && map[src[i]] == map[src[0]] + i;
      }
      u.rel0 = map[src[0]];
      u.contiguous = contiguous;
      u.rel_offset = contiguous ? -1 : int64_t(p.rel.size());
      if (!contiguous) {
        for (int32_t i = 0; i < u.nrows; ++i) p.rel.push_back(map[src[i]]);
        p.update_buffer = std::max<std::size_t>(p.update_buffer, std::size_t(u.nrows) * std::size_t(u.ncols));
      }
      const double ndcol = super[u.source + 1] - super[u.source];
      p.pack.cover(dense::gemm_nt_pack(u.nrows, u.ncols, int64_t(ndcol)));
      p.flops += ndcol * u.ncols * (u.nrows - 0.5 * (u.ncols - 1));
    }
    for (int32_t i = pi[t]; i < pi[t + 1]; ++i) map[s[i]] = -1;
    const double nscol = super[t + 1] - super[t], nsrow = pi[t + 1] - pi[t];
    if (nscol > kColumnSweepMaxWidth) p.pack.cover(dense::panel_llt_pack(int64_t(nsrow), int64_t(nscol)));
    p.flops += nscol * nscol * nscol / 6 + (nsrow - nscol) * nscol * nscol / 2;
  }

  // Entry q of `lower` (row >= column, both permuted) -> its place in the panel of its column.
  std::vector<int64_t> lower_to_x(lower.nnz());
  for (int32_t j = 0; j < n; ++j) {
    const int32_t t = col_super[j];
    for (int32_t i = pi[t]; i < pi[t + 1]; ++i) map[s[i]] = i - pi[t];
    const int64_t base = p.xptr[t] + int64_t(j - super[t]) * (pi[t + 1] - pi[t]);
    for (int32_t q = lower.colptr[j]; q < lower.colptr[j + 1]; ++q) {
      if (map[lower.rowind[q]] < 0) throw std::runtime_error("supernodal plan: a matrix entry is outside the factor's pattern");
      lower_to_x[q] = base + map[lower.rowind[q]];
    }
    for (int32_t i = pi[t]; i < pi[t + 1]; ++i) map[s[i]] = -1;
  }
  p.a_to_x.resize(a_scatter.size());
  for (std::size_t q = 0; q < a_scatter.size(); ++q) p.a_to_x[q] = lower_to_x[a_scatter[q]];
  return p;
}

int32_t supernodal_factorize(const SupernodalPlan& p, const double* a, double* lx, double* work) {
  std::memset(lx, 0, sizeof(double) * std::size_t(p.xsize()));
  const std::size_t nnz = p.a_to_x.size();
  for (std::size_t q = 0; q < nnz; ++q) lx[p.a_to_x[q]] = a[q];

  const dense::Pack pack{work + SupernodalPlan::round8(p.update_buffer),
                         work + SupernodalPlan::round8(p.update_buffer) + SupernodalPlan::round8(p.pack.a), p.pack};
  for (int32_t t = 0; t < p.nsuper; ++t) {
    const int32_t k1 = p.super[t], nscol = p.super[t + 1] - k1, nsrow = p.rowptr[t + 1] - p.rowptr[t];
    double* x = lx + p.xptr[t];
    for (int32_t k = p.uptr[t]; k < p.uptr[t + 1]; ++k) {
      const SupernodalUpdate& u = p.updates[k];
      const int32_t d = u.source, dcol = p.super[d + 1] - p.super[d], drow = p.rowptr[d + 1] - p.rowptr[d];
      const double* l1 = lx + p.xptr[d] + u.first;  // u.nrows x dcol; its top u.ncols rows are L2
      if (u.contiguous) {
        dense::gemm_nt(u.nrows, u.ncols, dcol, l1, drow, l1, drow, x + u.rel0 + int64_t(u.rel0) * nsrow, nsrow, false, pack);
      } else {
        dense::gemm_nt(u.nrows, u.ncols, dcol, l1, drow, l1, drow, work, u.nrows, true, pack);
        const int32_t* rel = p.rel.data() + u.rel_offset;
        for (int32_t j = 0; j < u.ncols; ++j) {
          double* col = x + int64_t(rel[j]) * nsrow;
          const double* cj = work + int64_t(j) * u.nrows;
          for (int32_t i = j; i < u.nrows; ++i) col[rel[i]] -= cj[i];
        }
      }
    }
    const int32_t failed = factor_panel(x, nsrow, nscol, pack);
    if (failed >= 0) return k1 + failed;
  }
  return -1;
}

namespace {

using ConstVec = Eigen::Map<const Eigen::VectorXd>;

// One right-hand side through narrow supernode t (forward): ys := L11^-1 ys, then the rows
// below get -= L21 ys (t = work, nb entries).
inline void forward_column(const double* x, int32_t nsrow, int32_t nscol, const int32_t* rows, double* yc,
                           double* ys, double* tmp) {
  for (int32_t j = 0; j < nscol; ++j) {
    const double* lj = x + int64_t(j) * nsrow;
    const double v = ys[j] / lj[j];
    ys[j] = v;
    for (int32_t i = j + 1; i < nscol; ++i) ys[i] -= lj[i] * v;
  }
  const int32_t nb = nsrow - nscol;
  if (nb == 0) return;
  for (int32_t i = 0; i < nb; ++i) tmp[i] = 0;
  for (int32_t j = 0; j < nscol; ++j) {
    const double* lj = x + int64_t(j) * nsrow + nscol;
    const double v = ys[j];
    for (int32_t i = 0; i < nb; ++i) tmp[i] += lj[i] * v;
  }
  for (int32_t i = 0; i < nb; ++i) yc[rows[i]] -= tmp[i];
}

// One right-hand side through narrow supernode t (backward): ys -= L21^T y(rows), then
// ys := L11^-T ys (g = work, nb entries).
inline void backward_column(const double* x, int32_t nsrow, int32_t nscol, const int32_t* rows, const double* yc,
                            double* ys, double* g) {
  const int32_t nb = nsrow - nscol;
  if (nb > 0) {
    for (int32_t i = 0; i < nb; ++i) g[i] = yc[rows[i]];
    const ConstVec gv(g, nb);
    for (int32_t j = 0; j < nscol; ++j) ys[j] -= ConstVec(x + int64_t(j) * nsrow + nscol, nb).dot(gv);
  }
  for (int32_t j = nscol - 1; j >= 0; --j) {
    const double* lj = x + int64_t(j) * nsrow;
    double v = ys[j];
    for (int32_t i = j + 1; i < nscol; ++i) v -= lj[i] * ys[i];
    ys[j] = v / lj[j];
  }
}

}  // namespace

void supernodal_forward(const SupernodalPlan& p, const double* lx, double* y, int nrhs, double* work) {
  const int32_t n = p.n;
  for (int32_t t = 0; t < p.nsuper; ++t) {
    const int32_t k1 = p.super[t], nscol = p.super[t + 1] - k1, nsrow = p.rowptr[t + 1] - p.rowptr[t];
    const double* x = lx + p.xptr[t];
    const int32_t* rows = p.rows.data() + p.rowptr[t] + nscol;
    if (nscol <= kColumnSweepMaxWidth) {  // per right-hand side; zero blocks skipped column by column
      for (int c = 0; c < nrhs; ++c) {
        double* yc = y + int64_t(c) * n;
        double* ys = yc + k1;
        bool zero = true;
        for (int32_t j = 0; j < nscol && zero; ++j) zero = ys[j] == 0.0;
        if (!zero) forward_column(x, nsrow, nscol, rows, yc, ys, work);
      }
      continue;
    }
    // Column by column, with Eigen's vector kernels (triangular solve, GEMV): its matrix kernels
    // pack panels above 128 KiB into heap blocks (EIGEN_STACK_ALLOCATION_LIMIT), and the solves
    // must not allocate (tests/alloc).
    const ConstPanel diag(x, nscol, nscol, Eigen::OuterStride<>(nsrow));
    const int32_t nb = nsrow - nscol;
    const ConstPanel below(x + nscol, nb, nscol, Eigen::OuterStride<>(nsrow));
    for (int c = 0; c < nrhs; ++c) {
      double* yc = y + int64_t(c) * n;
      Eigen::Map<Eigen::VectorXd> ys(yc + k1, nscol);
      if (ys.isZero(0.0)) continue;
      diag.triangularView<Eigen::Lower>().solveInPlace(ys);
      if (nb == 0) continue;
      Eigen::Map<Eigen::VectorXd> tmp(work, nb);
      tmp.noalias() = below * ys;
      for (int32_t i = 0; i < nb; ++i) yc[rows[i]] -= work[i];
    }
  }
}

void supernodal_backward(const SupernodalPlan& p, const double* lx, double* y, int nrhs, double* work) {
  const int32_t n = p.n;
  for (int32_t t = p.nsuper - 1; t >= 0; --t) {
    const int32_t k1 = p.super[t], nscol = p.super[t + 1] - k1, nsrow = p.rowptr[t + 1] - p.rowptr[t];
    const double* x = lx + p.xptr[t];
    const int32_t* rows = p.rows.data() + p.rowptr[t] + nscol;
    if (nscol <= kColumnSweepMaxWidth) {
      for (int c = 0; c < nrhs; ++c) {
        double* yc = y + int64_t(c) * n;
        backward_column(x, nsrow, nscol, rows, yc, yc + k1, work);
      }
      continue;
    }
    // column by column, as in supernodal_forward
    const int32_t nb = nsrow - nscol;
    const ConstPanel below(x + nscol, nb, nscol, Eigen::OuterStride<>(nsrow));
    const ConstPanel diag(x, nscol, nscol, Eigen::OuterStride<>(nsrow));
    for (int c = 0; c < nrhs; ++c) {
      double* yc = y + int64_t(c) * n;
      Eigen::Map<Eigen::VectorXd> ys(yc + k1, nscol);
      if (nb > 0) {
        for (int32_t i = 0; i < nb; ++i) work[i] = yc[rows[i]];
        const Eigen::Map<const Eigen::VectorXd> g(work, nb);
        ys.noalias() -= below.transpose() * g;
      }
      diag.transpose().triangularView<Eigen::Upper>().solveInPlace(ys);
    }
  }
}

void supernodal_diagonal_range(const SupernodalPlan& p, const double* lx, double& lo, double& hi) {
  lo = INFINITY;
  hi = 0;
  for (int32_t t = 0; t < p.nsuper; ++t) {
    const int32_t nscol = p.super[t + 1] - p.super[t], nsrow = p.rowptr[t + 1] - p.rowptr[t];
    const double* x = lx + p.xptr[t];
    for (int32_t j = 0; j < nscol; ++j) {
      const double v = std::abs(x[int64_t(j) * nsrow + j]);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
}

}  // namespace tendril::solvers::detail
