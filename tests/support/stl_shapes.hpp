#pragma once
// Closed triangle surfaces for the mesh-obstacle tests, written as ASCII STL with every digit of
// the double coordinates (the reader merges bit-identical vertices, so the surfaces stay closed).
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "engine/mesh_io/mesh.hpp"

namespace tendril::test {

/// Writes s as an ASCII STL; returns the path.
inline std::string write_stl_ascii(const std::filesystem::path& path, const TriSurface& s) {
  std::ofstream f(path);
  f << "solid test\n";
  char line[200];
  for (std::size_t t = 0; t < s.n_triangles(); ++t) {
    f << " facet normal 0 0 0\n  outer loop\n";
    for (int c = 0; c < 3; ++c) {
      const double* v = &s.vertices[3 * std::size_t(s.triangles[3 * t + std::size_t(c)])];
      std::snprintf(line, sizeof line, "   vertex %.17g %.17g %.17g\n", v[0], v[1], v[2]);
      f << line;
    }
    f << "  endloop\n endfacet\n";
  }
  f << "endsolid test\n";
  return path.string();
}

/// Writes s as a binary STL (float coordinates); returns the path.
inline std::string write_stl_binary(const std::filesystem::path& path, const TriSurface& s) {
  std::ofstream f(path, std::ios::binary);
  char header[80] = "tendril test binary";
  f.write(header, 80);
  const auto n = static_cast<uint32_t>(s.n_triangles());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (std::size_t t = 0; t < s.n_triangles(); ++t) {
    float data[12] = {0, 0, 0};
    for (int c = 0; c < 3; ++c)
      for (int d = 0; d < 3; ++d)
        data[3 + 3 * c + d] = static_cast<float>(s.vertices[3 * std::size_t(s.triangles[3 * t + std::size_t(c)]) + std::size_t(d)]);
    f.write(reinterpret_cast<const char*>(data), 48);
    const uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  return path.string();
}

/// The triangles of a and b in one surface (b's vertices after a's).
inline TriSurface merged(TriSurface a, const TriSurface& b) {
  const auto base = int32_t(a.n_vertices());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (int32_t t : b.triangles) a.triangles.push_back(base + t);
  return a;
}

/// The box of edge lengths `size` centred at the origin, each face a grid of n x n squares cut
/// into two triangles each, oriented outwards (shared edges computed by the same formula on both
/// faces, so their vertices are bit-identical).
inline TriSurface grid_box(const std::array<double, 3>& size, int n) {
  TriSurface s;
  auto add = [&](const std::array<double, 3>& p) {
    s.vertices.insert(s.vertices.end(), p.begin(), p.end());
    return int32_t(s.vertices.size() / 3 - 1);
  };
  for (int ax = 0; ax < 3; ++ax)
    for (int sg = -1; sg <= 1; sg += 2) {
      const int u = (ax + 1) % 3, v = (ax + 2) % 3;
      auto at = [&](int a, int b) {
        std::array<double, 3> p{};
        p[std::size_t(ax)] = 0.5 * sg * size[std::size_t(ax)];
        // (the ends exactly +-size/2, as the neighbouring faces have them)
        auto coord = [&](int axis, int k) {
          const double e = size[std::size_t(axis)];
          return k == 0 ? -0.5 * e : k == n ? 0.5 * e : -0.5 * e + e * k / n;
        };
        p[std::size_t(u)] = coord(u, a);
        p[std::size_t(v)] = coord(v, b);
        return add(p);
      };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
          if (sg > 0)
            s.triangles.insert(s.triangles.end(), {a, b, c, a, c, d});
          else
            s.triangles.insert(s.triangles.end(), {a, c, b, a, d, c});
        }
    }
  return s;
}

/// The L-shaped prism, the union of the boxes [0, 2a] x [0, a] x [0, h] and [0, a] x [0, 2a] x
/// [0, h]: a concave edge along z at (a, a). Outward-oriented.
inline TriSurface l_prism(double a, double h) {
  TriSurface s;
  const double xy[6][2] = {{0, 0}, {2 * a, 0}, {2 * a, a}, {a, a}, {a, 2 * a}, {0, 2 * a}};  // counter-clockwise
  for (int z = 0; z < 2; ++z)
    for (const auto& p : xy) s.vertices.insert(s.vertices.end(), {p[0], p[1], z * h});
  // the caps: a fan from (0, 0), which sees every vertex
  for (int k = 1; k < 5; ++k) {
    s.triangles.insert(s.triangles.end(), {0, k + 1, k});           // bottom, facing -z
    s.triangles.insert(s.triangles.end(), {6, 6 + k, 6 + k + 1});   // top, facing +z
  }
  for (int k = 0; k < 6; ++k) {
    const int32_t i = k, j = (k + 1) % 6;
    s.triangles.insert(s.triangles.end(), {i, j, 6 + j, i, 6 + j, 6 + i});
  }
  return s;
}

}  // namespace tendril::test
