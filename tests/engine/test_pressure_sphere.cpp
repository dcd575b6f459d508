// Hollow sphere under internal pressure (Lame's thick-walled sphere): the volume compliance
// dV/dp of the cavity converges to the analytic value under mesh refinement.
#include <gtest/gtest.h>
#include <gmsh.h>

#include <cmath>
#include <fstream>
#include <map>
#include <algorithm>
#include <set>

#include "engine/mesh_io/mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

// A hollow sphere a < r < b meshed by gmsh at characteristic length h.
TetMesh hollow_sphere(double a, double b, double h) {
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("sphere");
  const int outer = gmsh::model::occ::addSphere(0, 0, 0, b);
  const int inner = gmsh::model::occ::addSphere(0, 0, 0, a);
  std::vector<std::pair<int, int>> out;
  std::vector<std::vector<std::pair<int, int>>> map;
  gmsh::model::occ::cut({{3, outer}}, {{3, inner}}, out, map);
  gmsh::model::occ::synchronize();
  gmsh::option::setNumber("Mesh.CharacteristicLengthMax", h);
  gmsh::option::setNumber("Mesh.CharacteristicLengthMin", h);
  gmsh::model::mesh::generate(3);
  std::vector<std::size_t> tags;
  std::vector<double> coords, param;
  gmsh::model::mesh::getNodes(tags, coords, param);
  std::map<std::size_t, int32_t> index;
  TetMesh m;
  for (std::size_t i = 0; i < tags.size(); ++i) {
    index[tags[i]] = int32_t(i);
    m.nodes.insert(m.nodes.end(), coords.begin() + 3 * i, coords.begin() + 3 * i + 3);
  }
  std::vector<std::size_t> el, nodes;
  gmsh::model::mesh::getElementsByType(4, el, nodes);
  for (std::size_t t : nodes) m.tets.push_back(index.at(t));
  m.region.assign(el.size(), 0);
  m.source = "gmsh hollow sphere";
  gmsh::finalize();
  return m;
}

// The boundary faces of the tetrahedra that lie on the inner sphere, as an ASCII STL.
void write_inner_surface(const TetMesh& m, double r_mid, const std::string& path) {
  std::map<std::array<int32_t, 3>, std::pair<int, std::array<int32_t, 3>>> faces;
  static const int f[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (std::size_t e = 0; e < m.n_tets(); ++e)
    for (const auto& fi : f) {
      std::array<int32_t, 3> tri{m.tets[4 * e + fi[0]], m.tets[4 * e + fi[1]], m.tets[4 * e + fi[2]]};
      std::array<int32_t, 3> key = tri;
      std::sort(key.begin(), key.end());
      auto& entry = faces[key];
      ++entry.first;
      entry.second = tri;
    }
  std::ofstream out(path);
  out.precision(17);
  out << "solid inner\n";
  for (const auto& [key, entry] : faces) {
    if (entry.first != 1) continue;
    double r = 0;
    for (int32_t n : key) r += std::sqrt(m.nodes[3 * n] * m.nodes[3 * n] + m.nodes[3 * n + 1] * m.nodes[3 * n + 1] +
                                         m.nodes[3 * n + 2] * m.nodes[3 * n + 2]) / 3;
    if (r > r_mid) continue;
    out << "facet normal 0 0 0\nouter loop\n";
    for (int32_t n : entry.second) out << "vertex " << m.nodes[3 * n] << " " << m.nodes[3 * n + 1] << " " << m.nodes[3 * n + 2] << "\n";
    out << "endloop\nendfacet\n";
  }
  out << "endsolid inner\n";
}

int nearest_node(const TetMesh& m, double x, double y, double z) {
  int best = 0;
  double d = INFINITY;
  for (std::size_t n = 0; n < m.n_nodes(); ++n) {
    const double dd = std::pow(m.nodes[3 * n] - x, 2) + std::pow(m.nodes[3 * n + 1] - y, 2) + std::pow(m.nodes[3 * n + 2] - z, 2);
    if (dd < d) d = dd, best = int(n);
  }
  return best;
}

double volume_compliance(double h) {
  const double a = 1, b = 2, young = 1, nu = 0.3, p = 1e-4;
  const TetMesh mesh = hollow_sphere(a, b, h);
  const auto dir = test::temp_dir("lame");
  write_inner_surface(mesh, 0.5 * (a + b), (dir / "inner.stl").string());
  SceneDef s;
  s.path = "lame (test)";
  s.material.young = young;
  s.material.poisson = nu;
  s.formulation = Formulation::Linear;
  s.task = TaskKind::Forward;
  // statically determinate supports (3-2-1): the pressure is self-equilibrated, so they carry nothing
  auto hold = [&](int node, std::array<bool, 3> axes) {
    FixedDef f;
    f.select.kind = Selector::Kind::Nodes;
    f.select.nodes = {node};
    f.select.where = "support";
    f.axes = axes;
    s.fixed.push_back(f);
  };
  hold(nearest_node(mesh, b, 0, 0), {true, true, true});
  hold(nearest_node(mesh, 0, b, 0), {true, false, true});
  hold(nearest_node(mesh, 0, 0, b), {true, false, false});
  ActuatorDef cavity;
  cavity.name = "cavity";
  cavity.type = ActuatorType::Cavity;
  cavity.surface_path = (dir / "inner.stl").string();
  cavity.value_type = ValueType::Force;
  cavity.value = p;
  s.actuators.push_back(cavity);
  auto model = build_model(s, mesh);
  State st = model->make_state();
  const ConstrainedResult r = solve_constrained(*model, st);
  EXPECT_TRUE(r.converged) << r.status;
  return r.samples.back().delta[0] / p;
}

}  // namespace

// Reference: Lame. u(a) = p a^3 / (E (b^3 - a^3)) [(1 - 2 nu) a + (1 + nu) b^3 / (2 a^2)],
// dV/dp = 4 pi a^2 u(a) / p. Linear tetrahedra are too stiff, so dV/dp rises towards Lame
// under refinement (h = 0.3, 0.21, 0.15); the finest is within 5%, and Richardson
// extrapolation of the last two with the observed order lands within 1%.
TEST(PressureSphere, VolumeComplianceConvergesToLame) {
  const double a = 1, b = 2, young = 1, nu = 0.3;
  const double ua = a * a * a / (young * (b * b * b - a * a * a)) * ((1 - 2 * nu) * a + (1 + nu) * b * b * b / (2 * a * a));
  const double lame = 4 * M_PI * a * a * ua;
  std::vector<double> c;
  for (double h : {0.3, 0.21, 0.15}) c.push_back(volume_compliance(h));
  std::printf("dV/dp: %.6g %.6g %.6g, Lame %.6g\n", c[0], c[1], c[2], lame);
  const double e0 = std::abs(c[0] - lame), e1 = std::abs(c[1] - lame), e2 = std::abs(c[2] - lame);
  EXPECT_LT(e1, e0);
  EXPECT_LT(e2, e1);
  EXPECT_LT(e2, 0.05 * lame);
  const double order = std::log(e1 / e2) / std::log(0.21 / 0.15);
  const double extrapolated = c[2] + (c[2] - c[1]) / (std::pow(0.21 / 0.15, order) - 1);
  RecordProperty("observed_order", std::to_string(order));
  EXPECT_NEAR(extrapolated / lame, 1.0, 0.01);
}
