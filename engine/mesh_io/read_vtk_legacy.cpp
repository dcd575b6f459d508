// Legacy VTK UNSTRUCTURED_GRID, ASCII or BINARY (big-endian), file versions 2.0 to 5.1.
// Keeps cell type 10 (VTK_TETRA); region tags come from a one-component cell array.
#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/mesh_io/detail.hpp"

namespace tendril::mesh_io_detail {

namespace {

constexpr std::int64_t kMaxCount = std::numeric_limits<std::int32_t>::max();
constexpr std::int64_t kVtkTetra = 10;

// Bytes per value of a legacy VTK data type name; 0 when unknown.
int type_size(std::string_view t) {
  if (iequals(t, "unsigned_char") || iequals(t, "char")) return 1;
  if (iequals(t, "short") || iequals(t, "unsigned_short")) return 2;
  if (iequals(t, "int") || iequals(t, "unsigned_int") || iequals(t, "float") || iequals(t, "vtktypeint32") ||
      iequals(t, "vtktypeuint32"))
    return 4;
  if (iequals(t, "long") || iequals(t, "unsigned_long") || iequals(t, "double") || iequals(t, "vtktypeint64") ||
      iequals(t, "vtktypeuint64") || iequals(t, "vtkidtype"))
    return 8;
  return 0;
}

bool is_float_type(std::string_view t) { return iequals(t, "float") || iequals(t, "double"); }

bool is_unsigned_type(std::string_view t) {
  return t.size() > 8 && (iequals(t.substr(0, 9), "unsigned_") || iequals(t, "vtktypeuint32") || iequals(t, "vtktypeuint64"));
}

struct CellArray {
  std::string name;
  std::vector<double> values;
  bool named = false;
};

struct VtkLegacyReader {
  Cursor c;
  bool binary = false;
  int version_major = 2;
  bool have_points = false, have_cells = false, have_types = false;
  std::size_t npoints = 0, ncells = 0;
  std::vector<double> points;
  std::vector<std::int64_t> cells;    // legacy layout: n, ids..., n, ids...
  std::vector<std::int64_t> offsets;  // 5.x layout
  std::vector<std::int64_t> conn;
  std::vector<std::int64_t> types;
  std::size_t cells_pos = 0, types_pos = 0, cell_data_pos = 0;
  enum class Section { None, Cell, Point } section = Section::None;
  std::size_t section_n = 0;
  std::vector<CellArray> cell_arrays;

  VtkLegacyReader(std::string_view data, const std::string& path) : c(data, path) {}

  // Reads count values of a legacy VTK type as T (ASCII tokens or big-endian binary).
  template <class T>
  std::vector<T> values(std::string_view type, std::size_t count, const char* section, std::size_t sec_pos,
                        std::vector<std::size_t>* positions = nullptr) {
    int size = type_size(type);
    if (size == 0) c.fail_at(sec_pos, "unsupported data type '" + std::string(type.substr(0, 40)) + "'");
    bool is_float = is_float_type(type);
    if (std::is_integral_v<T> && is_float) c.fail_at(sec_pos, std::string(section) + " must have an integer type, not " + std::string(type));
    std::vector<T> out;
    if (binary) {
      std::size_t start = c.pos();
      const char* p = c.take_bytes(count * static_cast<std::size_t>(size), section, sec_pos);
      out.resize(count);
      bool uns = is_unsigned_type(type);
      for (std::size_t i = 0; i < count; ++i) {
        const char* q = p + i * size;
        double d = 0;
        std::int64_t v = 0;
        switch (size) {
          case 1: v = uns ? static_cast<std::int64_t>(static_cast<unsigned char>(*q)) : static_cast<signed char>(*q); break;
          case 2: v = uns ? static_cast<std::int64_t>(load<std::uint16_t>(q, true)) : load<std::int16_t>(q, true); break;
          case 4:
            if (is_float) d = load<float>(q, true);
            else v = uns ? static_cast<std::int64_t>(load<std::uint32_t>(q, true)) : load<std::int32_t>(q, true);
            break;
          default:
            if (is_float) d = load<double>(q, true);
            else v = load<std::int64_t>(q, true);
        }
        if (is_float && !std::isfinite(d)) c.fail_binary(sec_pos, section, start + i * size, "non-finite value");
        if constexpr (std::is_integral_v<T>) out[i] = v;
        else out[i] = is_float ? d : static_cast<double>(v);
      }
      return out;
    }
    std::size_t cap = std::min(count, (c.data().size() - c.pos()) / 2 + 1);
    out.reserve(cap);
    if (positions) positions->reserve(cap);
    for (std::size_t i = 0; i < count; ++i) {
      std::string_view t = c.token();
      if (t.empty()) {
        c.fail_at(c.pos(), std::string("unexpected end of file in ") + section + " (" + std::to_string(i) + " of " +
                               std::to_string(count) + " values read)");
      }
      if (positions) positions->push_back(c.token_pos());
      if constexpr (std::is_integral_v<T>) {
        std::int64_t v;
        if (!parse_int(t, v)) c.fail("bad integer '" + std::string(t.substr(0, 40)) + "' in " + section);
        out.push_back(v);
      } else {
        double v;
        if (!parse_double(t, v)) c.fail("bad number '" + std::string(t.substr(0, 40)) + "' in " + section);
        out.push_back(v);
      }
    }
    return out;
  }

