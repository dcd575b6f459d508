#include "solvers/sparse.hpp"

#include <stdexcept>
#include <string>

namespace tendril::solvers {

void validate_pattern(const CscPattern& pattern) {
  const int32_t n = pattern.n;
  if (n < 0 || pattern.colptr.size() != static_cast<std::size_t>(n) + 1 || pattern.colptr[0] != 0 ||
      static_cast<std::size_t>(pattern.colptr[n]) != pattern.rowind.size())
    throw std::invalid_argument("CscPattern: colptr must have n + 1 entries from 0 to nnz");
  for (int32_t j = 0; j < n; ++j) {
    const int32_t begin = pattern.colptr[j], end = pattern.colptr[j + 1];
    if (end < begin) throw std::invalid_argument("CscPattern: colptr decreases at column " + std::to_string(j));
    for (int32_t k = begin; k < end; ++k) {
      const int32_t i = pattern.rowind[k];
      if (i < 0 || i > j || (k > begin && pattern.rowind[k - 1] >= i))
        throw std::invalid_argument("CscPattern: column " + std::to_string(j) +
                                    " rows must be sorted, unique and <= the column");
    }
  }
}

void sym_csc_multiply(const SymCsc& a, const double* x, double* y) {
  const CscPattern& p = *a.pattern;
  for (int32_t i = 0; i < p.n; ++i) y[i] = 0;
  for (int32_t j = 0; j < p.n; ++j) {
    double yj = 0;
    for (int32_t k = p.colptr[j]; k < p.colptr[j + 1]; ++k) {
      const int32_t i = p.rowind[k];
      const double v = a.values[k];
      yj += v * x[i];
      if (i != j) y[i] += v * x[j];
    }
    y[j] += yj;
  }
}

void sym_csc_diagonal(const SymCsc& a, double* diag) {
  const CscPattern& p = *a.pattern;
  for (int32_t j = 0; j < p.n; ++j) {
    const int32_t last = p.colptr[j + 1] - 1;
    diag[j] = (last >= p.colptr[j] && p.rowind[last] == j) ? a.values[last] : 0.0;
  }
}

}  // namespace tendril::solvers
