#pragma once
// Sobol' low-discrepancy points (Sobol' 1967; Antonov-Saleev Gray-code order) with the
// Joe-Kuo direction numbers (new-joe-kuo-6.21201, the first 21 dimensions). Point i of
// dimension j is the XOR of the direction numbers v_j,k over the bits k of gray(i) = i ^ (i >> 1),
// read as a 32-bit binary fraction. Every prefix of 2^m points is a (t, m, s)-net with
// t = sum over the dimensions of (degree of its primitive polynomial - 1); each one-dimensional
// projection is a (0, m, 1)-net. An optional digital shift (a seeded random 32-bit XOR per
// dimension) keeps those net properties.
#include <cstdint>
#include <vector>

namespace tendril {

/// Largest dimension supported.
constexpr int kSobolMaxDimension = 21;

/// Degree of the primitive polynomial of dimension j (0-based; dimension 0 is x, degree 1).
int sobol_degree(int dimension);

/// The first n points in [0, 1)^d (n x d, row-major), point 0 being the origin (or the shift).
/// scramble: XOR every coordinate of dimension j with a random 32-bit word drawn from `seed`.
/// Throws std::invalid_argument when d is outside [1, kSobolMaxDimension] or n > 2^32.
std::vector<double> sobol_points(int n, int d, bool scramble = false, uint64_t seed = 0);

}  // namespace tendril