  std::size_t count_arg(LineTokens& ln, const char* what) {
    std::int64_t v = ln.next_int(what);
    if (v < 0 || v > kMaxCount) ln.fail(std::string(what) + " " + std::to_string(v) + " out of range");
    return static_cast<std::size_t>(v);
  }

  void header() {
    std::string_view l1 = c.line();
    std::size_t vpos = l1.find("ersion");
    if (vpos != std::string_view::npos) {
      std::string_view v = l1.substr(vpos + 6);
      while (!v.empty() && v[0] == ' ') v.remove_prefix(1);
      if (!v.empty() && v[0] >= '1' && v[0] <= '9') version_major = v[0] - '0';
    }
    if (c.at_end()) c.fail_at(c.pos(), "unexpected end of file after the VTK header line");
    c.line();  // title
    c.skip_space();
    std::string_view mode = c.token();
    if (iequals(mode, "BINARY")) binary = true;
    else if (!iequals(mode, "ASCII")) c.fail("expected ASCII or BINARY, found '" + std::string(mode.substr(0, 40)) + "'");
    c.skip_line();
  }

  void run() {
    header();
    bool have_dataset = false;
    while (true) {
      c.skip_space();
      if (c.at_end()) break;
      std::size_t lp = c.pos();
      LineTokens ln = line_tokens(c);
      std::string_view kw = ln.next();
      if (iequals(kw, "DATASET")) {
        std::string_view t = ln.next();
        if (!iequals(t, "UNSTRUCTURED_GRID")) ln.fail("DATASET " + std::string(t.substr(0, 40)) + " is not UNSTRUCTURED_GRID");
        have_dataset = true;
      } else if (!have_dataset) {
        ln.fail("expected DATASET UNSTRUCTURED_GRID, found '" + std::string(kw.substr(0, 40)) + "'");
      } else if (iequals(kw, "POINTS")) {
        if (have_points) ln.fail("second POINTS section");
        npoints = count_arg(ln, "number of points");
        std::string_view type = ln.next();
        if (!is_float_type(type) && type_size(type) == 0) ln.fail("bad POINTS data type '" + std::string(type.substr(0, 40)) + "'");
        points = values<double>(type, 3 * npoints, "POINTS", lp);
        have_points = true;
      } else if (iequals(kw, "CELLS")) {
        if (have_cells) ln.fail("second CELLS section");
        cells_pos = lp;
        std::size_t a = count_arg(ln, "number of cells");
        std::size_t b = count_arg(ln, "size of the cell list");
        if (version_major >= 5) {
          if (a == 0) ln.fail("CELLS must announce at least one offset");
          ncells = a - 1;
          offsets = offsets_or_conn("OFFSETS", a);
          conn = offsets_or_conn("CONNECTIVITY", b);
        } else {
          ncells = a;
          cells = values<std::int64_t>("int", b, "CELLS", lp);
        }
        have_cells = true;
      } else if (iequals(kw, "CELL_TYPES")) {
        if (have_types) ln.fail("second CELL_TYPES section");
        types_pos = lp;
        std::size_t n = count_arg(ln, "number of cell types");
        if (have_cells && n != ncells) ln.fail("CELL_TYPES announces " + std::to_string(n) + " cells, CELLS announced " + std::to_string(ncells));
        std::size_t data_start = c.pos();
        std::vector<std::size_t> pos;
        types = values<std::int64_t>("int", n, "CELL_TYPES", lp, binary ? nullptr : &pos);
        for (std::size_t i = 0; i < n; ++i) {
          if (known_vtk_cell_type(types[i])) continue;
          std::string msg = "unknown VTK cell type " + std::to_string(types[i]) + " for cell " + std::to_string(i);
          if (binary) c.fail_binary(lp, "CELL_TYPES", data_start + 4 * i, msg);
          c.fail_at(pos[i], msg);
        }
        have_types = true;
      } else if (iequals(kw, "CELL_DATA") || iequals(kw, "POINT_DATA")) {
        bool cell = iequals(kw, "CELL_DATA");
        section = cell ? Section::Cell : Section::Point;
        section_n = count_arg(ln, "number of tuples");
        std::size_t expect = cell ? ncells : npoints;
        if ((cell ? have_cells || have_types : have_points) && section_n != expect) {
          ln.fail(std::string(kw) + " announces " + std::to_string(section_n) + " values, the mesh has " +
                  std::to_string(expect) + (cell ? " cells" : " points"));
        }
        if (cell) cell_data_pos = lp;
      } else if (iequals(kw, "FIELD")) {
        ln.next();
        std::size_t narrays = count_arg(ln, "number of arrays");
        for (std::size_t k = 0; k < narrays; ++k) field_array();
      } else if (iequals(kw, "METADATA")) {
        skip_metadata();
      } else if (iequals(kw, "SCALARS") || iequals(kw, "VECTORS") || iequals(kw, "NORMALS") ||
                 iequals(kw, "TENSORS") || iequals(kw, "TENSORS6") || iequals(kw, "TEXTURE_COORDINATES") ||
                 iequals(kw, "COLOR_SCALARS") || iequals(kw, "LOOKUP_TABLE") || iequals(kw, "GLOBAL_IDS") ||
                 iequals(kw, "PEDIGREE_IDS")) {
        if (section == Section::None) ln.fail(std::string(kw) + " outside CELL_DATA or POINT_DATA");
        attribute(kw, ln, lp);
      } else {
        ln.fail("unknown keyword '" + std::string(kw.substr(0, 40)) + "'");
      }
    }
  }

