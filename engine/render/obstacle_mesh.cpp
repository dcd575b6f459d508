#include "engine/render/obstacle_mesh.hpp"

#include <cmath>

#include "engine/constraints/mesh_obstacle.hpp"

namespace tendril::render {

namespace {

using V3 = std::array<double, 3>;

// world = c + R^T q (R's rows: the shape's axes)
V3 world(const kernels::ObstacleGeometry& o, double qx, double qy, double qz) {
  return {o.c[0] + o.r[0] * qx + o.r[3] * qy + o.r[6] * qz, o.c[1] + o.r[1] * qx + o.r[4] * qy + o.r[7] * qz,
          o.c[2] + o.r[2] * qx + o.r[5] * qy + o.r[8] * qz};
}

struct Builder {
  std::vector<float>& v;
  std::vector<uint32_t>& t;
  uint32_t add(const V3& p) {
    const uint32_t id = static_cast<uint32_t>(v.size() / 3);
    for (double x : p) v.push_back(static_cast<float>(x));
    return id;
  }
  void tri(uint32_t a, uint32_t b, uint32_t c) { t.insert(t.end(), {a, b, c}); }
  void quad(uint32_t a, uint32_t b, uint32_t c, uint32_t d) { tri(a, b, c), tri(a, c, d); }
};

}  // namespace

void obstacle_mesh(const kernels::ObstacleGeometry& o, const std::array<double, 3>& near, double extent,
                   std::vector<float>& vertices, std::vector<uint32_t>& triangles) {
  Builder b{vertices, triangles};
  constexpr double kPi = 3.14159265358979323846;
  switch (o.shape) {
    case kernels::ObstacleShape::Plane: {
      const V3 n{o.n[0], o.n[1], o.n[2]};
      const double off = (near[0] - o.c[0]) * n[0] + (near[1] - o.c[1]) * n[1] + (near[2] - o.c[2]) * n[2];
      const V3 c{near[0] - off * n[0], near[1] - off * n[1], near[2] - off * n[2]};
      // two unit vectors in the plane
      V3 a = std::abs(n[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
      const double an = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
      for (int k = 0; k < 3; ++k) a[k] -= an * n[k];
      const double al = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      for (double& x : a) x /= al;
      const V3 e{n[1] * a[2] - n[2] * a[1], n[2] * a[0] - n[0] * a[2], n[0] * a[1] - n[1] * a[0]};
      uint32_t id[4];
      const int sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
      for (int i = 0; i < 4; ++i)
        id[i] = b.add({c[0] + extent * (sx[i] * a[0] + sy[i] * e[0]), c[1] + extent * (sx[i] * a[1] + sy[i] * e[1]),
                       c[2] + extent * (sx[i] * a[2] + sy[i] * e[2])});
      b.quad(id[0], id[1], id[2], id[3]);  // a x e = n: counter-clockwise seen from outside
      break;
    }
    case kernels::ObstacleShape::Box: {
      uint32_t id[8];
      for (int i = 0; i < 8; ++i)
        id[i] = b.add(world(o, (i & 1 ? 1 : -1) * o.half[0], (i & 2 ? 1 : -1) * o.half[1], (i & 4 ? 1 : -1) * o.half[2]));
      b.quad(id[0], id[2], id[3], id[1]);  // -z
      b.quad(id[4], id[5], id[7], id[6]);  // +z
      b.quad(id[0], id[1], id[5], id[4]);  // -y
      b.quad(id[2], id[6], id[7], id[3]);  // +y
      b.quad(id[0], id[4], id[6], id[2]);  // -x
      b.quad(id[1], id[3], id[7], id[5]);  // +x
      break;
    }
    case kernels::ObstacleShape::Sphere: {
      const int nu = 32, nv = 16;  // rings j = 1 .. nv - 1 between the two poles
      const uint32_t north = b.add({o.c[0], o.c[1], o.c[2] + o.radius});
      const uint32_t first = static_cast<uint32_t>(vertices.size() / 3);
      for (int j = 1; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
          const double th = kPi * j / nv, ph = 2 * kPi * i / nu;
          b.add({o.c[0] + o.radius * std::sin(th) * std::cos(ph), o.c[1] + o.radius * std::sin(th) * std::sin(ph),
                 o.c[2] + o.radius * std::cos(th)});
        }
      const uint32_t south = b.add({o.c[0], o.c[1], o.c[2] - o.radius});
      auto at = [&](int j, int i) { return first + uint32_t((j - 1) * nu + (i % nu)); };
      for (int i = 0; i < nu; ++i) {
        b.tri(north, at(1, i), at(1, i + 1));
        b.tri(south, at(nv - 1, i + 1), at(nv - 1, i));
        for (int j = 1; j + 1 < nv; ++j) b.quad(at(j, i), at(j + 1, i), at(j + 1, i + 1), at(j, i + 1));
      }
      break;
    }
    case kernels::ObstacleShape::Cylinder: {
      const int nu = 40;
      const double h = o.half[2];
      const uint32_t first = static_cast<uint32_t>(vertices.size() / 3);
      for (int i = 0; i < nu; ++i) {
        const double ph = 2 * kPi * i / nu;
        b.add(world(o, o.radius * std::cos(ph), o.radius * std::sin(ph), -h));
        b.add(world(o, o.radius * std::cos(ph), o.radius * std::sin(ph), h));
      }
      const uint32_t bottom = b.add(world(o, 0, 0, -h)), top = b.add(world(o, 0, 0, h));
      for (int i = 0; i < nu; ++i) {
        const uint32_t a = first + 2 * i, c = first + 2 * ((i + 1) % nu);
        b.quad(a, c, c + 1, a + 1);
        b.tri(bottom, c, a);
        b.tri(top, a + 1, c + 1);
      }
      break;
    }
    case kernels::ObstacleShape::Mesh: break;  // its own triangles: the overload below
  }
}

void obstacle_mesh(const MeshObstacle& mesh, const std::array<double, 3>& translation, std::vector<float>& vertices,
                   std::vector<uint32_t>& triangles) {
  const uint32_t first = static_cast<uint32_t>(vertices.size() / 3);
  const auto& v = mesh.vertices();
  for (std::size_t i = 0; i < v.size(); ++i) vertices.push_back(static_cast<float>(v[i] + translation[i % 3]));
  for (int32_t t : mesh.triangles()) triangles.push_back(first + static_cast<uint32_t>(t));
}

}  // namespace tendril::render
