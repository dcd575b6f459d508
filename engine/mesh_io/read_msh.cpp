// Gmsh .msh 2.2 and 4.1, ASCII and binary. Keeps 4-node tetrahedra (element type 4) and the
// 3-node triangles (type 2) that belong to a physical surface group, with the groups' names
// ($PhysicalNames): cavity walls can be named by their group. Triangles outside any physical
// group are stepped over like every other element type.
#include <algorithm>
#include <map>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

namespace {

constexpr int kTet4 = 4;
constexpr int kTri3 = 2;
constexpr std::int64_t kMaxCount = std::numeric_limits<std::int32_t>::max();

// Nodes per Gmsh element type (0: unknown). Needed to step over binary element blocks.
int gmsh_nodes_per_element(std::int64_t type) {
  static constexpr int table[] = {0,  2,  3,  4,  4,  8,  6,  5,  3,  6,  9,  10, 27, 18, 14, 1,
                                  8,  20, 15, 13, 9,  10, 12, 15, 15, 21, 4,  5,  6,  20, 35, 56};
  if (type >= 0 && type < static_cast<std::int64_t>(std::size(table))) return table[type];
  if (type == 92) return 64;
  if (type == 93) return 125;
  return 0;
}

struct MshReader {
  Cursor c;
  bool binary = false;
  bool swap = false;  // binary written on a machine of the other byte order
  int version = 0;    // 2 or 4
  int size_t_bytes = 8;
  bool have_nodes = false;
  bool have_elements = false;
  std::unordered_map<std::int32_t, std::int32_t> volume_physical;  // msh 4.1 $Entities
  std::unordered_map<std::int32_t, std::vector<std::int32_t>> surface_physical;  // msh 4.1: surface entity -> groups
  std::map<std::int32_t, std::string> surface_groups;  // physical tag -> name ("" until $PhysicalNames names it)
  IdMap ids;
  std::vector<std::int64_t> tet_ids;  // raw node ids, resolved after $Nodes (may come later)
  std::vector<std::size_t> tet_pos;   // where each tet was read, for messages
  std::vector<std::int64_t> tri_ids;  // raw node ids of the kept triangles
  std::vector<std::size_t> tri_pos;
  TetMesh mesh;

  MshReader(std::string_view data, const std::string& path) : c(data, path) {}

  template <class T>
  T bin(const char* p) const {
    return load<T>(p, swap != (std::endian::native == std::endian::big));
  }

  std::int64_t bin_size(const char* p) const {
    std::uint64_t v = size_t_bytes == 8 ? bin<std::uint64_t>(p) : bin<std::uint32_t>(p);
    return v > static_cast<std::uint64_t>(kMaxCount) ? -1 : static_cast<std::int64_t>(v);
  }

  // Reads a count (ASCII) or size_t (binary) in [0, kMaxCount].
  std::int64_t count(const char* what, const char* section, std::size_t sec_pos) {
    if (!binary) return c.read_int(what, 0, kMaxCount);
    std::size_t at = c.pos();
    std::int64_t v = bin_size(c.take_bytes(size_t_bytes, section, sec_pos));
    if (v < 0) c.fail_binary(sec_pos, section, at, std::string(what) + " is out of range");
    return v;
  }

  std::int32_t bin_int(const char* section, std::size_t sec_pos) {
    return bin<std::int32_t>(c.take_bytes(4, section, sec_pos));
  }

