// Writes the VTK XML seeds of fuzz_vtk_xml into the folder given: the two-tetrahedron mesh of
// tests/data/mesh_io in every encoding the reader handles (ascii, inline base64, appended raw
// and base64, zlib blocks, 64-bit headers, big-endian, Float32 points, Int64 cells), made with
// the tests' own reference writer (tests/mesh_io/mesh_io_test_util.hpp).
#include <cstdio>
#include <string>

#include "mesh_io/mesh_io_test_util.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  using tendril::test::VtuStyle;
  const std::vector<double> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
  // two tetrahedra, a triangle (type 5) and a vertex (type 1) that the reader skips
  const std::vector<std::pair<int, std::vector<std::int64_t>>> cells = {
      {10, {0, 1, 2, 3}}, {5, {1, 2, 3}}, {10, {1, 2, 3, 4}}, {1, {4}}};
  const std::vector<std::int32_t> region = {3, 0, 4, 0};
  struct Seed {
    const char* name;
    VtuStyle style;
  };
  auto style = [](VtuStyle::Format f) {
    VtuStyle s;
    s.format = f;
    return s;
  };
  std::vector<Seed> seeds;
  seeds.push_back({"ascii", style(VtuStyle::Ascii)});
  seeds.push_back({"base64", style(VtuStyle::Binary)});
  {
    VtuStyle s = style(VtuStyle::Binary);
    s.one_stream = true;
    seeds.push_back({"base64-one-stream", s});
  }
  {
    VtuStyle s = style(VtuStyle::Binary);
    s.zlib = true;
    s.block = 16;
    seeds.push_back({"base64-zlib", s});
  }
  seeds.push_back({"appended-raw", style(VtuStyle::AppendedRaw)});
  {
    VtuStyle s = style(VtuStyle::AppendedRaw);
    s.zlib = true;
    s.header64 = true;
    s.block = 32;
    seeds.push_back({"appended-raw-zlib-header64", s});
  }
  {
    VtuStyle s = style(VtuStyle::AppendedBase64);
    s.big_endian = true;
    s.float32 = true;
    s.int64 = true;
    seeds.push_back({"appended-base64-bigendian-float32-int64", s});
  }
  for (const Seed& seed : seeds) {
    const std::string path = std::string(argv[1]) + "/two_tets-" + seed.name + ".vtu";
    tendril::test::write_bytes(path, tendril::test::make_vtu(xyz, cells, region, seed.style));
  }
  return 0;
}
