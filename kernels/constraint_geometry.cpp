#include "kernels/constraint_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace tendril::kernels {

double polyline_length(const double* p, int k, double* grad, const double* eps) {
  std::fill(grad, grad + 3 * k, 0.0);
  double length = 0;
  for (int j = 0; j + 1 < k; ++j) {
    const double d[3] = {p[3 * j + 3] - p[3 * j], p[3 * j + 4] - p[3 * j + 1], p[3 * j + 5] - p[3 * j + 2]};
    double g_over = 0;
    length += smoothed_segment_length(d, eps ? eps[j] : 0.0, g_over);
    if (g_over == 0) continue;
    for (int a = 0; a < 3; ++a) {
      grad[3 * j + a] -= d[a] * g_over;
      grad[3 * j + 3 + a] += d[a] * g_over;
    }
  }
  return length;
}

void segment_length_hessian(const double* pa, const double* pb, const double* wa, const double* wb, double scale,
                            double* out, double eps) {
  std::fill(out, out + 24 * 24, 0.0);
  const double r[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
  const double l2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
  const double l = std::sqrt(l2);
  double s[3][3];
  if (eps > 0 && l < eps) {
    const double diag = (3 - l2 / (eps * eps)) / (2 * eps), off = 1 / (eps * eps * eps);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s[a][b] = scale * ((a == b) * diag - r[a] * r[b] * off);
  } else {
    if (l == 0) return;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) s[a][b] = scale * ((a == b) - r[a] * r[b] / (l * l)) / l;
  }
  double c[8];
  for (int k = 0; k < 4; ++k) c[k] = -wa[k], c[4 + k] = wb[k];
  for (int i = 0; i < 8; ++i) {
    if (c[i] == 0) continue;
    for (int j = 0; j < 8; ++j) {
      const double cij = c[i] * c[j];
      if (cij == 0) continue;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out[(3 * i + a) * 24 + 3 * j + b] = cij * s[a][b];
    }
  }
}

double surface_volume(const double* v, int n_vertices, const int32_t* tri, int n_triangles, double* grad) {
  std::fill(grad, grad + 3 * n_vertices, 0.0);
  double vol = 0;
  auto cross = [](const double* a, const double* b, double* c) {
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
  };
  for (int t = 0; t < n_triangles; ++t) {
    const int32_t ia = tri[3 * t], ib = tri[3 * t + 1], ic = tri[3 * t + 2];
    const double *a = v + 3 * ia, *b = v + 3 * ib, *c = v + 3 * ic;
    double bc[3], ca[3], ab[3];
    cross(b, c, bc);
    cross(c, a, ca);
    cross(a, b, ab);
    vol += (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]) / 6;
    for (int k = 0; k < 3; ++k) {
      grad[3 * ia + k] += bc[k] / 6;
      grad[3 * ib + k] += ca[k] / 6;
      grad[3 * ic + k] += ab[k] / 6;
    }
  }
  return vol;
}

void volume_edge_hessian(const double* pc, const double* pd, double* out) {
  const double v[3] = {(pd[0] - pc[0]) / 6, (pd[1] - pc[1]) / 6, (pd[2] - pc[2]) / 6};
  out[0] = 0, out[1] = -v[2], out[2] = v[1];
  out[3] = v[2], out[4] = 0, out[5] = -v[0];
  out[6] = -v[1], out[7] = v[0], out[8] = 0;
}

std::string check_closed_surface(const int32_t* tri, int n_triangles, int n_vertices) {
  std::map<std::pair<int32_t, int32_t>, int> directed;  // (from, to) -> count
  for (int t = 0; t < n_triangles; ++t)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = tri[3 * t + k], b = tri[3 * t + (k + 1) % 3];
      if (a < 0 || a >= n_vertices || b < 0 || b >= n_vertices) return "triangle " + std::to_string(t) + " names a missing vertex";
      if (a == b) return "triangle " + std::to_string(t) + " is degenerate (repeated vertex)";
      ++directed[{a, b}];
    }
  for (const auto& [e, count] : directed) {
    const auto back = directed.find({e.second, e.first});
    const int opposite = back == directed.end() ? 0 : back->second;
    if (count != 1 || opposite != 1) {
      const std::string edge = "edge (" + std::to_string(e.first) + ", " + std::to_string(e.second) + ")";
      if (opposite == 0 && count == 1) return "the surface is not closed: " + edge + " borders one triangle only";
      return "the surface is not a consistently oriented closed manifold at " + edge;
    }
  }
  return "";
}

}  // namespace tendril::kernels
