#include "engine/batch/sobol.hpp"

#include <random>
#include <stdexcept>
#include <string>

namespace tendril {

namespace {

// Joe & Kuo, new-joe-kuo-6.21201, dimensions 2..21 (checked row by row against two published
// copies of the file: Apache Commons Math's new-joe-kuo-6.1000 and Boost.Random's sobol_data.hpp):
// degree s, polynomial coefficients a
// (the inner coefficients as a bit string), initial direction numbers m_1..m_s (odd, m_k < 2^k).
struct Direction {
  int s;
  unsigned a;
  unsigned m[8];
};
constexpr Direction kJoeKuo[kSobolMaxDimension - 1] = {
    {1, 0, {1}},
    {2, 1, {1, 3}},
    {3, 1, {1, 3, 1}},
    {3, 2, {1, 1, 1}},
    {4, 1, {1, 1, 3, 3}},
    {4, 4, {1, 3, 5, 13}},
    {5, 2, {1, 1, 5, 5, 17}},
    {5, 4, {1, 1, 5, 5, 5}},
    {5, 7, {1, 1, 7, 11, 19}},
    {5, 11, {1, 1, 5, 1, 1}},
    {5, 13, {1, 1, 1, 3, 11}},
    {5, 14, {1, 3, 5, 5, 31}},
    {6, 1, {1, 3, 3, 9, 7, 49}},
    {6, 13, {1, 1, 1, 15, 21, 21}},
    {6, 16, {1, 3, 1, 13, 27, 49}},
    {6, 19, {1, 1, 1, 15, 7, 5}},
    {6, 22, {1, 3, 1, 15, 13, 25}},
    {6, 25, {1, 1, 5, 5, 19, 61}},
    {7, 1, {1, 3, 7, 11, 23, 15, 103}},
    {7, 4, {1, 3, 7, 13, 13, 15, 69}},
};

constexpr int kBits = 32;

// v[k] = m_k 2^(32-k) for k = 1..32 (stored 0-based), the recurrence of Bratley & Fox:
// m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ ... ^ 2^s m_{k-s} ^ m_{k-s}.
void direction_numbers(int dim, uint32_t* v) {
  if (dim == 0) {
    for (int k = 0; k < kBits; ++k) v[k] = uint32_t(1) << (kBits - 1 - k);
    return;
  }
  const Direction& d = kJoeKuo[dim - 1];
  uint64_t m[kBits];
  for (int k = 0; k < d.s; ++k) m[k] = d.m[k];
  for (int k = d.s; k < kBits; ++k) {
    uint64_t x = m[k - d.s] ^ (m[k - d.s] << d.s);
    for (int i = 1; i < d.s; ++i)
      if ((d.a >> (d.s - 1 - i)) & 1u) x ^= m[k - i] << i;
    m[k] = x;
  }
  for (int k = 0; k < kBits; ++k) v[k] = uint32_t(m[k] << (kBits - 1 - k));
}

}  // namespace

int sobol_degree(int dimension) {
  if (dimension < 0 || dimension >= kSobolMaxDimension) throw std::invalid_argument("sobol: dimension out of range");
  return dimension == 0 ? 1 : kJoeKuo[dimension - 1].s;
}

std::vector<double> sobol_points(int n, int d, bool scramble, uint64_t seed) {
  if (d < 1 || d > kSobolMaxDimension)
    throw std::invalid_argument("sobol: " + std::to_string(d) + " dimensions; 1 to " +
                                std::to_string(kSobolMaxDimension) + " are supported");
  if (n < 0) throw std::invalid_argument("sobol: negative point count");
  std::vector<uint32_t> v(std::size_t(d) * kBits), x(d, 0);
  for (int j = 0; j < d; ++j) direction_numbers(j, &v[std::size_t(j) * kBits]);
  if (scramble) {
    std::mt19937_64 rng(seed);
    for (int j = 0; j < d; ++j) x[j] = uint32_t(rng() >> 32);
  }
  std::vector<double> out(std::size_t(n) * d);
  const double scale = 1.0 / 4294967296.0;  // 2^-32
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      // gray(i) differs from gray(i - 1) in the lowest set bit of i
      int c = 0;
      while (!((uint32_t(i) >> c) & 1u)) ++c;
      for (int j = 0; j < d; ++j) x[j] ^= v[std::size_t(j) * kBits + c];
    }
    for (int j = 0; j < d; ++j) out[std::size_t(i) * d + j] = x[j] * scale;
  }
  return out;
}

}  // namespace tendril