  std::vector<std::int64_t> offsets_or_conn(const char* word, std::size_t n) {
    c.skip_space();
    std::size_t lp = c.pos();
    LineTokens ln = line_tokens(c);
    std::string_view kw = ln.next();
    if (!iequals(kw, word)) ln.fail(std::string("expected ") + word + ", found '" + std::string(kw.substr(0, 40)) + "'");
    std::string_view type = ln.next();
    return values<std::int64_t>(type, n, word, lp);
  }

  void skip_metadata() {
    while (!c.at_end()) {
      std::string_view l = c.line();
      if (l.find_first_not_of(" \t\r") == std::string_view::npos) break;
    }
  }

  void keep_cell_array(std::string_view name, std::vector<double> v) {
    if (section != Section::Cell) return;
    cell_arrays.push_back({std::string(name), std::move(v), region_array_name(name)});
  }

  void attribute(std::string_view kw, LineTokens& ln, std::size_t lp) {
    std::string_view name = ln.next();
    std::string sec(kw);
    if (iequals(kw, "LOOKUP_TABLE")) {
      std::size_t n = count_arg(ln, "lookup table size");
      values<double>(binary ? "unsigned_char" : "float", 4 * n, "LOOKUP_TABLE", lp);
      return;
    }
    if (iequals(kw, "COLOR_SCALARS")) {
      std::size_t m = count_arg(ln, "number of color components");
      values<double>(binary ? "unsigned_char" : "float", m * section_n, "COLOR_SCALARS", lp);
      return;
    }
    std::size_t ncomp = 1;
    if (iequals(kw, "TEXTURE_COORDINATES")) ncomp = count_arg(ln, "texture dimension");
    std::string_view type = ln.next();
    if (type.empty()) type = "float";
    if (iequals(kw, "SCALARS") && !ln.empty()) ncomp = count_arg(ln, "number of components");
    if (iequals(kw, "VECTORS") || iequals(kw, "NORMALS")) ncomp = 3;
    if (iequals(kw, "TENSORS")) ncomp = 9;
    if (iequals(kw, "TENSORS6")) ncomp = 6;
    if (ncomp == 0 || ncomp > 64) ln.fail("bad number of components " + std::to_string(ncomp));
    if (iequals(kw, "SCALARS")) {
      std::size_t back = c.pos();
      c.skip_space();
      LineTokens next = line_tokens(c);
      if (!iequals(next.next(), "LOOKUP_TABLE")) c.seek(back);
    }
    std::vector<double> v = values<double>(type, ncomp * section_n, sec.c_str(), lp);
    if (iequals(kw, "SCALARS") && ncomp == 1) keep_cell_array(name, std::move(v));
  }

