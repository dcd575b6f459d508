// Reference: make_vtu in mesh_io_test_util.hpp, a VTK XML writer independent of engine/mesh_io
// (own base64, zlib blocks per vtkZLibDataCompressor, both byte orders). Coordinates must
// round-trip exactly (Float64) or as float (Float32).
#include <gtest/gtest.h>

#include "engine/mesh_io/read_mesh.hpp"
#include "engine/mesh_io/write_vtu.hpp"
#include "mesh_io_test_util.hpp"

namespace tendril {
namespace {

// A 3x3x3-node grid, 5 tets per cube cell, plus a triangle and a vertex cell to be skipped.
struct Grid {
  std::vector<double> xyz;
  std::vector<std::pair<int, std::vector<std::int64_t>>> cells;
  std::vector<std::int32_t> region;
  std::vector<std::int32_t> tets, tet_region;
};

Grid make_grid() {
  Grid g;
  const int n = 3;
  auto id = [&](int i, int j, int k) { return static_cast<std::int64_t>(i + n * (j + n * k)); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g.xyz.insert(g.xyz.end(), {0.1 * i + 1.0 / 3.0, 0.2 * j, 0.3 * k - 1e-7});
  g.cells.push_back({5, {0, 1, 3}});
  g.region.push_back(99);
  for (int k = 0; k + 1 < n; ++k)
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        std::int64_t c[8] = {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                             id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        const int five[5][4] = {{0, 1, 3, 4}, {1, 2, 3, 6}, {1, 4, 5, 6}, {3, 4, 6, 7}, {1, 3, 4, 6}};
        for (const auto& t : five) {
          std::vector<std::int64_t> v = {c[t[0]], c[t[1]], c[t[2]], c[t[3]]};
          g.cells.push_back({10, v});
          std::int32_t r = 1 + i + 2 * k;
          g.region.push_back(r);
          for (auto x : v) g.tets.push_back(static_cast<std::int32_t>(x));
          g.tet_region.push_back(r);
        }
      }
  g.cells.push_back({1, {5}});
  g.region.push_back(98);
  return g;
}

using Style = test::VtuStyle;

class VtkXmlVariant : public ::testing::TestWithParam<Style> {};

TEST_P(VtkXmlVariant, ReadsReferenceFile) {
  const Style st = GetParam();
  Grid g = make_grid();
  auto dir = test::temp_dir("vtu");
  std::string path = test::write_bytes(dir / "grid.vtk", test::make_vtu(g.xyz, g.cells, g.region, st));
  EXPECT_EQ(detect_mesh_format(path), MeshFormat::VtkXml);
  TetMesh m = read_tet_mesh(path);
  ASSERT_EQ(m.n_nodes(), g.xyz.size() / 3);
  for (std::size_t i = 0; i < g.xyz.size(); ++i) {
    double want = st.float32 ? static_cast<double>(static_cast<float>(g.xyz[i])) : g.xyz[i];
    if (st.format == Style::Ascii) ASSERT_NEAR(m.nodes[i], want, 1e-15) << i;  // printed with %.17g
    else ASSERT_EQ(m.nodes[i], want) << i;
  }
  EXPECT_EQ(m.tets, g.tets);
  EXPECT_EQ(m.region, g.tet_region);  // the Int32 "region" array, not the Float64 "quality" before it
  std::filesystem::remove_all(dir);
}

Style style(Style::Format f, bool zlib, bool h64, bool big, bool f32, bool i64, bool one = false) {
  Style s;
  s.format = f;
  s.zlib = zlib;
  s.header64 = h64;
  s.big_endian = big;
  s.float32 = f32;
  s.int64 = i64;
  s.one_stream = one;
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    Formats, VtkXmlVariant,
    ::testing::Values(style(Style::Ascii, false, false, false, false, false),
                      style(Style::Ascii, false, false, true, true, true),
                      style(Style::Binary, false, false, false, false, false),
                      style(Style::Binary, false, false, false, false, false, true),
                      style(Style::Binary, false, true, false, true, true, true),
                      style(Style::Binary, false, true, true, false, false),
                      style(Style::Binary, true, false, false, false, false),
                      style(Style::Binary, true, true, false, true, true),
                      style(Style::Binary, true, true, true, false, true),
                      style(Style::AppendedRaw, false, false, false, false, false),
                      style(Style::AppendedRaw, false, true, true, true, true),
                      style(Style::AppendedRaw, true, false, false, false, false),
                      style(Style::AppendedRaw, true, true, true, false, true),
                      style(Style::AppendedBase64, false, false, false, false, false),
                      style(Style::AppendedBase64, false, true, true, false, true),
                      style(Style::AppendedBase64, true, false, false, true, false),
                      style(Style::AppendedBase64, true, true, false, false, true)));

TEST(VtkXml, TruncatedAndCorruptedVariantsFailCleanly) {
  Grid g = make_grid();
  auto dir = test::temp_dir("vtu-bad");
  for (Style st : {style(Style::Binary, true, true, false, false, false), style(Style::AppendedRaw, true, false, false, false, false),
                   style(Style::AppendedRaw, false, false, false, false, false), style(Style::AppendedBase64, true, false, false, false, false),
                   style(Style::Ascii, false, false, false, false, false)}) {
    std::string good = test::make_vtu(g.xyz, g.cells, g.region, st);
    for (std::size_t cut = 0; cut < good.size(); cut += 41) {
      std::string p = test::write_bytes(dir / "cut.vtu", good.substr(0, cut));
      try {
        read_tet_mesh(p);
      } catch (const InputError& e) {
        ASSERT_EQ(std::string(e.what()).rfind(p + ":", 0), 0u) << e.what();
      }
    }
    for (std::size_t at = 0; at < good.size(); at += 37) {
      std::string bad = good;
      bad[at] = static_cast<char>(bad[at] ^ 0x5a);
      std::string p = test::write_bytes(dir / "flip.vtu", bad);
      try {
        TetMesh m = read_tet_mesh(p);
        for (auto t : m.tets) ASSERT_TRUE(t >= 0 && static_cast<std::size_t>(t) < m.n_nodes());
      } catch (const InputError&) {
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(VtkXml, Errors) {
  auto dir = test::temp_dir("vtu-err");
  Grid g = make_grid();
  Style ascii = style(Style::Ascii, false, false, false, false, false);
  std::string good = test::make_vtu(g.xyz, g.cells, g.region, ascii);
  auto err = [&](std::string text) {
    std::string p = test::write_bytes(dir / "e.vtu", text);
    return test::input_error([&] { read_tet_mesh(p); });
  };
  auto replace = [&](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  EXPECT_NE(err(replace(good, "UnstructuredGrid\" version", "PolyData\" version")).find("not UnstructuredGrid"), std::string::npos);
  EXPECT_NE(err(replace(good, "NumberOfPoints=\"27\"", "NumberOfPoints=\"28\"")).find("has 81 values, expected 84"), std::string::npos);
  EXPECT_NE(err(replace(good, "Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n",
                        "Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\nnan "))
                .find("bad number 'nan'"), std::string::npos);
  std::string bad_type = replace(good, "\n5 10 10", "\n5 99 10");
  std::string msg = err(bad_type);
  EXPECT_NE(msg.find("unknown VTK cell type 99"), std::string::npos) << msg;
  // Line of the "types" DataArray tag.
  std::size_t line = 1 + std::count(bad_type.begin(), bad_type.begin() + bad_type.find("Name=\"types\""), '\n');
  EXPECT_NE(msg.find(":" + std::to_string(line) + ":"), std::string::npos) << msg;
  EXPECT_NE(err(replace(good, "UInt32\"", "UInt32\" compressor=\"vtkLZ4DataCompressor\"")).find("unsupported compressor"), std::string::npos);
  EXPECT_NE(err("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\">\n<UnstructuredGrid>\n").find("no <Piece>"), std::string::npos);
  EXPECT_NE(err(replace(good, "<Cells>", "<Cells attr=>")).find("quoted"), std::string::npos);
  // A connectivity entry outside the points.
  std::string conn = replace(good, "Name=\"connectivity\" NumberOfComponents=\"1\" format=\"ascii\">\n0 1 3 ",
                             "Name=\"connectivity\" NumberOfComponents=\"1\" format=\"ascii\">\n0 1 3000 ");
  EXPECT_EQ(err(conn), "");  // only the skipped triangle refers to it
  conn = replace(good, "\n0 1 3 0 1 3 9 ", "\n0 1 3 0 1 3 2000 ");
  EXPECT_NE(err(conn).find("references point 2000"), std::string::npos) << err(conn);
  // Compressed size header that disagrees with the array length.
  Style z = style(Style::Binary, true, false, false, false, false);
  std::string zgood = test::make_vtu(g.xyz, g.cells, g.region, z);
  EXPECT_NE(err(replace(zgood, "NumberOfCells=\"42\"", "NumberOfCells=\"41\"")), "");
  std::filesystem::remove_all(dir);
}

TEST(WriteVtu, RoundTripThroughOurReader) {
  Grid g = make_grid();
  auto dir = test::temp_dir("write-vtu");
  std::vector<VtuField> fields;
  fields.push_back({"displacement", 3, false, std::vector<double>(g.xyz.size(), 0.25)});
  std::vector<double> region(g.tet_region.begin(), g.tet_region.end());
  fields.push_back({"region", 1, true, region});
  fields.push_back({"stress", 6, true, std::vector<double>(6 * g.tet_region.size(), -1.5)});
  std::string path = (dir / "out.vtu").string();
  write_vtu(path, g.xyz, g.tets, fields);
  EXPECT_EQ(detect_mesh_format(path), MeshFormat::VtkXml);
  TetMesh m = read_tet_mesh(path);
  EXPECT_EQ(m.nodes, g.xyz);  // Float64 base64: exact
  EXPECT_EQ(m.tets, g.tets);
  EXPECT_EQ(m.region, g.tet_region);
  std::string text = test::read_bytes(path);
  EXPECT_NE(text.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(text.find("Name=\"stress\" NumberOfComponents=\"6\""), std::string::npos);
  EXPECT_THROW(write_vtu((dir / "no/such/dir/x.vtu").string(), g.xyz, g.tets, {}), InputError);
  std::filesystem::remove_all(dir);
}

TEST(WriteVtu, PvdCollection) {
  auto dir = test::temp_dir("pvd");
  std::string path = (dir / "run.pvd").string();
  write_pvd(path, {{0.0, "step_0000.vtu"}, {0.01, "step_0001.vtu"}, {0.1, "a&b.vtu"}});
  std::string text = test::read_bytes(path);
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(text.find("timestep=\"0.01\" group=\"\" part=\"0\" file=\"step_0001.vtu\""), std::string::npos);
  EXPECT_NE(text.find("file=\"a&amp;b.vtu\""), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 8);
  EXPECT_THROW(write_pvd((dir / "missing/x.pvd").string(), {}), InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tendril
