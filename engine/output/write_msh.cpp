#include "engine/output/write_msh.hpp"

#include <cstdio>
#include <memory>

#include "engine/error.hpp"

namespace tendril {

void write_msh22(const std::string& path, const TetMesh& mesh) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) throw InputError(path + ": cannot write");
  std::fprintf(f.get(), "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
  std::size_t named = 0;
  for (const SurfaceGroup& g : mesh.surface_groups) named += !g.name.empty();
  if (named > 0) {
    std::fprintf(f.get(), "$PhysicalNames\n%zu\n", named);
    for (const SurfaceGroup& g : mesh.surface_groups)
      if (!g.name.empty()) std::fprintf(f.get(), "2 %d \"%s\"\n", g.tag, g.name.c_str());
    std::fprintf(f.get(), "$EndPhysicalNames\n");
  }
  std::fprintf(f.get(), "$Nodes\n%zu\n", mesh.n_nodes());
  for (std::size_t n = 0; n < mesh.n_nodes(); ++n)
    std::fprintf(f.get(), "%zu %.17g %.17g %.17g\n", n + 1, mesh.nodes[3 * n], mesh.nodes[3 * n + 1],
                 mesh.nodes[3 * n + 2]);
  std::fprintf(f.get(), "$EndNodes\n$Elements\n%zu\n", mesh.n_triangles() + mesh.n_tets());
  // the tagged triangles first (a cavity's walls), then the tetrahedra
  for (std::size_t t = 0; t < mesh.n_triangles(); ++t) {
    const int tag = mesh.triangle_region[t];
    std::fprintf(f.get(), "%zu 2 2 %d %d %d %d %d\n", t + 1, tag, tag, mesh.triangles[3 * t] + 1,
                 mesh.triangles[3 * t + 1] + 1, mesh.triangles[3 * t + 2] + 1);
  }
  for (std::size_t e = 0; e < mesh.n_tets(); ++e) {
    const int tag = mesh.region.empty() ? 0 : mesh.region[e];
    std::fprintf(f.get(), "%zu 4 2 %d %d %d %d %d %d\n", mesh.n_triangles() + e + 1, tag, tag, mesh.tets[4 * e] + 1,
                 mesh.tets[4 * e + 1] + 1, mesh.tets[4 * e + 2] + 1, mesh.tets[4 * e + 3] + 1);
  }
  std::fprintf(f.get(), "$EndElements\n");
  if (std::ferror(f.get())) throw InputError(path + ": write failed");
}

}  // namespace tendril
