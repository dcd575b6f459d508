#include "engine/mesh_gen/box_mesh.hpp"

#include <string>

#include "engine/error.hpp"

namespace tendril {

TetMesh box_mesh(const std::array<double, 3>& size, const std::array<int, 3>& cells,
                 const std::array<double, 3>& origin) {
  for (int a = 0; a < 3; ++a) {
    if (!(size[a] > 0)) throw InputError("box mesh: size on axis " + std::string(1, "xyz"[a]) + " must be positive");
    if (cells[a] < 1) throw InputError("box mesh: cell count on axis " + std::string(1, "xyz"[a]) + " must be >= 1");
  }
  const int64_t nx = cells[0] + 1, ny = cells[1] + 1, nz = cells[2] + 1;
  if (nx * ny * nz > INT32_MAX / 3 || int64_t(cells[0]) * cells[1] * cells[2] * 6 > INT32_MAX / 4)
    throw InputError("box mesh: too many cells");
  TetMesh m;
  m.source = "box mesh";
  m.nodes.reserve(3 * nx * ny * nz);
  for (int64_t k = 0; k < nz; ++k)
    for (int64_t j = 0; j < ny; ++j)
      for (int64_t i = 0; i < nx; ++i) {
        m.nodes.push_back(origin[0] + size[0] * double(i) / cells[0]);
        m.nodes.push_back(origin[1] + size[1] * double(j) / cells[1]);
        m.nodes.push_back(origin[2] + size[2] * double(k) / cells[2]);
      }
  auto id = [&](int64_t i, int64_t j, int64_t k) { return int32_t(i + nx * (j + ny * k)); };
  // Kuhn subdivision: one tetrahedron per permutation of the axes, walking from corner 000 to 111.
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  m.tets.reserve(24 * int64_t(cells[0]) * cells[1] * cells[2]);
  for (int k = 0; k < cells[2]; ++k)
    for (int j = 0; j < cells[1]; ++j)
      for (int i = 0; i < cells[0]; ++i)
        for (const auto& p : perms) {
          int c[3] = {0, 0, 0};
          int32_t v[4];
          v[0] = id(i, j, k);
          for (int s = 0; s < 3; ++s) {
            c[p[s]] = 1;
            v[s + 1] = id(i + c[0], j + c[1], k + c[2]);
          }
          // even permutations are positively oriented; odd ones swap two nodes
          const bool odd = (p[0] == 0 && p[1] == 2) || (p[0] == 1 && p[1] == 0) || (p[0] == 2 && p[1] == 1);
          if (odd) std::swap(v[2], v[3]);
          m.tets.insert(m.tets.end(), v, v + 4);
        }
  m.region.assign(m.tets.size() / 4, 0);
  return m;
}

}  // namespace tendril
