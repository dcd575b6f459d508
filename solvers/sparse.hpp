#pragma once
// Compressed sparse column storage of a symmetric matrix's upper triangle (row <= col),
// row indices sorted within each column. The pattern lives in the Model (built once), the
// values in a State (written every step): a matrix is a pattern plus a values array.
#include <cstdint>
#include <vector>

namespace tendril::solvers {

struct CscPattern {
  int32_t n = 0;                 ///< matrix dimension
  std::vector<int32_t> colptr;   ///< n + 1
  std::vector<int32_t> rowind;   ///< nnz, sorted per column, rowind <= column
  std::size_t nnz() const { return rowind.size(); }
};

/// A read-only view of a symmetric matrix: pattern + values (nnz).
struct SymCsc {
  const CscPattern* pattern = nullptr;
  const double* values = nullptr;
};

/// Throws std::invalid_argument unless the pattern is a well-formed sorted upper-triangle CSC
/// (diagonal entries may be absent).
void validate_pattern(const CscPattern& pattern);

/// y = A x for the symmetric matrix stored as its upper triangle (serial reference).
void sym_csc_multiply(const SymCsc& a, const double* x, double* y);

/// diag[i] = A(i, i) (0 where the diagonal entry is not stored).
void sym_csc_diagonal(const SymCsc& a, double* diag);

}  // namespace tendril::solvers
