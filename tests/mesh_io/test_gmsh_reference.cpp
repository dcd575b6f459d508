// Reference: the gmsh library (4.8) meshes two boxes, writes them in five formats, and its
// in-memory mesh (getNodes / getElementsByType(4) / physical groups) is what our reader must return.
#include <gmsh.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "engine/mesh_io/read_mesh.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

struct GmshReference {
  std::map<std::size_t, std::array<double, 3>> node;  // gmsh node tag -> xyz
  std::vector<std::size_t> tet_nodes;                 // 4 gmsh node tags per tet, in getElementsByType order
  std::vector<int> tet_region;                        // physical tag of the tet's volume
  // per physical surface group: its triangles as corner coordinates, each rotated so that its
  // smallest corner comes first (orientation kept)
  std::map<int, std::multiset<std::array<std::array<long long, 3>, 3>>> group_triangles;
  std::size_t n_nodes = 0;
  std::filesystem::path dir;
};

class GmshReferenceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ref_ = new GmshReference;
    ref_->dir = test::temp_dir("gmsh-ref");
    gmsh::initialize();
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::model::add("boxes");
    int v1 = gmsh::model::occ::addBox(0, 0, 0, 1, 2, 3);
    int v2 = gmsh::model::occ::addBox(2, 0, 0, 1, 1, 1);
    gmsh::model::occ::synchronize();
    gmsh::model::addPhysicalGroup(3, {v1}, 11);
    gmsh::model::addPhysicalGroup(3, {v2}, 22);
    gmsh::model::addPhysicalGroup(2, {1, 2}, 5);  // triangles in two groups: the reader keeps them per group
    gmsh::model::addPhysicalGroup(2, {1}, 6);
    gmsh::model::setPhysicalName(2, 5, "two faces");
    gmsh::model::setPhysicalName(3, 11, "big box");
    gmsh::option::setNumber("Mesh.MeshSizeMax", 0.45);
    gmsh::model::mesh::generate(3);

    std::vector<std::size_t> tags;
    std::vector<double> xyz, param;
    gmsh::model::mesh::getNodes(tags, xyz, param);
    ref_->n_nodes = tags.size();
    for (std::size_t i = 0; i < tags.size(); ++i) ref_->node[tags[i]] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    for (auto [vol, phys] : {std::pair{v1, 11}, std::pair{v2, 22}}) {
      std::vector<std::size_t> et, en;
      gmsh::model::mesh::getElementsByType(4, et, en, vol);
      ref_->tet_nodes.insert(ref_->tet_nodes.end(), en.begin(), en.end());
      ref_->tet_region.insert(ref_->tet_region.end(), et.size(), phys);
    }
    for (auto [group, surfaces] : {std::pair{5, std::vector<int>{1, 2}}, std::pair{6, std::vector<int>{1}}})
      for (int surf : surfaces) {
        std::vector<std::size_t> et, en;
        gmsh::model::mesh::getElementsByType(2, et, en, surf);
        for (std::size_t t = 0; t < et.size(); ++t) {
          std::array<std::array<double, 3>, 3> corners;
          for (int k = 0; k < 3; ++k) corners[k] = ref_->node.at(en[3 * t + k]);
          ref_->group_triangles[group].insert(triangle_key(corners));
        }
      }
    auto write = [](const char* name, double version, int binary) {
      gmsh::option::setNumber("Mesh.MshFileVersion", version);
      gmsh::option::setNumber("Mesh.Binary", binary);
      gmsh::write((ref_->dir / name).string());
    };
    write("box22a.msh", 2.2, 0);
    write("box22b.msh", 2.2, 1);
    write("box41a.msh", 4.1, 0);
    write("box41b.msh", 4.1, 1);
    write("box_ascii.vtk", 4.1, 0);
    write("box_binary.vtk", 4.1, 1);
    gmsh::finalize();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(ref_->dir);
    delete ref_;
    ref_ = nullptr;
  }

  // Every tet matches gmsh's tet of the same index node by node, within tol (absolute, box size ~3).
  static void expect_matches(const std::string& file, double tol, bool regions) {
    SCOPED_TRACE(file);
    TetMesh m = read_tet_mesh((ref_->dir / file).string());
    ASSERT_EQ(m.n_tets(), ref_->tet_region.size());
    EXPECT_EQ(m.n_nodes(), ref_->n_nodes);
    for (std::size_t e = 0; e < m.n_tets(); ++e) {
      for (int k = 0; k < 4; ++k) {
        const auto& want = ref_->node.at(ref_->tet_nodes[4 * e + k]);
        const double* got = &m.nodes[3 * m.tets[4 * e + k]];
        for (int d = 0; d < 3; ++d) ASSERT_NEAR(got[d], want[d], tol) << "tet " << e << " node " << k;
      }
      if (regions) {
        ASSERT_EQ(m.region[e], ref_->tet_region[e]) << "tet " << e;
      }
    }
  }

  // Corners rounded to 1e-9 (ASCII files print %.16g), rotated so the smallest comes first.
  static std::array<std::array<long long, 3>, 3> triangle_key(const std::array<std::array<double, 3>, 3>& c) {
    std::array<std::array<long long, 3>, 3> k;
    for (int i = 0; i < 3; ++i)
      for (int d = 0; d < 3; ++d) k[i][d] = std::llround(c[i][d] * 1e9);
    const int first = int(std::min_element(k.begin(), k.end()) - k.begin());
    std::rotate(k.begin(), k.begin() + first, k.end());
    return k;
  }

  // The kept triangles of each physical surface group are gmsh's, with their orientation.
  static void expect_surface_groups(const std::string& file) {
    SCOPED_TRACE(file);
    const TetMesh m = read_tet_mesh((ref_->dir / file).string());
    std::map<int, std::multiset<std::array<std::array<long long, 3>, 3>>> got;
    ASSERT_EQ(m.triangle_region.size(), m.n_triangles());
    for (std::size_t t = 0; t < m.n_triangles(); ++t) {
      std::array<std::array<double, 3>, 3> corners;
      for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 3; ++d) corners[k][d] = m.nodes[3 * m.triangles[3 * t + k] + d];
      got[m.triangle_region[t]].insert(triangle_key(corners));
    }
    EXPECT_EQ(got, ref_->group_triangles);
    ASSERT_EQ(m.surface_groups.size(), 2u);
    EXPECT_EQ(m.surface_groups[0].tag, 5);
    EXPECT_EQ(m.surface_groups[0].name, "two faces");
    EXPECT_EQ(m.surface_groups[1].tag, 6);
    EXPECT_EQ(m.surface_groups[1].name, "");
  }

  static GmshReference* ref_;
};