  void field_array() {
    c.skip_space();
    if (c.at_end()) c.fail_at(c.pos(), "unexpected end of file in FIELD");
    std::size_t lp = c.pos();
    LineTokens ln = line_tokens(c);
    std::string_view name = ln.next();
    if (name == "NULL_ARRAY") return;
    std::size_t ncomp = count_arg(ln, "number of components");
    std::size_t ntuples = count_arg(ln, "number of tuples");
    std::string_view type = ln.next();
    if (ncomp > 1024 || (ncomp > 0 && ntuples > static_cast<std::size_t>(kMaxCount) / ncomp)) ln.fail("FIELD array too large");
    std::vector<double> v = values<double>(type, ncomp * ntuples, "FIELD", lp);
    if (ncomp == 1 && ntuples == section_n) keep_cell_array(name, std::move(v));
    // VTK >= 8 may follow an array with its METADATA block.
    std::size_t back = c.pos();
    c.skip_space();
    LineTokens next = line_tokens(c);
    if (iequals(next.next(), "METADATA")) skip_metadata();
    else c.seek(back);
  }

  TetMesh build() {
    if (!have_points) c.fail_at(c.data().size(), "no POINTS section");
    if (!have_cells) c.fail_at(c.data().size(), "no CELLS section");
    if (!have_types) c.fail_at(c.data().size(), "no CELL_TYPES section");
    TetMesh mesh;
    mesh.nodes = std::move(points);
    std::vector<std::size_t> kept;
    auto add = [&](std::size_t i, const std::int64_t* ids, std::int64_t npts) {
      if (types[i] != kVtkTetra) return;
      if (npts != 4) c.fail_at(cells_pos, "cell " + std::to_string(i) + " is a tetrahedron (type 10) with " + std::to_string(npts) + " points");
      for (int k = 0; k < 4; ++k) {
        if (ids[k] < 0 || static_cast<std::size_t>(ids[k]) >= npoints) {
          c.fail_at(cells_pos, "cell " + std::to_string(i) + " references point " + std::to_string(ids[k]) +
                                   " (the file has " + std::to_string(npoints) + " points)");
        }
        mesh.tets.push_back(static_cast<std::int32_t>(ids[k]));
      }
      kept.push_back(i);
    };
    if (version_major >= 5) {
      if (offsets.front() != 0 || offsets.back() != static_cast<std::int64_t>(conn.size())) {
        c.fail_at(cells_pos, "OFFSETS must start at 0 and end at the CONNECTIVITY size " + std::to_string(conn.size()));
      }
      for (std::size_t i = 0; i < ncells; ++i) {
        std::int64_t b = offsets[i], e = offsets[i + 1];
        if (e < b) c.fail_at(cells_pos, "OFFSETS decrease at cell " + std::to_string(i));
        add(i, conn.data() + b, e - b);
      }
    } else {
      std::size_t k = 0;
      for (std::size_t i = 0; i < ncells; ++i) {
        if (k >= cells.size()) c.fail_at(cells_pos, "the cell list ends at cell " + std::to_string(i) + " of " + std::to_string(ncells));
        std::int64_t npts = cells[k];
        if (npts < 0 || static_cast<std::size_t>(npts) > cells.size() - k - 1) {
          c.fail_at(cells_pos, "cell " + std::to_string(i) + " claims " + std::to_string(npts) + " points, more than the cell list holds");
        }
        add(i, cells.data() + k + 1, npts);
        k += 1 + static_cast<std::size_t>(npts);
      }
      if (k != cells.size()) {
        c.fail_at(cells_pos, "CELLS announced a list of " + std::to_string(cells.size()) + " values, the cells use " + std::to_string(k));
      }
    }
    const CellArray* tags = nullptr;
    for (const auto& a : cell_arrays) {
      if (a.named) { tags = &a; break; }
    }
    if (!tags && !cell_arrays.empty()) tags = &cell_arrays.front();
    mesh.region.resize(kept.size(), 0);
    if (tags) {
      for (std::size_t t = 0; t < kept.size(); ++t) {
        double v = tags->values[kept[t]];
        if (std::abs(v) > 2e9) c.fail_at(cell_data_pos, "region tag " + std::to_string(v) + " out of range");
        mesh.region[t] = static_cast<std::int32_t>(std::lround(v));
      }
    }
    return mesh;
  }
};

}  // namespace

TetMesh read_vtk_legacy(const std::string& path, std::string_view data) {
  VtkLegacyReader r(data, path);
  r.run();
  return r.build();
}

}  // namespace tendril::mesh_io_detail
