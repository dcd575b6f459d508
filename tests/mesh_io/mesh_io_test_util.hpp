#pragma once
// Helpers for the mesh_io tests: file bytes, volumes, and a VTK XML writer that is independent
// of engine/mesh_io (its own base64, zlib blocks, byte orders), used to make reference files.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "engine/error.hpp"
#include "engine/mesh_io/mesh.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "support/test_support.hpp"

namespace tendril::test {

inline std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

inline std::string write_bytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path.string();
}

inline double tet_volume(const TetMesh& m, std::size_t e) {
  const double* n = m.nodes.data();
  const std::int32_t* t = &m.tets[4 * e];
  const double *a = n + 3 * t[0], *b = n + 3 * t[1], *c = n + 3 * t[2], *d = n + 3 * t[3];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
          u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
}

/// Sum of |tet volume|.
inline double total_volume(const TetMesh& m) {
  double s = 0;
  for (std::size_t e = 0; e < m.n_tets(); ++e) s += std::abs(tet_volume(m, e));
  return s;
}

/// Signed volume enclosed by a triangle surface (divergence theorem).
inline double enclosed_volume(const TriSurface& s) {
  double v = 0;
  for (std::size_t t = 0; t < s.n_triangles(); ++t) {
    const double* a = &s.vertices[3 * s.triangles[3 * t]];
    const double* b = &s.vertices[3 * s.triangles[3 * t + 1]];
    const double* c = &s.vertices[3 * s.triangles[3 * t + 2]];
    v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
  }
  return v;
}