GmshReference* GmshReferenceTest::ref_ = nullptr;

TEST_F(GmshReferenceTest, DetectsFormatsFromContent) {
  EXPECT_EQ(detect_mesh_format((ref_->dir / "box22b.msh").string()), MeshFormat::GmshMsh);
  EXPECT_EQ(detect_mesh_format((ref_->dir / "box41a.msh").string()), MeshFormat::GmshMsh);
  EXPECT_EQ(detect_mesh_format((ref_->dir / "box_binary.vtk").string()), MeshFormat::VtkLegacy);
}

// ASCII files print %.16g, so allow 1e-14 on coordinates of size <= 3; binary ones are exact.
TEST_F(GmshReferenceTest, Msh22Ascii) { expect_matches("box22a.msh", 1e-14, true); }
TEST_F(GmshReferenceTest, Msh22Binary) { expect_matches("box22b.msh", 0.0, true); }
TEST_F(GmshReferenceTest, Msh41Ascii) { expect_matches("box41a.msh", 1e-14, true); }
TEST_F(GmshReferenceTest, Msh41Binary) { expect_matches("box41b.msh", 0.0, true); }
// Gmsh's VTK writer stores the physical tag as CELL_DATA "CellEntityIds".
TEST_F(GmshReferenceTest, VtkLegacyAscii) { expect_matches("box_ascii.vtk", 1e-14, true); }
TEST_F(GmshReferenceTest, VtkLegacyBinary) { expect_matches("box_binary.vtk", 0.0, true); }

TEST_F(GmshReferenceTest, SurfaceGroupTriangles) {
  for (const char* f : {"box22a.msh", "box22b.msh", "box41a.msh", "box41b.msh"}) expect_surface_groups(f);
  EXPECT_EQ(read_tet_mesh((ref_->dir / "box_ascii.vtk").string()).n_triangles(), 0u);  // Gmsh files only
}

TEST_F(GmshReferenceTest, TruncatedGmshFilesFailCleanly) {
  for (const char* f : {"box22a.msh", "box22b.msh", "box41a.msh", "box41b.msh", "box_ascii.vtk", "box_binary.vtk"}) {
    std::string bytes = test::read_bytes((ref_->dir / f).string());
    for (double frac : {0.1, 0.37, 0.5, 0.73, 0.98}) {
      std::string cut = test::write_bytes(ref_->dir / "cut.bin", bytes.substr(0, static_cast<std::size_t>(frac * bytes.size())));
      std::string msg = test::input_error([&] { read_tet_mesh(cut); });
      EXPECT_NE(msg, "") << f << " cut at " << frac;
      EXPECT_EQ(msg.rfind(cut + ":", 0), 0u) << msg;
    }
  }
}

}  // namespace
}  // namespace tendril