  void run() {
    while (true) {
      c.skip_space();
      if (c.at_end()) break;
      std::string_view t = c.token();
      if (t.empty() || t[0] != '$') c.fail("expected a section such as $Nodes, found '" + std::string(t.substr(0, 40)) + "'");
      std::string name(t.substr(1));
      std::size_t sec_pos = c.token_pos();
      if (version == 0 && name != "MeshFormat") c.fail("expected $MeshFormat first");
      // msh 4.1 binary sections start with binary counts right after the section line.
      if (binary && version == 4 && (name == "Entities" || name == "Nodes" || name == "Elements")) c.skip_line();
      if (name == "MeshFormat") {
        mesh_format(sec_pos);
      } else if (name == "PhysicalNames") {
        physical_names();
      } else if (name == "Entities") {
        if (version == 4) entities(sec_pos); else skip_section(name);
        continue;
      } else if (name == "Nodes") {
        if (have_nodes) c.fail("second $Nodes section");
        version == 2 ? nodes2(sec_pos) : nodes4(sec_pos);
        have_nodes = true;
      } else if (name == "Elements") {
        if (have_elements) c.fail("second $Elements section");
        version == 2 ? elements2(sec_pos) : elements4(sec_pos);
        have_elements = true;
      } else {
        skip_section(name);
        continue;
      }
      end_section(name, sec_pos);
    }
    if (!have_nodes) c.fail_at(c.data().size(), "no $Nodes section");
    if (!have_elements) c.fail_at(c.data().size(), "no $Elements section");
    mesh.tets.resize(tet_ids.size());
    for (std::size_t k = 0; k < tet_ids.size(); ++k) {
      std::int32_t idx = ids.find(tet_ids[k]);
      if (idx < 0) {
        c.fail_at(tet_pos[k / 4], "tetrahedron " + std::to_string(k / 4) + " references node " +
                                      std::to_string(tet_ids[k]) + ", which is not in $Nodes");
      }
      mesh.tets[k] = idx;
    }
    mesh.triangles.resize(tri_ids.size());
    for (std::size_t k = 0; k < tri_ids.size(); ++k) {
      std::int32_t idx = ids.find(tri_ids[k]);
      if (idx < 0) {
        c.fail_at(tri_pos[k / 3], "triangle " + std::to_string(k / 3) + " references node " +
                                      std::to_string(tri_ids[k]) + ", which is not in $Nodes");
      }
      mesh.triangles[k] = idx;
    }
    for (std::int32_t tag : mesh.triangle_region) surface_groups.emplace(tag, "");
    for (const auto& [tag, name] : surface_groups) mesh.surface_groups.push_back({tag, name});
  }

  // $PhysicalNames (text in every variant): `dim tag "name"` per line; keeps dimension 2.
  void physical_names() {
    std::int64_t n = c.read_int("number of physical names", 0, kMaxCount);
    c.skip_line();
    for (std::int64_t i = 0; i < n; ++i) {
      c.skip_space();
      if (c.at_end()) c.fail_at(c.pos(), "unexpected end of file in $PhysicalNames");
      LineTokens ln = line_tokens(c);
      std::int64_t dim = ln.next_int("physical dimension");
      std::int64_t tag = ln.next_int("physical tag");
      if (tag < INT32_MIN || tag > INT32_MAX) ln.fail("physical tag out of range");
      std::string name(ln.rest());
      if (name.size() >= 2 && name.front() == '"' && name.back() == '"') name = name.substr(1, name.size() - 2);
      if (dim == 2) surface_groups[static_cast<std::int32_t>(tag)] = name;
    }
  }

  void add_triangle(const std::int64_t* node_ids, std::int32_t physical, std::size_t pos) {
    tri_ids.insert(tri_ids.end(), node_ids, node_ids + 3);
    tri_pos.push_back(pos);
    mesh.triangle_region.push_back(physical);
  }

  void end_section(const std::string& name, std::size_t sec_pos) {
    std::string_view t = c.token();
    if (t != "$End" + name) {
      c.fail("expected $End" + name + " (section $" + name + " began on line " +
             std::to_string(c.line_of(sec_pos)) + "), found '" + std::string(t.substr(0, 40)) + "'");
    }
  }

  void skip_section(const std::string& name) {
    std::string end = "\n$End" + name;
    std::size_t at = c.data().find(end, c.pos());
    if (at == std::string_view::npos) c.fail("missing $End" + name);
    c.seek(at + end.size());
  }