/// Every undirected edge is shared by exactly two triangles.
inline bool is_closed(const TriSurface& s) {
  std::vector<std::pair<std::int32_t, std::int32_t>> edges;
  for (std::size_t t = 0; t < s.n_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) {
      std::int32_t a = s.triangles[3 * t + k], b = s.triangles[3 * t + (k + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return true;
}

/// The InputError message of f(), or "" when it does not throw InputError.
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// ---- reference VTK XML writer ----

inline std::string b64(const std::string& bytes) {
  static const char* A = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  auto u = [&](std::size_t k) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[k])); };
  for (; i + 2 < bytes.size(); i += 3) {
    unsigned v = (u(i) << 16) | (u(i + 1) << 8) | u(i + 2);
    out += {A[v >> 18], A[(v >> 12) & 63], A[(v >> 6) & 63], A[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    unsigned v = u(i) << 16;
    out += {A[v >> 18], A[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    unsigned v = (u(i) << 16) | (u(i + 1) << 8);
    out += {A[v >> 18], A[(v >> 12) & 63], A[(v >> 6) & 63], '='};
  }
  return out;
}

struct VtuStyle {
  enum Format { Ascii, Binary, AppendedRaw, AppendedBase64 } format = Binary;
  bool zlib = false;
  bool header64 = false;
  bool big_endian = false;
  bool float32 = false;
  bool int64 = false;
  bool one_stream = false;    // uncompressed inline: header and data in one base64 stream
  std::size_t block = 64;     // zlib block size (small, to get several blocks)
};

template <class T>
std::string bytes_of(const std::vector<T>& v, bool big_endian) {
  std::string s(sizeof(T) * v.size(), '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
  if (big_endian) {
    for (std::size_t i = 0; i < v.size(); ++i) std::reverse(s.begin() + sizeof(T) * i, s.begin() + sizeof(T) * (i + 1));
  }
  return s;
}

inline std::string header_bytes(const std::vector<std::uint64_t>& h, const VtuStyle& st) {
  if (st.header64) return bytes_of(h, st.big_endian);
  std::vector<std::uint32_t> h32(h.begin(), h.end());
  return bytes_of(h32, st.big_endian);
}

/// Header and data of one array, as written inline (base64 text) or appended (raw or base64).
inline std::string encode_block(const std::string& data, const VtuStyle& st, bool base64) {
  std::string header, body;
  if (!st.zlib) {
    header = header_bytes({data.size()}, st);
    body = data;
  } else {
    std::vector<std::uint64_t> h;
    std::size_t nb = (data.size() + st.block - 1) / st.block;
    h.push_back(nb);
    h.push_back(st.block);
    h.push_back(data.size() % st.block);
    for (std::size_t b = 0; b < nb; ++b) {
      std::size_t len = std::min(st.block, data.size() - b * st.block);
      uLongf cl = compressBound(len);
      std::string out(cl, '\0');
      compress(reinterpret_cast<Bytef*>(out.data()), &cl, reinterpret_cast<const Bytef*>(data.data() + b * st.block), len);
      out.resize(cl);
      h.push_back(cl);
      body += out;
    }
    header = header_bytes(h, st);
  }
  if (!base64) return header + body;
  if (st.one_stream && !st.zlib) return b64(header + body);
  return b64(header) + b64(body);
}

/// A VTK XML UnstructuredGrid with the given cells (VTK type, point list) and an Int32 "region" array.
inline std::string make_vtu(const std::vector<double>& xyz, const std::vector<std::pair<int, std::vector<std::int64_t>>>& cells,
                            const std::vector<std::int32_t>& region, const VtuStyle& st) {
  std::vector<std::int64_t> conn, offsets;
  std::vector<std::uint8_t> types;
  for (const auto& [type, pts] : cells) {
    conn.insert(conn.end(), pts.begin(), pts.end());
    offsets.push_back(static_cast<std::int64_t>(conn.size()));
    types.push_back(static_cast<std::uint8_t>(type));
  }
  std::string appended;
  std::string xml = "<?xml version=\"1.0\"?>\n<!-- reference file -->\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"";
  xml += st.big_endian ? "BigEndian" : "LittleEndian";
  xml += std::string("\" header_type=\"") + (st.header64 ? "UInt64" : "UInt32") + "\"";
  if (st.zlib) xml += " compressor=\"vtkZLibDataCompressor\"";
  xml += ">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(xyz.size() / 3) + "\" NumberOfCells=\"" +
         std::to_string(cells.size()) + "\">\n";
  auto array = [&](const char* type, const char* name, int ncomp, const std::string& data, const std::string& ascii) {
    xml += std::string("<DataArray type=\"") + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" + std::to_string(ncomp) + "\"";
    switch (st.format) {
      case VtuStyle::Ascii: xml += " format=\"ascii\">\n" + ascii + "\n</DataArray>\n"; break;
      case VtuStyle::Binary: xml += " format=\"binary\">\n  " + encode_block(data, st, true) + "\n</DataArray>\n"; break;
      default:
        xml += " format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
        appended += encode_block(data, st, st.format == VtuStyle::AppendedBase64);
    }
  };
  auto ascii_of = [](const auto& v) {
    std::string s;
    char buf[40];
    for (auto x : v) {
      if constexpr (std::is_floating_point_v<std::decay_t<decltype(x)>>) std::snprintf(buf, sizeof buf, "%.17g ", static_cast<double>(x));
      else std::snprintf(buf, sizeof buf, "%lld ", static_cast<long long>(x));
      s += buf;
    }
    return s;
  };
  xml += "<CellData>\n";
  std::vector<double> other(cells.size(), 0.5);
  array("Float64", "quality", 1, bytes_of(other, st.big_endian), ascii_of(other));
  array("Int32", "region", 1, bytes_of(region, st.big_endian), ascii_of(region));
  xml += "</CellData>\n<Points>\n";
  if (st.float32) {
    std::vector<float> f(xyz.begin(), xyz.end());
    array("Float32", "Points", 3, bytes_of(f, st.big_endian), ascii_of(f));
  } else {
    array("Float64", "Points", 3, bytes_of(xyz, st.big_endian), ascii_of(xyz));
  }
  xml += "</Points>\n<Cells>\n";
  if (st.int64) {
    array("Int64", "connectivity", 1, bytes_of(conn, st.big_endian), ascii_of(conn));
    array("Int64", "offsets", 1, bytes_of(offsets, st.big_endian), ascii_of(offsets));
  } else {
    std::vector<std::int32_t> c32(conn.begin(), conn.end()), o32(offsets.begin(), offsets.end());
    array("Int32", "connectivity", 1, bytes_of(c32, st.big_endian), ascii_of(c32));
    array("Int32", "offsets", 1, bytes_of(o32, st.big_endian), ascii_of(o32));
  }
  array("UInt8", "types", 1, bytes_of(types, st.big_endian), ascii_of(types));
  xml += "</Cells>\n</Piece>\n</UnstructuredGrid>\n";
  if (st.format == VtuStyle::AppendedRaw || st.format == VtuStyle::AppendedBase64) {
    xml += std::string("<AppendedData encoding=\"") + (st.format == VtuStyle::AppendedRaw ? "raw" : "base64") + "\">\n   _" +
           appended + "\n</AppendedData>\n";
  }
  xml += "</VTKFile>\n";
  return xml;
}

}  // namespace tendril::test
