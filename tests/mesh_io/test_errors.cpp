// Malformed input: every failure is an InputError whose message starts with "<file>:<line>: "
// (or "<file>: "), and no input makes a reader crash or read outside the buffer.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "engine/mesh_io/read_mesh.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

class MalformedInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::temp_dir("malformed"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // The InputError message read_tet_mesh gives for text; it must start with "<file>:".
  std::string error(const std::string& text, const char* name = "bad.mesh") {
    std::string path = test::write_bytes(dir_ / name, text);
    std::string msg = test::input_error([&] { read_tet_mesh(path); });
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << "message: " << msg;
    return msg.substr(std::min(msg.size(), path.size()));  // ":<line>: what" or ": what"
  }
  std::string stl_error(const std::string& text) {
    std::string path = test::write_bytes(dir_ / "bad.stl", text);
    std::string msg = test::input_error([&] { read_stl(path); });
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << "message: " << msg;
    return msg.substr(std::min(msg.size(), path.size()));
  }
  static std::string small(const char* f) { return test::read_bytes(test::source_path(std::string("tests/data/mesh_io/") + f)); }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
  }
  std::filesystem::path dir_;
};

TEST_F(MalformedInput, MissingEmptyAndUnknownFiles) {
  std::string missing = (dir_ / "nope.msh").string();
  EXPECT_EQ(test::input_error([&] { read_tet_mesh(missing); }), missing + ": cannot open file");
  EXPECT_EQ(test::input_error([&] { detect_mesh_format(missing); }), missing + ": cannot open file");
  EXPECT_EQ(test::input_error([&] { read_stl(missing); }), missing + ": cannot open file");
  EXPECT_EQ(error(""), ": empty file");
  EXPECT_EQ(error(" \n\n"), ": empty file");
  EXPECT_NE(error("hello world\n").find("unrecognized mesh format"), std::string::npos);
  EXPECT_NE(test::input_error([&] { read_tet_mesh(dir_.string()); }).find("directory"), std::string::npos);
  EXPECT_EQ(detect_mesh_format(test::write_bytes(dir_ / "x", "hello")), MeshFormat::Unknown);
}

TEST_F(MalformedInput, Msh) {
  std::string good = small("two_tets_v22.msh");
  EXPECT_EQ(error(replace(good, "20 1 0 0", "20 1.2.3 0 0")), ":12: bad number '1.2.3' for x");
  EXPECT_EQ(error(replace(good, "20 1 0 0", "20 nan 0 0")), ":12: bad number 'nan' for x");
  EXPECT_EQ(error(replace(good, "20 1 0 0", "20 inf 0 0")), ":12: bad number 'inf' for x");
  EXPECT_EQ(error(replace(good, "$Nodes\n5", "$Nodes\n6")), ":16: bad integer '$EndNodes' for node id");
  EXPECT_EQ(error(replace(good, "$Nodes\n5", "$Nodes\n4")), ":15: expected $EndNodes (section $Nodes began on line 9), found '7'");
  EXPECT_EQ(error(replace(good, "7 1 1 1", "10 1 1 1")), ":15: duplicate node id 10");
  EXPECT_EQ(error(replace(good, "10 20 30 40\n", "10 20 30 41\n")), ":22: tetrahedron 0 references node 41, which is not in $Nodes");
  EXPECT_EQ(error(replace(good, "10 20 30 40\n", "10 20 30\n")), ":22: line ends early, expected tetrahedron node id");
  EXPECT_EQ(error(replace(good, "$Elements\n5", "$Elements\n6")), ":24: bad integer '$EndElements' for element id");
  EXPECT_EQ(error(replace(good, "2.2 0 8", "3.0 0 8")), ":2: unsupported .msh format version 3.0 (supported: 2.2, 4.1)");
  EXPECT_EQ(error(replace(good, "$EndNodes", "$EndNode")), ":16: expected $EndNodes (section $Nodes began on line 9), found '$EndNode'");
  // $PhysicalNames is read (surface group names): its end is checked like $Nodes'
  EXPECT_EQ(error(replace(good, "$EndPhysicalNames", "")),
            ":9: expected $EndPhysicalNames (section $PhysicalNames began on line 4), found '$Nodes'");
  EXPECT_EQ(error(replace(good, "$PhysicalNames\n2", "$PhysicalNames\n3")), ":8: bad integer '$EndPhysicalNames' for physical dimension");
  std::string no_tets = replace(replace(good, "4 4 2 7 1 10 20 30 40\n", "4 2 2 5 1 10 20 30\n"), "5 4 3 9 2 0 20 30 40 7\n", "5 15 2 0 7 7\n");
  EXPECT_EQ(error(no_tets), ": the mesh has no 4-node tetrahedra");
  std::string v41 = small("two_tets_v41.msh");
  EXPECT_EQ(error(replace(v41, "3 5 7 40", "3 4 7 40")), ":20: node blocks hold more nodes than the 4 announced");
  EXPECT_EQ(error(replace(v41, "3 1 4 1\n2 10 20 30 40", "3 1 4 1\n2 10 20 30 40 50")), ":31: a 4-node tetrahedron line has extra values");
  EXPECT_EQ(error(replace(v41, "0 0 1 2\n", "0 0 1 3\n")), ":9: bad integer '$EndEntities' for entity tag");
}