  void mesh_format(std::size_t sec_pos) {
    std::string_view v = c.expect_token("format version");
    if (v == "2" || v == "2.0" || v == "2.1" || v == "2.2") {
      version = 2;
    } else if (v == "4.1") {
      version = 4;
    } else {
      c.fail("unsupported .msh format version " + std::string(v.substr(0, 20)) + " (supported: 2.2, 4.1)");
    }
    std::int64_t file_type = c.read_int("file type", 0, 1);
    size_t_bytes = static_cast<int>(c.read_int("data size", 4, 8));
    if (size_t_bytes != 4 && size_t_bytes != 8) c.fail("data size must be 4 or 8");
    binary = file_type == 1;
    if (binary) {
      c.skip_line();
      std::size_t at = c.pos();
      const char* p = c.take_bytes(4, "$MeshFormat", sec_pos);
      std::int32_t one;
      std::memcpy(&one, p, 4);
      if (one == 1) {
        swap = false;
      } else if (load<std::int32_t>(p, std::endian::native != std::endian::big) == 1) {
        swap = true;
      } else {
        c.fail_binary(sec_pos, "$MeshFormat", at, "the endianness check integer is not 1");
      }
    }
  }

  void entities(std::size_t sec_pos) {
    const char* S = "$Entities";
    std::int64_t n[4];
    for (auto& k : n) k = count("entity count", S, sec_pos);
    for (int dim = 0; dim < 4; ++dim) {
      for (std::int64_t e = 0; e < n[dim]; ++e) {
        std::int32_t tag;
        std::int64_t nphys;
        std::int32_t first_phys = 0;
        std::vector<std::int32_t>* groups = nullptr;  // surfaces keep every group they belong to
        int ncoords = dim == 0 ? 3 : 6;
        if (binary) {
          tag = bin_int(S, sec_pos);
          c.take_bytes(8 * ncoords, S, sec_pos);
          nphys = count("number of physical tags", S, sec_pos);
          const char* p = c.take_bytes(4 * static_cast<std::size_t>(nphys), S, sec_pos);
          if (nphys > 0) first_phys = bin<std::int32_t>(p);
          if (dim == 2 && nphys > 0) {
            groups = &surface_physical[tag];
            for (std::int64_t k = 0; k < nphys; ++k) groups->push_back(bin<std::int32_t>(p + 4 * k));
          }
          if (dim > 0) {
            std::int64_t nb = count("number of bounding entities", S, sec_pos);
            c.take_bytes(4 * static_cast<std::size_t>(nb), S, sec_pos);
          }
        } else {
          tag = static_cast<std::int32_t>(c.read_int("entity tag", INT32_MIN, INT32_MAX));
          for (int k = 0; k < ncoords; ++k) c.read_double("entity bounding box");
          nphys = c.read_int("number of physical tags", 0, kMaxCount);
          if (dim == 2 && nphys > 0) groups = &surface_physical[tag];
          for (std::int64_t k = 0; k < nphys; ++k) {
            auto ph = static_cast<std::int32_t>(c.read_int("physical tag", INT32_MIN, INT32_MAX));
            if (k == 0) first_phys = ph;
            if (groups) groups->push_back(ph);
          }
          if (dim > 0) {
            std::int64_t nb = c.read_int("number of bounding entities", 0, kMaxCount);
            for (std::int64_t k = 0; k < nb; ++k) c.read_int("bounding entity tag");
          }
        }
        if (dim == 3) volume_physical[tag] = nphys > 0 ? first_phys : 0;
        if (groups)
          for (std::int32_t g : *groups) surface_groups.emplace(g, "");
      }
    }
    end_section("Entities", sec_pos);
  }

  void add_node(std::int64_t id, double x, double y, double z, std::size_t pos) {
    auto index = static_cast<std::int32_t>(mesh.nodes.size() / 3);
    if (!ids.add(id, index)) c.fail_at(pos, "duplicate node id " + std::to_string(id));
    mesh.nodes.push_back(x);
    mesh.nodes.push_back(y);
    mesh.nodes.push_back(z);
  }

  void check_finite(const char* p, int n, std::size_t sec_pos, const char* section, std::size_t at) {
    for (int k = 0; k < n; ++k) {
      if (!std::isfinite(bin<double>(p + 8 * k))) c.fail_binary(sec_pos, section, at, "non-finite coordinate");
    }
  }

