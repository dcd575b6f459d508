// GiD ASCII mesh: "MESH dimension 3 ElemType Tetrahedra Nnode 4", then Coordinates and Elements
// blocks with 1-based ids; an element line may end with its material number (the region tag).
#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

TetMesh read_gid(const std::string& path, std::string_view data) {
  Cursor c(data, path);
  TetMesh mesh;
  IdMap ids;
  ids.reserve(data.size() / 32, data.size());
  std::vector<std::int64_t> raw;     // element node ids, resolved at the end
  std::vector<std::size_t> raw_pos;  // line of each tetrahedron
  bool tet_block = false;
  int dim = 3;
  bool have_mesh = false;
  auto lower_is = [](std::string_view t, std::string_view w) { return iequals(t, w); };
  while (true) {
    c.skip_space();
    if (c.at_end()) break;
    LineTokens ln = line_tokens(c);
    std::string_view kw = ln.next();
    if (kw.starts_with("#")) continue;
    if (lower_is(kw, "MESH")) {
      have_mesh = true;
      std::string_view elem_type, t;
      std::int64_t nnode = 0;
      dim = 3;
      while (!(t = ln.next()).empty()) {
        if (lower_is(t, "dimension")) dim = static_cast<int>(ln.next_int("dimension"));
        else if (lower_is(t, "ElemType")) elem_type = ln.next();
        else if (lower_is(t, "Nnode")) nnode = ln.next_int("Nnode");
      }
      if (dim != 2 && dim != 3) ln.fail("dimension must be 2 or 3");
      tet_block = lower_is(elem_type, "Tetrahedra") && nnode == 4;
    } else if (lower_is(kw, "Coordinates")) {
      if (!have_mesh) ln.fail("Coordinates before the MESH header");
      while (true) {
        c.skip_space();
        if (c.at_end()) c.fail_at(c.pos(), "missing 'End Coordinates'");
        LineTokens row = line_tokens(c);
        std::string_view first = row.next();
        if (lower_is(first, "End")) break;
        if (first.starts_with("#")) continue;
        std::int64_t id;
        if (!parse_int(first, id)) row.fail("bad node id '" + std::string(first.substr(0, 40)) + "'");
        double x = row.next_double("x"), y = row.next_double("y"), z = dim == 3 ? row.next_double("z") : 0.0;
        if (!row.empty()) row.fail("extra values after the coordinates of node " + std::to_string(id));
        if (!ids.add(id, static_cast<std::int32_t>(mesh.n_nodes()))) row.fail("duplicate node id " + std::to_string(id));
        mesh.nodes.insert(mesh.nodes.end(), {x, y, z});
      }
    } else if (lower_is(kw, "Elements")) {
      if (!have_mesh) ln.fail("Elements before the MESH header");
      while (true) {
        c.skip_space();
        if (c.at_end()) c.fail_at(c.pos(), "missing 'End Elements'");
        LineTokens row = line_tokens(c);
        std::string_view first = row.next();
        if (lower_is(first, "End")) break;
        if (first.starts_with("#") || !tet_block) continue;
        std::int64_t id;
        if (!parse_int(first, id)) row.fail("bad element id '" + std::string(first.substr(0, 40)) + "'");
        for (int k = 0; k < 4; ++k) raw.push_back(row.next_int("tetrahedron node id"));
        std::int64_t material = row.empty() ? 0 : row.next_int("material number");
        if (!row.empty()) row.fail("extra values on the line of element " + std::to_string(id));
        if (material < INT32_MIN || material > INT32_MAX) row.fail("material number out of range");
        mesh.region.push_back(static_cast<std::int32_t>(material));
        raw_pos.push_back(row.pos());
      }
    } else {
      ln.fail("unexpected '" + std::string(kw.substr(0, 40)) + "' (expected MESH, Coordinates or Elements)");
    }
  }
  mesh.tets.resize(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k) {
    std::int32_t idx = ids.find(raw[k]);
    if (idx < 0) c.fail_at(raw_pos[k / 4], "element references node " + std::to_string(raw[k]) + ", which is not in Coordinates");
    mesh.tets[k] = idx;
  }
  return mesh;
}

}  // namespace tendril::mesh_io_detail
