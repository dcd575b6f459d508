// Reference: the counts, bounding boxes and volumes listed in the SoftRobots scene notes
// (/work/shared/scenes/*/SCENE.md), checked on the copies under scenes/. Volume tolerance is
// half a unit of the last digit the notes give.
#include <gtest/gtest.h>

#include "engine/mesh_io/read_mesh.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

struct VolumeCase {
  const char* file;
  MeshFormat format;
  std::size_t points, tets;
  double volume, tol;
};

class RobotMesh : public ::testing::TestWithParam<VolumeCase> {};

TEST_P(RobotMesh, CountsAndVolumeMatchSceneNotes) {
  const VolumeCase& c = GetParam();
  std::string path = test::source_path(c.file);
  EXPECT_EQ(detect_mesh_format(path), c.format);
  TetMesh m = read_tet_mesh(path);
  EXPECT_EQ(m.source, path);
  EXPECT_EQ(m.n_nodes(), c.points);
  EXPECT_EQ(m.n_tets(), c.tets);
  EXPECT_EQ(m.region.size(), m.n_tets());
  EXPECT_NEAR(test::total_volume(m), c.volume, c.tol);
  TetMesh oriented = m;
  EXPECT_NO_THROW(orient_tets(oriented));
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RobotMesh,
    ::testing::Values(VolumeCase{"scenes/finger/finger.vtk", MeshFormat::VtkLegacy, 158, 389, 18508.7, 0.05},
                      VolumeCase{"scenes/trunk/trunk.vtk", MeshFormat::VtkLegacy, 709, 1972, 38900, 50},
                      VolumeCase{"scenes/accordion/Springy.vtk", MeshFormat::VtkLegacy, 1532, 5992, 28.4, 0.05},
                      VolumeCase{"scenes/pneunet/pneunetCutCoarse.vtk", MeshFormat::VtkLegacy, 376, 1195, 51162.5, 0.05},
                      VolumeCase{"scenes/pneunet/pneunetCut.vtk", MeshFormat::VtkLegacy, 2316, 9560, 51162.5, 0.05},
                      VolumeCase{"scenes/diamond/diamond.vtk", MeshFormat::VtkXml, 1628, 4147, 392357, 0.5},
                      VolumeCase{"scenes/tripod/tripod_low.gidmsh", MeshFormat::GiD, 235, 579, 22448, 0.5},
                      VolumeCase{"scenes/tripod/tripod_mid.gidmsh", MeshFormat::GiD, 781, 2684, 22429, 0.5}));

TEST(RobotMesh, FingerBoundingBox) {
  TetMesh m = read_tet_mesh(test::source_path("scenes/finger/finger.vtk"));
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::size_t n = 0; n < m.n_nodes(); ++n) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], m.nodes[3 * n + d]);
      hi[d] = std::max(hi[d], m.nodes[3 * n + d]);
    }
  }
  // SCENE.md: x -103.37..0, y 0..15, z 0..15 (mm), given to 0.01.
  EXPECT_NEAR(lo[0], -103.37, 0.005);
  EXPECT_NEAR(hi[0], 0, 1e-9);
  EXPECT_NEAR(lo[1], 0, 1e-9);
  EXPECT_NEAR(hi[1], 15, 1e-9);
  EXPECT_NEAR(lo[2], 0, 1e-9);
  EXPECT_NEAR(hi[2], 15, 1e-9);
}

struct StlCase {
  const char* file;
  MeshFormat format;
  std::size_t triangles;
  double volume, tol;  // tol < 0: the notes give no volume
};

class RobotStl : public ::testing::TestWithParam<StlCase> {};

// The triangle counts without a note are the binary header counts; every surface must be closed.
TEST_P(RobotStl, ClosedWithExpectedTriangles) {
  const StlCase& c = GetParam();
  std::string path = test::source_path(c.file);
  EXPECT_EQ(detect_mesh_format(path), c.format);
  TriSurface s = read_stl(path);
  EXPECT_EQ(s.n_triangles(), c.triangles);
  EXPECT_TRUE(test::is_closed(s));
  if (c.tol > 0) {
    EXPECT_NEAR(test::enclosed_volume(s), c.volume, c.tol);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RobotStl,
    ::testing::Values(StlCase{"scenes/finger/finger.stl", MeshFormat::StlBinary, 306, 18508.7, 0.05},
                      StlCase{"scenes/accordion/Springy_Cavity.stl", MeshFormat::StlBinary, 568, 5.47, 0.005},
                      StlCase{"scenes/pneunet/pneunetCavityCut.stl", MeshFormat::StlBinary, 912, 8887.5, 0.05},
                      StlCase{"scenes/accordion/Springy.stl", MeshFormat::StlBinary, 1592, 0, -1},
                      StlCase{"scenes/trunk/trunk.stl", MeshFormat::StlBinary, 1136, 0, -1},
                      StlCase{"scenes/pneunet/pneunetCut.stl", MeshFormat::StlBinary, 2968, 51162.5, 0.05},
                      StlCase{"scenes/tripod/tripod_low.stl", MeshFormat::StlBinary, 436, 0, -1},
                      StlCase{"scenes/tripod/tripod_mid.stl", MeshFormat::StlBinary, 1162, 0, -1}));

TEST(RobotStl, FingerSurfaceMatchesVolumeMeshBoundary) {
  // finger.stl has 306 triangles, the same count as the triangle cells in finger.vtk (SCENE.md).
  TriSurface s = read_stl(test::source_path("scenes/finger/finger.stl"));
  EXPECT_EQ(s.n_vertices(), 155u);  // 306 = 2 V - 4 for a closed genus-0 surface
}

TEST(RobotMesh, TruncatedRobotFilesFailWithFileName) {
  auto dir = test::temp_dir("robot-cut");
  for (const char* f : {"scenes/finger/finger.vtk", "scenes/pneunet/pneunetCutCoarse.vtk", "scenes/diamond/diamond.vtk",
                        "scenes/tripod/tripod_low.gidmsh"}) {
    std::string bytes = test::read_bytes(test::source_path(f));
    std::string cut = test::write_bytes(dir / "half", bytes.substr(0, bytes.size() / 2));
    std::string msg = test::input_error([&] { read_tet_mesh(cut); });
    EXPECT_EQ(msg.rfind(cut + ":", 0), 0u) << f << ": " << msg;
  }
  std::string stl = test::read_bytes(test::source_path("scenes/finger/finger.stl"));
  std::string cut = test::write_bytes(dir / "half.stl", stl.substr(0, stl.size() / 2));
  EXPECT_NE(test::input_error([&] { read_stl(cut); }), "");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tendril
