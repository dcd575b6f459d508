#include "engine/constraints/point_map.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "engine/error.hpp"
#include "engine/model.hpp"

namespace tendril {

namespace {

// Barycentric weights of p in element e from the precomputed Dm^-1: w_{1..3} = Dm^-1 (p - X0).
std::array<double, 4> weights(const Model& m, int32_t e, const double* p) {
  const double* x0 = &m.rest[3 * m.tets[4 * e]];
  const double d[3] = {p[0] - x0[0], p[1] - x0[1], p[2] - x0[2]};
  const double* inv = &m.inv_dm[9 * e];
  std::array<double, 4> w;
  for (int i = 0; i < 3; ++i) w[i + 1] = inv[3 * i] * d[0] + inv[3 * i + 1] * d[1] + inv[3 * i + 2] * d[2];
  w[0] = 1 - w[1] - w[2] - w[3];
  return w;
}

}  // namespace

std::vector<MappedPoint> map_points(const Model& m, const std::vector<std::array<double, 3>>& points,
                                    double tolerance, const std::string& where) {
  std::vector<MappedPoint> out;
  out.reserve(points.size());
  int outside = 0;
  double worst = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    MappedPoint best;
    best.min_weight = -INFINITY;
    for (int32_t e = 0; e < m.n_tets; ++e) {
      const std::array<double, 4> w = weights(m, e, points[k].data());
      const double mw = *std::min_element(w.begin(), w.end());
      if (mw > best.min_weight) best = {e, w, mw};
      if (mw >= 0) break;
    }
    if (best.min_weight < -tolerance)
      throw InputError(where + ": point " + std::to_string(k) + " (" + std::to_string(points[k][0]) + ", " +
                       std::to_string(points[k][1]) + ", " + std::to_string(points[k][2]) +
                       ") lies outside the body: its nearest element gives a barycentric coordinate of " +
                       std::to_string(best.min_weight) + ", below -" + std::to_string(tolerance) +
                       " (barycentricTolerance)");
    if (best.min_weight < -1e-9) {  // below that it is rounding of a point on a face
      ++outside;
      worst = std::min(worst, best.min_weight);
    }
    out.push_back(best);
  }
  if (outside > 0)
    spdlog::warn("{}: {} point(s) lie slightly outside the body and are extrapolated from the nearest element "
                 "(lowest barycentric coordinate {:.2g})", where, outside, worst);
  return out;
}

std::array<double, 3> mapped_position(const Model& m, const MappedPoint& p, const double* u) {
  std::array<double, 3> x{0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    const int32_t n = m.tets[4 * p.tet + k];
    for (int a = 0; a < 3; ++a) x[a] += p.w[k] * (m.rest[3 * n + a] + u[3 * n + a]);
  }
  return x;
}

}  // namespace tendril
