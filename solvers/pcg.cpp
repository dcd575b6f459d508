#include "solvers/pcg.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tendril::solvers {

namespace {

// Fixed blocking of every vector operation: reductions sum per-block partials in block order.
constexpr int32_t kBlock = 4096;

int32_t block_count(int32_t n) { return (n + kBlock - 1) / kBlock; }

// Calls f(begin, end) for each block, in parallel when there are several.
template <class F>
void for_blocks(int32_t n, const F& f) {
  const int32_t nb = block_count(n);
  if (nb <= 1) {
    if (n > 0) f(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int32_t>(0, nb, 1), [&](const tbb::blocked_range<int32_t>& r) {
    for (int32_t b = r.begin(); b != r.end(); ++b) f(b * kBlock, std::min(n, (b + 1) * kBlock));
  });
}

// Sum over blocks of g(begin, end), deterministic: partials are added in block order.
template <class G>
double reduce_blocks(int32_t n, std::vector<double>& partial, const G& g) {
  const int32_t nb = block_count(n);
  partial.resize(nb);
  for_blocks(n, [&](int32_t begin, int32_t end) { partial[begin / kBlock] = g(begin, end); });
  double sum = 0;
  for (int32_t b = 0; b < nb; ++b) sum += partial[b];
  return sum;
}

double dot(int32_t n, const double* a, const double* b, std::vector<double>& partial) {
  return reduce_blocks(n, partial, [&](int32_t begin, int32_t end) {
    double s = 0;
    for (int32_t i = begin; i < end; ++i) s += a[i] * b[i];
    return s;
  });
}

}  // namespace

SymCscOperator::SymCscOperator(const CscPattern& pattern) : pattern_(&pattern) {
  validate_pattern(pattern);
  const int32_t n = pattern.n;
  lower_colptr_.assign(n + 1, 0);
  for (int32_t j = 0; j < n; ++j)
    for (int32_t k = pattern.colptr[j]; k < pattern.colptr[j + 1]; ++k)
      if (pattern.rowind[k] != j) ++lower_colptr_[pattern.rowind[k] + 1];
  for (int32_t i = 0; i < n; ++i) lower_colptr_[i + 1] += lower_colptr_[i];
  lower_rowind_.resize(lower_colptr_[n]);
  lower_src_.resize(lower_colptr_[n]);
  std::vector<int32_t> next(lower_colptr_.begin(), lower_colptr_.end() - 1);
  for (int32_t j = 0; j < n; ++j)  // columns in increasing order: rows of each lower column sorted
    for (int32_t k = pattern.colptr[j]; k < pattern.colptr[j + 1]; ++k) {
      const int32_t i = pattern.rowind[k];
      if (i == j) continue;
      lower_rowind_[next[i]] = j;
      lower_src_[next[i]++] = k;
    }
}

void SymCscOperator::apply(const double* x, double* y) const {
  if (!values_) throw std::logic_error("SymCscOperator::apply before set_values");
  const CscPattern& p = *pattern_;
  const double* v = values_;
  for_blocks(p.n, [&](int32_t begin, int32_t end) {
    for (int32_t i = begin; i < end; ++i) {
      double s = 0;
      for (int32_t k = p.colptr[i]; k < p.colptr[i + 1]; ++k) s += v[k] * x[p.rowind[k]];
      for (int32_t k = lower_colptr_[i]; k < lower_colptr_[i + 1]; ++k) s += v[lower_src_[k]] * x[lower_rowind_[k]];
      y[i] = s;
    }
  });
}

void JacobiPreconditioner::set_diagonal(const double* diag, int32_t n) {
  inv_diag_.resize(n);
  for (int32_t i = 0; i < n; ++i) {
    if (!(diag[i] > 0) || !std::isfinite(diag[i]))
      throw std::invalid_argument("JacobiPreconditioner: diagonal entry " + std::to_string(i) + " is not positive");
    inv_diag_[i] = 1.0 / diag[i];
  }
}

void JacobiPreconditioner::apply(const double* r, double* z) const {
  const double* d = inv_diag_.data();
  for_blocks(static_cast<int32_t>(inv_diag_.size()), [&](int32_t begin, int32_t end) {
    for (int32_t i = begin; i < end; ++i) z[i] = d[i] * r[i];
  });
}

PcgResult pcg_solve(const LinearOperator& a, const Preconditioner& m, const double* b, double* x,
                    const PcgOptions& options, PcgWorkspace& work) {
  const int32_t n = a.n();
  for (auto* v : {&work.r, &work.z, &work.p, &work.q}) v->resize(n);
  double *r = work.r.data(), *z = work.z.data(), *p = work.p.data(), *q = work.q.data();
  PcgResult result;

  const double bnorm = std::sqrt(dot(n, b, b, work.partial));
  if (!std::isfinite(bnorm)) return result;
  if (bnorm == 0) {
    for_blocks(n, [&](int32_t begin, int32_t end) { std::fill(x + begin, x + end, 0.0); });
    result.converged = true;
    return result;
  }

  a.apply(x, q);
  double rr = reduce_blocks(n, work.partial, [&](int32_t begin, int32_t end) {
    double s = 0;
    for (int32_t i = begin; i < end; ++i) {
      r[i] = b[i] - q[i];
      s += r[i] * r[i];
    }
    return s;
  });
  result.rel_residual = std::sqrt(rr) / bnorm;
  if (!std::isfinite(result.rel_residual)) return result;
  if (result.rel_residual <= options.rel_tolerance) {
    result.converged = true;
    return result;
  }

  m.apply(r, z);
  double rz = dot(n, r, z, work.partial);
  for_blocks(n, [&](int32_t begin, int32_t end) { std::copy(z + begin, z + end, p + begin); });

  for (int it = 1; it <= options.max_iterations; ++it) {
    if (!(rz > 0) || !std::isfinite(rz)) return result;  // preconditioner not SPD, or NaN
    a.apply(p, q);
    const double pq = dot(n, p, q, work.partial);
    if (!(pq > 0) || !std::isfinite(pq)) return result;  // operator not SPD, or NaN
    const double alpha = rz / pq;
    rr = reduce_blocks(n, work.partial, [&](int32_t begin, int32_t end) {
      double s = 0;
      for (int32_t i = begin; i < end; ++i) {
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
        s += r[i] * r[i];
      }
      return s;
    });
    result.iterations = it;
    result.rel_residual = std::sqrt(rr) / bnorm;
    if (!std::isfinite(result.rel_residual)) return result;
    if (result.rel_residual <= options.rel_tolerance) {
      result.converged = true;
      return result;
    }
    m.apply(r, z);
    const double rz_next = dot(n, r, z, work.partial);
    const double beta = rz_next / rz;
    rz = rz_next;
    for_blocks(n, [&](int32_t begin, int32_t end) {
      for (int32_t i = begin; i < end; ++i) p[i] = z[i] + beta * p[i];
    });
  }
  return result;
}

}  // namespace tendril::solvers
