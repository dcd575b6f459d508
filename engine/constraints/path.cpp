#include "engine/constraints/path.hpp"

#include <algorithm>
#include <cmath>

#include "engine/model.hpp"

namespace tendril::constraint_path {

void scatter_gradient(const Model& m, const MappedPoint& p, const double* g, double* ht_col) {
  for (int k = 0; k < 4; ++k) {
    const int32_t n = m.tets[4 * p.tet + k];
    for (int a = 0; a < 3; ++a) {
      const int32_t f = m.free_index[3 * n + a];
      if (f >= 0) ht_col[f] += p.w[k] * g[a];
    }
  }
}

std::array<double, 3> position(const Model& m, const MappedPoint& p, const double* u) {
  if (u) return mapped_position(m, p, u);
  std::array<double, 3> x{0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    const int32_t n = m.tets[4 * p.tet + k];
    for (int a = 0; a < 3; ++a) x[a] += p.w[k] * m.rest[3 * n + a];
  }
  return x;
}

int gather(const Model& m, const std::array<double, 3>* first, const std::vector<MappedPoint>& pts, const double* u,
           double* out) {
  int k = 0;
  if (first) {
    std::copy_n(first->data(), 3, out);
    k = 1;
  }
  for (const MappedPoint& p : pts) {
    const std::array<double, 3> x = position(m, p, u);
    std::copy_n(x.data(), 3, out + 3 * k++);
  }
  return k;
}

void closed_segments(const Model& m, bool sensor, int index, const std::array<double, 3>* first,
                     const std::vector<MappedPoint>& pts, const std::vector<double>& eps, const double* u,
                     std::vector<ClosedSegment>& out) {
  double buf[3 * kMaxPoints], rest[3 * kMaxPoints];
  auto length = [](const double* p, int j) {
    double r2 = 0;
    for (int a = 0; a < 3; ++a) r2 += std::pow(p[3 * j + 3 + a] - p[3 * j + a], 2);
    return std::sqrt(r2);
  };
  const int k = gather(m, first, pts, u, buf);
  gather(m, first, pts, nullptr, rest);
  const int offset = first ? 1 : 0;  // path entry 0 is the pull point
  for (int j = 0; j + 1 < k; ++j) {
    const double r = length(buf, j);
    if (r < eps[j]) out.push_back({sensor, index, j - offset, length(rest, j), r});
  }
}

}  // namespace tendril::constraint_path
