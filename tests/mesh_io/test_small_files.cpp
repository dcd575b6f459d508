// Reference: hand-written two-tetrahedron files in tests/data/mesh_io. Nodes (0,0,0) (1,0,0) (0,1,0)
// (0,0,1) (1,1,1); tets (0,1,2,3) and (1,2,3,4), volumes 1/6 and 1/3. Coordinates are exact.
#include <gtest/gtest.h>

#include "engine/mesh_io/read_mesh.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

std::string data_path(const char* f) { return test::source_path(std::string("tests/data/mesh_io/") + f); }

void expect_two_tets(const TetMesh& m, std::vector<std::int32_t> region) {
  const std::vector<double> nodes = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  EXPECT_EQ(m.nodes, nodes);
  EXPECT_EQ(m.tets, (std::vector<std::int32_t>{0, 1, 2, 3, 1, 2, 3, 4}));
  EXPECT_EQ(m.region, region);
}

TEST(SmallFiles, Msh22NonContiguousIdsAndMixedElements) {
  TetMesh m = read_tet_mesh(data_path("two_tets_v22.msh"));
  expect_two_tets(m, {7, 9});  // first tag = physical group
  EXPECT_EQ(m.source, data_path("two_tets_v22.msh"));
  // the triangle (10 20 30) of physical group 5 "skin" is kept; the line and the point are not;
  // the volume name "body" is not a surface group
  EXPECT_EQ(m.triangles, (std::vector<std::int32_t>{0, 1, 2}));
  EXPECT_EQ(m.triangle_region, (std::vector<std::int32_t>{5}));
  ASSERT_EQ(m.surface_groups.size(), 1u);
  EXPECT_EQ(m.surface_groups[0].tag, 5);
  EXPECT_EQ(m.surface_groups[0].name, "skin");
}

TEST(SmallFiles, Msh41EntitiesGivePhysicalTags) {
  // Volume 1 has physical 7, volume 2 none (0); block 3 carries parametric coordinates.
  const TetMesh m = read_tet_mesh(data_path("two_tets_v41.msh"));
  expect_two_tets(m, {7, 0});
  // surface entity 1 is in physical group 5 (no $PhysicalNames: unnamed)
  EXPECT_EQ(m.triangles, (std::vector<std::int32_t>{0, 1, 2}));
  EXPECT_EQ(m.triangle_region, (std::vector<std::int32_t>{5}));
  ASSERT_EQ(m.surface_groups.size(), 1u);
  EXPECT_EQ(m.surface_groups[0].tag, 5);
  EXPECT_EQ(m.surface_groups[0].name, "");
}

// Triangles: physical tag 0 (no group) is dropped, a named group without triangles is listed,
// names may hold spaces, and a triangle naming a missing node is an error naming its line.
TEST(SmallFiles, Msh22SurfaceGroups) {
  const std::string head =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n3\n2 3 \"inner wall\"\n2 4 \"empty\"\n3 1 \"v\"\n"
      "$EndPhysicalNames\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n$EndNodes\n$Elements\n4\n"
      "1 4 2 1 1 1 2 3 4\n2 2 2 3 1 1 3 2\n3 2 2 0 1 1 2 4\n";
  const auto dir = test::temp_dir("msh-surfaces");
  const TetMesh m = read_tet_mesh(test::write_text(dir / "a.msh", head + "4 2 2 3 1 1 2 4\n$EndElements\n"));
  EXPECT_EQ(m.triangles, (std::vector<std::int32_t>{0, 2, 1, 0, 1, 3}));
  EXPECT_EQ(m.triangle_region, (std::vector<std::int32_t>{3, 3}));
  ASSERT_EQ(m.surface_groups.size(), 2u);
  EXPECT_EQ(m.surface_groups[0].tag, 3);
  EXPECT_EQ(m.surface_groups[0].name, "inner wall");
  EXPECT_EQ(m.surface_groups[1].tag, 4);
  EXPECT_EQ(m.surface_groups[1].name, "empty");
  const std::string bad = test::write_text(dir / "b.msh", head + "4 2 2 3 1 1 2 9\n$EndElements\n");
  const std::string msg = test::input_error([&] { read_tet_mesh(bad); });
  EXPECT_EQ(msg.rfind(bad + ":22:", 0), 0u) << msg;
  EXPECT_NE(msg.find("references node 9"), std::string::npos) << msg;
}