TEST_F(MalformedInput, VtkLegacy) {
  std::string good = small("two_tets_v51.vtk");
  EXPECT_EQ(error(replace(good, "CELL_TYPES 3\n1\n10", "CELL_TYPES 3\n1\n99")), ":20: unknown VTK cell type 99 for cell 1");
  EXPECT_EQ(error(replace(good, "CELL_TYPES 3", "CELL_TYPES 4")), ":18: CELL_TYPES announces 4 cells, CELLS announced 3");
  EXPECT_EQ(error(replace(good, "0 1 5 9", "0 1 5 8")), ":11: OFFSETS must start at 0 and end at the CONNECTIVITY size 9");
  EXPECT_EQ(error(replace(replace(good, "0 1 5 9", "0 1 4 9"), "CELL_TYPES 3\n1\n10", "CELL_TYPES 3\n1\n10")),
            ":11: cell 1 is a tetrahedron (type 10) with 3 points");
  EXPECT_EQ(error(replace(good, "1 2 3 4\n", "1 2 3 5\n")), ":11: cell 2 references point 5 (the file has 5 points)");
  EXPECT_EQ(error(replace(good, "0 0 1  1 1 1", "0 0 1  1 1.2.3 1")), ":10: bad number '1.2.3' in POINTS");
  EXPECT_EQ(error(replace(good, "DATASET UNSTRUCTURED_GRID", "DATASET POLYDATA")), ":4: DATASET POLYDATA is not UNSTRUCTURED_GRID");
  EXPECT_EQ(error(replace(good, "CELL_DATA 3", "CELL_DATA 4")), ":25: CELL_DATA announces 4 values, the mesh has 3 cells");
  EXPECT_EQ(error(replace(good, "POINTS 5 float", "POINTS 6 float")), ":11: bad number 'CELLS' in POINTS");
  EXPECT_EQ(error(replace(good, "ASCII", "TEXT")), ":3: expected ASCII or BINARY, found 'TEXT'");
  EXPECT_EQ(error(replace(good, "VECTORS", "VECTOR")), ":23: unknown keyword 'VECTOR'");
  // Version 2 layout: "CELLS n size" with a count list.
  std::string v2 = "# vtk DataFile Version 2.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                   "CELLS 2 7\n4 0 1 2 3\n1 0\nCELL_TYPES 2\n10 1\n";
  std::string p = test::write_bytes(dir_ / "v2.vtk", v2);
  EXPECT_EQ(read_tet_mesh(p).n_tets(), 1u);
  EXPECT_EQ(error(replace(v2, "CELLS 2 7", "CELLS 2 8")), ":10: bad integer 'CELL_TYPES' in CELLS");
  EXPECT_EQ(error(replace(v2, "4 0 1 2 3\n1 0", "4 0 1 2 3\n9 0")), ":7: cell 1 claims 9 points, more than the cell list holds");
  EXPECT_EQ(error(replace(v2, "CELL_TYPES 2\n10 1", "CELL_TYPES 2\n10 1 5")), ":11: unknown keyword '5'");
  EXPECT_EQ(error(replace(v2, "10 1\n", "1 1\n")), ": the mesh has no 4-node tetrahedra");
}

TEST_F(MalformedInput, VtkLegacyBinary) {
  // finger.vtk is BINARY big-endian; cut it inside the POINTS block and inside CELL_TYPES.
  std::string finger = test::read_bytes(test::source_path("scenes/finger/finger.vtk"));
  std::string msg = error(finger.substr(0, 500), "finger_cut.vtk");
  EXPECT_NE(msg.find(":5: binary POINTS data, byte offset 102: truncated"), std::string::npos) << msg;
  msg = error(finger.substr(0, finger.size() - 10), "finger_cut2.vtk");
  EXPECT_NE(msg.find("binary CELL_TYPES data"), std::string::npos) << msg;
  std::string bad = finger;
  bad[bad.size() - 1] = 99;  // the last cell type
  msg = error(bad, "finger_type.vtk");
  EXPECT_NE(msg.find("unknown VTK cell type 99 for cell 808"), std::string::npos) << msg;
}

