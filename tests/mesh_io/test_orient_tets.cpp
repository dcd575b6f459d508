// Reference: signed volume det[x1-x0, x2-x0, x3-x0] / 6 computed in the test (exact for these
// small integer coordinates).
#include <gtest/gtest.h>

#include "engine/mesh_io/read_mesh.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

TetMesh two_tets() {
  TetMesh m;
  m.nodes = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  m.tets = {0, 1, 2, 3, 1, 2, 3, 4};
  m.region = {0, 0};
  m.source = "two.msh";
  return m;
}

TEST(OrientTets, SwapsInvertedTets) {
  TetMesh m = two_tets();
  std::swap(m.tets[6], m.tets[7]);  // invert tet 1
  OrientReport r = orient_tets(m);
  EXPECT_EQ(r.reoriented, 1u);
  EXPECT_EQ(m.tets, (std::vector<std::int32_t>{0, 1, 2, 3, 1, 2, 3, 4}));
  EXPECT_EQ(orient_tets(m).reoriented, 0u);
  EXPECT_DOUBLE_EQ(test::tet_volume(m, 0), 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(test::tet_volume(m, 1), 1.0 / 3.0);
}

TEST(OrientTets, RobotMeshesAreAllPositive) {
  TetMesh m = read_tet_mesh(test::source_path("scenes/finger/finger.vtk"));
  EXPECT_EQ(orient_tets(m).reoriented, 0u);
  for (std::size_t e = 0; e < m.n_tets(); e += 2) std::swap(m.tets[4 * e + 1], m.tets[4 * e + 2]);
  EXPECT_EQ(orient_tets(m).reoriented, (m.n_tets() + 1) / 2);
  for (std::size_t e = 0; e < m.n_tets(); ++e) ASSERT_GT(test::tet_volume(m, e), 0.0);
}

TEST(OrientTets, DegenerateRepeatedAndMissingNodes) {
  TetMesh m = two_tets();
  m.nodes[12] = 1.0 / 3, m.nodes[13] = 1.0 / 3, m.nodes[14] = 1.0 / 3;  // on the face x+y+z = 1
  EXPECT_EQ(test::input_error([&] { orient_tets(m); }).rfind("two.msh: tetrahedron 1 is degenerate", 0), 0u);
  m = two_tets();
  m.tets[5] = 1;
  EXPECT_EQ(test::input_error([&] { orient_tets(m); }), "two.msh: tetrahedron 1 repeats node 1");
  m = two_tets();
  m.tets[3] = 5;
  EXPECT_EQ(test::input_error([&] { orient_tets(m); }), "two.msh: tetrahedron 0 references node 5, but the mesh has 5 nodes");
  m = two_tets();
  m.tets[0] = -1;
  EXPECT_NE(test::input_error([&] { orient_tets(m); }).find("tetrahedron 0 references node -1"), std::string::npos);
}

TEST(OrientTets, RelativeTolerance) {
  TetMesh m = two_tets();
  m.nodes[12] = 0.5, m.nodes[13] = 0.5, m.nodes[14] = 1e-6;  // tet 1 volume ~ 1.7e-7 vs mean ~ 0.083
  EXPECT_NO_THROW(orient_tets(m, 1e-10));
  TetMesh n = two_tets();
  n.nodes = m.nodes;
  EXPECT_NE(test::input_error([&] { orient_tets(n, 1e-3); }).find("tetrahedron 1 is degenerate"), std::string::npos);
}

}  // namespace
}  // namespace tendril