  void nodes2(std::size_t sec_pos) {
    std::int64_t n = c.read_int("number of nodes", 0, kMaxCount);
    ids.reserve(static_cast<std::size_t>(n), c.data().size());
    mesh.nodes.reserve(std::min(3 * static_cast<std::size_t>(n), c.data().size() / 2));
    if (binary) {
      c.skip_line();
      for (std::int64_t i = 0; i < n; ++i) {
        std::size_t at = c.pos();
        const char* p = c.take_bytes(28, "$Nodes", sec_pos);
        check_finite(p + 4, 3, sec_pos, "$Nodes", at);
        add_node(bin<std::int32_t>(p), bin<double>(p + 4), bin<double>(p + 12), bin<double>(p + 20), sec_pos);
      }
      return;
    }
    for (std::int64_t i = 0; i < n; ++i) {
      std::int64_t id = c.read_int("node id");
      std::size_t pos = c.token_pos();
      double x = c.read_double("x"), y = c.read_double("y"), z = c.read_double("z");
      add_node(id, x, y, z, pos);
    }
  }

  void add_tet(const std::int64_t* node_ids, std::int32_t region, std::size_t pos) {
    tet_ids.insert(tet_ids.end(), node_ids, node_ids + 4);
    tet_pos.push_back(pos);
    mesh.region.push_back(region);
  }

  void elements2(std::size_t sec_pos) {
    const char* S = "$Elements";
    std::int64_t n = c.read_int("number of elements", 0, kMaxCount);
    if (!binary) {
      c.skip_line();
      for (std::int64_t i = 0; i < n; ++i) {
        c.skip_space();
        if (c.at_end()) c.fail_at(c.pos(), "unexpected end of file in $Elements (" + std::to_string(i) + " of " + std::to_string(n) + " elements read)");
        LineTokens ln = line_tokens(c);
        ln.next_int("element id");
        std::int64_t type = ln.next_int("element type");
        std::int64_t ntags = ln.next_int("number of tags");
        if (ntags < 0 || ntags > 1000) ln.fail("bad number of tags " + std::to_string(ntags));
        std::int32_t region = 0;
        for (std::int64_t k = 0; k < ntags; ++k) {
          std::int64_t tag = ln.next_int("element tag");
          if (k == 0) region = static_cast<std::int32_t>(tag);
        }
        if (type == kTri3 && region != 0) {  // msh 2: the first tag is the physical group (0: none)
          std::int64_t v[3];
          for (auto& x : v) x = ln.next_int("triangle node id");
          if (!ln.empty()) ln.fail("a 3-node triangle line has extra values");
          add_triangle(v, region, ln.pos());
          continue;
        }
        if (type != kTet4) continue;
        std::int64_t v[4];
        for (auto& x : v) x = ln.next_int("tetrahedron node id");
        if (!ln.empty()) ln.fail("a 4-node tetrahedron line has extra values");
        add_tet(v, region, ln.pos());
      }
      return;
    }
    c.skip_line();
    std::int64_t done = 0;
    while (done < n) {
      std::size_t at = c.pos();
      const char* h = c.take_bytes(12, S, sec_pos);
      std::int32_t type = bin<std::int32_t>(h), nfollow = bin<std::int32_t>(h + 4), ntags = bin<std::int32_t>(h + 8);
      int nn = gmsh_nodes_per_element(type);
      if (nn == 0) c.fail_binary(sec_pos, S, at, "unsupported element type " + std::to_string(type));
      if (nfollow <= 0 || nfollow > n - done) c.fail_binary(sec_pos, S, at, "bad element block size " + std::to_string(nfollow));
      if (ntags < 0 || ntags > 1000) c.fail_binary(sec_pos, S, at, "bad number of tags " + std::to_string(ntags));
      std::size_t per = 4 * (1 + static_cast<std::size_t>(ntags) + static_cast<std::size_t>(nn));
      for (std::int32_t e = 0; e < nfollow; ++e) {
        const char* p = c.take_bytes(per, S, sec_pos);
        if (type == kTri3 && ntags > 0 && bin<std::int32_t>(p + 4) != 0) {
          const char* q = p + 4 * (1 + ntags);
          std::int64_t v[3];
          for (int k = 0; k < 3; ++k) v[k] = bin<std::int32_t>(q + 4 * k);
          add_triangle(v, bin<std::int32_t>(p + 4), sec_pos);
          continue;
        }
        if (type != kTet4) continue;
        std::int32_t region = ntags > 0 ? bin<std::int32_t>(p + 4) : 0;
        const char* q = p + 4 * (1 + ntags);
        std::int64_t v[4];
        for (int k = 0; k < 4; ++k) v[k] = bin<std::int32_t>(q + 4 * k);
        add_tet(v, region, sec_pos);
      }
      done += nfollow;
    }
  }

