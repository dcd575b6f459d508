#include <cmath>
#include <cstdio>
#include <utility>

#include "engine/mesh_io/detail.hpp"

namespace tendril {

namespace {
double signed_volume6(const double* n, const std::int32_t* t) {
  const double* a = n + 3 * t[0];
  const double* b = n + 3 * t[1];
  const double* c = n + 3 * t[2];
  const double* d = n + 3 * t[3];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

OrientReport orient_tets(TetMesh& mesh, double rel_tol) {
  const std::string where = (mesh.source.empty() ? std::string("<mesh>") : mesh.source) + ": ";
  TENDRIL_CHECK(mesh.tets.size() % 4 == 0 && mesh.nodes.size() % 3 == 0, "tets are 4 indices, nodes 3 coordinates");
  const std::size_t nt = mesh.n_tets();
  const auto nn = static_cast<std::int64_t>(mesh.n_nodes());
  for (std::size_t e = 0; e < nt; ++e) {
    const std::int32_t* t = &mesh.tets[4 * e];
    for (int i = 0; i < 4; ++i) {
      if (t[i] < 0 || t[i] >= nn) {
        throw InputError(where + "tetrahedron " + std::to_string(e) + " references node " + std::to_string(t[i]) +
                         ", but the mesh has " + std::to_string(nn) + " nodes");
      }
      for (int j = 0; j < i; ++j) {
        if (t[i] == t[j]) throw InputError(where + "tetrahedron " + std::to_string(e) + " repeats node " + std::to_string(t[i]));
      }
    }
  }
  std::vector<double> vol(nt);
  double sum = 0.0;
  for (std::size_t e = 0; e < nt; ++e) {
    vol[e] = signed_volume6(mesh.nodes.data(), &mesh.tets[4 * e]) / 6.0;
    sum += std::abs(vol[e]);
  }
  const double mean = nt > 0 ? sum / static_cast<double>(nt) : 0.0;
  OrientReport report;
  for (std::size_t e = 0; e < nt; ++e) {
    if (!(std::abs(vol[e]) >= rel_tol * mean) || mean == 0.0) {
      throw InputError(where + "tetrahedron " + std::to_string(e) + " is degenerate (volume " + num(vol[e]) +
                       ", mean |volume| " + num(mean) + ")");
    }
    if (vol[e] < 0) {
      std::swap(mesh.tets[4 * e + 2], mesh.tets[4 * e + 3]);
      ++report.reoriented;
    }
  }
  return report;
}

}  // namespace tendril
