#include "engine/mesh_io/write_vtu.hpp"

#include <cstdio>
#include <fstream>
#include <limits>

#include "engine/error.hpp"
#include "engine/mesh_io/detail.hpp"

namespace tendril {

namespace {

using mesh_io_detail::base64_encode;

// One base64 stream: a UInt64 byte count followed by the little-endian values.
template <class T>
std::string encoded(const std::vector<T>& v) {
  static_assert(std::endian::native == std::endian::little, "write_vtu assumes a little-endian host");
  std::string raw(8 + sizeof(T) * v.size(), '\0');
  std::uint64_t n = sizeof(T) * v.size();
  std::memcpy(raw.data(), &n, 8);
  if (!v.empty()) std::memcpy(raw.data() + 8, v.data(), n);
  return base64_encode(raw.data(), raw.size());
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += ch;
    }
  }
  return out;
}

void write_array(std::ostream& out, const char* type, const std::string& name, int ncomp, const std::string& b64) {
  out << "        <DataArray type=\"" << type << "\" Name=\"" << xml_escape(name) << "\"";
  if (ncomp != 1) out << " NumberOfComponents=\"" << ncomp << "\"";
  out << " format=\"binary\">\n          " << b64 << "\n        </DataArray>\n";
}

void write_fields(std::ostream& out, const std::vector<VtuField>& fields, bool cells) {
  for (const VtuField& f : fields) {
    if (f.on_cells == cells) write_array(out, "Float64", f.name, f.components, encoded(f.values));
  }
}

void finish(std::ofstream& out, const std::string& path) {
  out.flush();
  if (!out) throw InputError(path + ": cannot write file");
}

}  // namespace

void write_vtu(const std::string& path, const std::vector<double>& nodes, const std::vector<int32_t>& tets,
               const std::vector<VtuField>& fields) {
  TENDRIL_CHECK(nodes.size() % 3 == 0 && tets.size() % 4 == 0, "nodes are xyz triples, tets 4 indices");
  const std::size_t nn = nodes.size() / 3, nt = tets.size() / 4;
  for (const VtuField& f : fields) {
    TENDRIL_CHECK(f.components >= 1 && f.values.size() == (f.on_cells ? nt : nn) * static_cast<std::size_t>(f.components),
                  "field '" + f.name + "' has one tuple per " + (f.on_cells ? "cell" : "point"));
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path + ": cannot open file for writing");
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
         "  <UnstructuredGrid>\n"
      << "    <Piece NumberOfPoints=\"" << nn << "\" NumberOfCells=\"" << nt << "\">\n";
  bool has_point = false, has_cell = false;
  for (const VtuField& f : fields) (f.on_cells ? has_cell : has_point) = true;
  if (has_point) {
    out << "      <PointData>\n";
    write_fields(out, fields, false);
    out << "      </PointData>\n";
  }
  if (has_cell) {
    out << "      <CellData>\n";
    write_fields(out, fields, true);
    out << "      </CellData>\n";
  }
  out << "      <Points>\n";
  write_array(out, "Float64", "Points", 3, encoded(nodes));
  out << "      </Points>\n      <Cells>\n";
  write_array(out, "Int32", "connectivity", 1, encoded(tets));
  if (tets.size() <= static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
    std::vector<std::int32_t> offsets(nt);
    for (std::size_t i = 0; i < nt; ++i) offsets[i] = static_cast<std::int32_t>(4 * (i + 1));
    write_array(out, "Int32", "offsets", 1, encoded(offsets));
  } else {
    std::vector<std::int64_t> offsets(nt);
    for (std::size_t i = 0; i < nt; ++i) offsets[i] = static_cast<std::int64_t>(4 * (i + 1));
    write_array(out, "Int64", "offsets", 1, encoded(offsets));
  }
  write_array(out, "UInt8", "types", 1, encoded(std::vector<std::uint8_t>(nt, 10)));
  out << "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  finish(out, path);
}

void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& steps) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path + ": cannot open file for writing");
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  for (const auto& [time, file] : steps) {
    char t[40];
    std::snprintf(t, sizeof t, "%.17g", time);
    out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << xml_escape(file) << "\"/>\n";
  }
  out << "  </Collection>\n</VTKFile>\n";
  finish(out, path);
}

}  // namespace tendril
