#pragma once
// Embree's boxes and radii are floats; the contact queries' triangles are double. A float box
// rounded outwards from a double triangle holds it, and a radius rounded up culls nothing the
// double search needs (mesh_obstacle.cpp, self_contact.cpp).
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace tendril::embree_box {

/// A float at or above x, +inf beyond float's range (a cast of a double out of range is
/// undefined); NaN stays NaN.
inline float up(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (!(x < kMax)) return x != x ? static_cast<float>(x) : std::numeric_limits<float>::infinity();
  if (x < -kMax) return -std::numeric_limits<float>::max();
  return std::nextafter(static_cast<float>(x), std::numeric_limits<float>::infinity());
}

/// A float at or below x.
inline float down(double x) { return -up(-x); }

/// The float box, rounded outwards, of triangle t (three indices into x, n x 3 doubles).
inline void triangle(const double* x, const int32_t* t, RTCBounds* o) {
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    double a = x[3 * std::size_t(t[0]) + std::size_t(k)], b = a;
    for (int v = 1; v < 3; ++v) {
      const double y = x[3 * std::size_t(t[v]) + std::size_t(k)];
      a = std::min(a, y), b = std::max(b, y);
    }
    lo[k] = down(a);
    hi[k] = up(b);
  }
  o->lower_x = lo[0], o->lower_y = lo[1], o->lower_z = lo[2];
  o->upper_x = hi[0], o->upper_y = hi[1], o->upper_z = hi[2];
}

}  // namespace tendril::embree_box