  void nodes4(std::size_t sec_pos) {
    const char* S = "$Nodes";
    std::int64_t nblocks = count("number of entity blocks", S, sec_pos);
    std::int64_t n = count("number of nodes", S, sec_pos);
    count("minimum node tag", S, sec_pos);
    count("maximum node tag", S, sec_pos);
    ids.reserve(static_cast<std::size_t>(n), c.data().size());
    mesh.nodes.reserve(std::min(3 * static_cast<std::size_t>(n), c.data().size() / 2));
    std::int64_t total = 0;
    std::vector<std::int64_t> tags;
    for (std::int64_t b = 0; b < nblocks; ++b) {
      std::int64_t dim, parametric, nb;
      std::size_t block_pos = c.pos();
      if (binary) {
        dim = bin_int(S, sec_pos);
        bin_int(S, sec_pos);
        parametric = bin_int(S, sec_pos);
        nb = count("number of nodes in block", S, sec_pos);
        if (dim < 0 || dim > 3 || parametric < 0 || parametric > 1) c.fail_binary(sec_pos, S, block_pos, "bad node block header");
      } else {
        dim = c.read_int("entity dimension", 0, 3);
        block_pos = c.token_pos();
        c.read_int("entity tag");
        parametric = c.read_int("parametric flag", 0, 1);
        nb = c.read_int("number of nodes in block", 0, kMaxCount);
      }
      if (nb > n - total) c.fail_at(block_pos, "node blocks hold more nodes than the " + std::to_string(n) + " announced");
      int ncoord = 3 + (parametric ? static_cast<int>(dim) : 0);
      tags.resize(static_cast<std::size_t>(nb));
      if (binary) {
        const char* p = c.take_bytes(static_cast<std::size_t>(nb) * size_t_bytes, S, sec_pos);
        for (std::int64_t i = 0; i < nb; ++i) {
          tags[i] = size_t_bytes == 8 ? static_cast<std::int64_t>(bin<std::uint64_t>(p + 8 * i)) : bin<std::uint32_t>(p + 4 * i);
        }
        for (std::int64_t i = 0; i < nb; ++i) {
          std::size_t at = c.pos();
          const char* q = c.take_bytes(8 * static_cast<std::size_t>(ncoord), S, sec_pos);
          check_finite(q, 3, sec_pos, S, at);
          add_node(tags[i], bin<double>(q), bin<double>(q + 8), bin<double>(q + 16), sec_pos);
        }
      } else {
        for (auto& t : tags) t = c.read_int("node tag");
        for (std::int64_t i = 0; i < nb; ++i) {
          double x = c.read_double("x");
          std::size_t pos = c.token_pos();
          double y = c.read_double("y"), z = c.read_double("z");
          for (int k = 3; k < ncoord; ++k) c.read_double("parametric coordinate");
          add_node(tags[i], x, y, z, pos);
        }
      }
      total += nb;
    }
    if (total != n) c.fail("the node blocks hold " + std::to_string(total) + " nodes, the header announced " + std::to_string(n));
  }