TEST_F(MalformedInput, Gid) {
  std::string good = small("two_tets.gidmsh");
  EXPECT_EQ(error(replace(good, "1 5 6 7 8 3", "1 5 6 7 80 3")), ":17: element references node 80, which is not in Coordinates");
  EXPECT_EQ(error(replace(good, "6      1 0 0", "6      1 0 0.0.1")), ":5: bad number '0.0.1' for z");
  EXPECT_EQ(error(replace(good, "6      1 0 0", "5      1 0 0")), ":5: duplicate node id 5");
  EXPECT_EQ(error(good.substr(0, good.find("End Elements\n", 300))), ":19: missing 'End Elements'");
  EXPECT_EQ(error(replace(good, "1 5 6 7 8 3", "1 5 6 7 8 3 4")), ":17: extra values on the line of element 1");
  EXPECT_EQ(error(replace(good, "Elements\n1 5 6 7 8", "Elementz\n1 5 6 7 8")), ":16: unexpected 'Elementz' (expected MESH, Coordinates or Elements)");
}

TEST_F(MalformedInput, Stl) {
  std::string good = small("two_tets_ascii.stl");
  EXPECT_EQ(stl_error(replace(good, "vertex 0 1 0", "vertex 0 1.2.3 0")), ":5: bad number '1.2.3' for vertex y");
  EXPECT_EQ(stl_error(replace(good, "endloop", "endlop")), ":7: expected 'endloop', found 'endlop'");
  EXPECT_EQ(stl_error(good.substr(0, good.size() / 2)).rfind(":", 0), 0u);
  EXPECT_EQ(stl_error(replace(good, "endsolid tet\n", "")), ":30: missing 'endsolid'");
  EXPECT_EQ(stl_error("solid x\nendsolid x\n"), ": the STL file has no triangles");
}

// Prefixes and single-byte corruptions of the small files either read or throw InputError.
TEST_F(MalformedInput, PrefixesAndByteFlipsOfSmallFiles) {
  for (const char* f : {"two_tets_v22.msh", "two_tets_v41.msh", "two_tets_v51.vtk", "two_tets.gidmsh", "two_tets_ascii.stl"}) {
    std::string good = small(f);
    bool stl = std::string(f).ends_with(".stl");
    std::string path = (dir_ / "fuzz").string();
    // Prime strides so the sampled cut and flip positions cover every kind of token.
    for (std::size_t k = 0; k < 2 * good.size(); k += (k < good.size() ? 3 : 5)) {
      std::string bad = k < good.size() ? good.substr(0, k) : good;
      if (k >= good.size()) bad[k - good.size()] = static_cast<char>(bad[k - good.size()] ^ 0x1f);
      test::write_bytes(path, bad);
      try {
        if (stl) {
          TriSurface s = read_stl(path);
          for (auto t : s.triangles) ASSERT_LT(static_cast<std::size_t>(t), s.n_vertices());
        } else {
          TetMesh m = read_tet_mesh(path);
          for (auto t : m.tets) ASSERT_LT(static_cast<std::size_t>(t), m.n_nodes());
          ASSERT_EQ(m.region.size(), m.n_tets());
        }
      } catch (const InputError& e) {
        ASSERT_EQ(std::string(e.what()).rfind(path + ":", 0), 0u) << e.what();
      }
    }
  }
}

// Not a timing assertion (shared machines): reads a generated 100k-tet ASCII .msh and reports the rate.
TEST_F(MalformedInput, LargeAsciiMshReadsQuickly) {
  const int n = 30;  // (n+1)^3 nodes, 5 n^3 = 135000 tets
  std::string s = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" + std::to_string((n + 1) * (n + 1) * (n + 1)) + "\n";
  char buf[128];
  auto id = [&](int i, int j, int k) { return 1 + i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        std::snprintf(buf, sizeof buf, "%d %.16g %.16g %.16g\n", id(i, j, k), i / 3.0, j / 7.0, k / 11.0);
        s += buf;
      }
  s += "$EndNodes\n$Elements\n" + std::to_string(5 * n * n * n) + "\n";
  int e = 0;
  const int five[5][4] = {{0, 1, 3, 4}, {1, 2, 3, 6}, {1, 4, 5, 6}, {3, 4, 6, 7}, {1, 3, 4, 6}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        int c[8] = {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                    id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        for (const auto& t : five) {
          std::snprintf(buf, sizeof buf, "%d 4 2 1 1 %d %d %d %d\n", ++e, c[t[0]], c[t[1]], c[t[2]], c[t[3]]);
          s += buf;
        }
      }
  s += "$EndElements\n";
  std::string path = test::write_bytes(dir_ / "big.msh", s);
  auto t0 = std::chrono::steady_clock::now();
  TetMesh m = read_tet_mesh(path);
  double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(m.n_tets(), static_cast<std::size_t>(5 * n * n * n));
  EXPECT_NEAR(test::total_volume(m), (n / 3.0) * (n / 7.0) * (n / 11.0), 1e-9);
  std::printf("read %zu tets (%.1f MB) in %.3f s\n", m.n_tets(), s.size() / 1e6, sec);
}

}  // namespace
}  // namespace tendril