TEST(SmallFiles, VtkLegacy51WithFieldData) {
  // A vertex cell is skipped; "gmsh:physical" wins over the first scalar array.
  EXPECT_EQ(detect_mesh_format(data_path("two_tets_v51.vtk")), MeshFormat::VtkLegacy);
  expect_two_tets(read_tet_mesh(data_path("two_tets_v51.vtk")), {3, 4});
}

TEST(SmallFiles, GidWithMaterialsAndTwoMeshBlocks) {
  EXPECT_EQ(detect_mesh_format(data_path("two_tets.gidmsh")), MeshFormat::GiD);
  expect_two_tets(read_tet_mesh(data_path("two_tets.gidmsh")), {3, 4});
}

TEST(SmallFiles, StlAsciiMergesVertices) {
  EXPECT_EQ(detect_mesh_format(data_path("two_tets_ascii.stl")), MeshFormat::StlAscii);
  TriSurface s = read_stl(data_path("two_tets_ascii.stl"));
  EXPECT_EQ(s.n_triangles(), 4u);
  EXPECT_EQ(s.n_vertices(), 4u);
  EXPECT_TRUE(test::is_closed(s));
  EXPECT_NEAR(test::enclosed_volume(s), 1.0 / 6.0, 1e-15);
}

TEST(SmallFiles, StlReaderRejectsVolumeMeshAndViceVersa) {
  EXPECT_NE(test::input_error([] { read_stl(data_path("two_tets_v22.msh")); }), "");
  std::string msg = test::input_error([] { read_tet_mesh(data_path("two_tets_ascii.stl")); });
  EXPECT_NE(msg.find("STL"), std::string::npos) << msg;
}

// Binary STL: 80-byte header + uint32 count + 50 bytes per triangle (little-endian floats).
std::string binary_stl(const std::string& header, const std::vector<std::array<float, 9>>& tris) {
  std::string s = header;
  s.resize(80, ' ');
  auto n = static_cast<std::uint32_t>(tris.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : tris) {
    float normal[3] = {0, 0, 0};
    s.append(reinterpret_cast<const char*>(normal), 12);
    s.append(reinterpret_cast<const char*>(t.data()), 36);
    s.append(2, '\0');
  }
  return s;
}

TEST(SmallFiles, BinaryStlStartingWithSolid) {
  auto dir = test::temp_dir("stl");
  std::vector<std::array<float, 9>> tris = {{0, 0, 0, 0, 1, 0, 1, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0, 1},
                                            {0, 0, 0, 0, 0, 1, 0, 1, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 1}};
  // A "solid" header followed by "facet" text in the header itself still is binary: the size decides.
  std::string path = test::write_bytes(dir / "solid.stl", binary_stl("solid x\nfacet", tris));
  EXPECT_EQ(detect_mesh_format(path), MeshFormat::StlBinary);
  TriSurface s = read_stl(path);
  EXPECT_EQ(s.n_triangles(), 4u);
  EXPECT_EQ(s.n_vertices(), 4u);
  EXPECT_NEAR(test::enclosed_volume(s), 1.0 / 6.0, 1e-7);
  // -0.0 and +0.0 are one vertex.
  tris[0][0] = -0.0f;
  s = read_stl(test::write_bytes(dir / "negzero.stl", binary_stl("x", tris)));
  EXPECT_EQ(s.n_vertices(), 4u);
  // NaN vertex.
  tris[1][4] = std::numeric_limits<float>::quiet_NaN();
  std::string nan = test::write_bytes(dir / "nan.stl", binary_stl("x", tris));
  std::string msg = test::input_error([&] { read_stl(nan); });
  EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  // A count that disagrees with the size is not a binary STL.
  std::string bad = binary_stl("x", tris);
  bad[80] = 9;
  std::string badp = test::write_bytes(dir / "count.stl", bad);
  EXPECT_NE(test::input_error([&] { read_stl(badp); }), "");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tendril