  void elements4(std::size_t sec_pos) {
    const char* S = "$Elements";
    std::int64_t nblocks = count("number of entity blocks", S, sec_pos);
    std::int64_t n = count("number of elements", S, sec_pos);
    count("minimum element tag", S, sec_pos);
    count("maximum element tag", S, sec_pos);
    std::int64_t total = 0;
    for (std::int64_t b = 0; b < nblocks; ++b) {
      std::int64_t dim, tag, type, nb;
      std::size_t block_pos = c.pos();
      if (binary) {
        dim = bin_int(S, sec_pos);
        tag = bin_int(S, sec_pos);
        type = bin_int(S, sec_pos);
        nb = count("number of elements in block", S, sec_pos);
      } else {
        dim = c.read_int("entity dimension", 0, 3);
        block_pos = c.token_pos();
        tag = c.read_int("entity tag");
        type = c.read_int("element type");
        nb = c.read_int("number of elements in block", 0, kMaxCount);
      }
      if (nb > n - total) c.fail_at(block_pos, "element blocks hold more elements than the " + std::to_string(n) + " announced");
      std::int32_t region = 0;
      if (dim == 3) {
        auto it = volume_physical.find(static_cast<std::int32_t>(tag));
        if (it != volume_physical.end()) region = it->second;
      }
      // the triangles of a surface in physical groups are kept, once per group
      const std::vector<std::int32_t>* groups = nullptr;
      if (dim == 2 && type == kTri3) {
        auto it = surface_physical.find(static_cast<std::int32_t>(tag));
        if (it != surface_physical.end()) groups = &it->second;
      }
      if (binary) {
        int nn = gmsh_nodes_per_element(type);
        if (nn == 0) c.fail_binary(sec_pos, S, block_pos, "unsupported element type " + std::to_string(type));
        std::size_t per = static_cast<std::size_t>(size_t_bytes) * (1 + nn);
        for (std::int64_t e = 0; e < nb; ++e) {
          const char* p = c.take_bytes(per, S, sec_pos);
          if (groups) {
            std::int64_t v[3];
            for (int k = 0; k < 3; ++k) {
              const char* q = p + size_t_bytes * (1 + k);
              v[k] = size_t_bytes == 8 ? static_cast<std::int64_t>(bin<std::uint64_t>(q)) : bin<std::uint32_t>(q);
            }
            for (std::int32_t g : *groups) add_triangle(v, g, sec_pos);
            continue;
          }
          if (type != kTet4) continue;
          std::int64_t v[4];
          for (int k = 0; k < 4; ++k) {
            const char* q = p + size_t_bytes * (1 + k);
            v[k] = size_t_bytes == 8 ? static_cast<std::int64_t>(bin<std::uint64_t>(q)) : bin<std::uint32_t>(q);
          }
          add_tet(v, region, sec_pos);
        }
      } else {
        c.skip_line();
        for (std::int64_t e = 0; e < nb; ++e) {
          c.skip_space();
          if (c.at_end()) c.fail_at(c.pos(), "unexpected end of file in $Elements");
          if (groups) {
            LineTokens ln = line_tokens(c);
            ln.next_int("element tag");
            std::int64_t v[3];
            for (auto& x : v) x = ln.next_int("triangle node tag");
            if (!ln.empty()) ln.fail("a 3-node triangle line has extra values");
            for (std::int32_t g : *groups) add_triangle(v, g, ln.pos());
            continue;
          }
          if (type != kTet4) {
            c.skip_line();
            continue;
          }
          LineTokens ln = line_tokens(c);
          ln.next_int("element tag");
          std::int64_t v[4];
          for (auto& x : v) x = ln.next_int("tetrahedron node tag");
          if (!ln.empty()) ln.fail("a 4-node tetrahedron line has extra values");
          add_tet(v, region, ln.pos());
        }
      }
      total += nb;
    }
    if (total != n) c.fail("the element blocks hold " + std::to_string(total) + " elements, the header announced " + std::to_string(n));
  }
};

}  // namespace

TetMesh read_msh(const std::string& path, std::string_view data) {
  MshReader r(data, path);
  r.run();
  return std::move(r.mesh);
}

}  // namespace tendril::mesh_io_detail
