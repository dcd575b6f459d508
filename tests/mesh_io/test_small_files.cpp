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
}

TEST(SmallFiles, Msh41EntitiesGivePhysicalTags) {
  // Volume 1 has physical 7, volume 2 none (0); block 3 carries parametric coordinates.
  expect_two_tets(read_tet_mesh(data_path("two_tets_v41.msh")), {7, 0});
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
