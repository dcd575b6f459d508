#include "engine/constraints/constraints.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "engine/error.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/model.hpp"
#include "kernels/constraint_geometry.hpp"

namespace tendril {

namespace {

// Adds g (3) at mapped point p to column `row` of H^T (free DOFs only).
void scatter_gradient(const Model& m, const MappedPoint& p, const double* g, double* ht_col) {
  for (int k = 0; k < 4; ++k) {
    const int32_t n = m.tets[4 * p.tet + k];
    for (int a = 0; a < 3; ++a) {
      const int32_t f = m.free_index[3 * n + a];
      if (f >= 0) ht_col[f] += p.w[k] * g[a];
    }
  }
}

// Positions of a cable's or sensor's points, the fixed pull point first when there is one.
int gather_path(const Model& m, const ActuatorModel* cable, const std::vector<MappedPoint>& pts, const double* u,
                double* out) {
  int k = 0;
  if (cable && cable->def.has_pull_point) {
    std::copy_n(cable->def.pull_point.data(), 3, out);
    k = 1;
  }
  for (const MappedPoint& p : pts) {
    const std::array<double, 3> x = mapped_position(m, p, u);
    std::copy_n(x.data(), 3, out + 3 * k++);
  }
  return k;
}

constexpr int kMaxPathPoints = 256;

}  // namespace

ConstraintSet build_constraints(const Model& m, const SceneDef& s) {
  ConstraintSet c;
  const double tol = s.barycentric_tolerance;
  for (const EffectorDef& d : s.effectors) {
    EffectorModel e;
    e.def = d;
    e.point = map_points(m, {d.point}, tol, d.where)[0];
    c.effectors.push_back(e);
  }
  std::vector<double> zero(3 * std::size_t(m.n_nodes), 0.0);
  for (const ActuatorDef& d : s.actuators) {
    ActuatorModel a;
    a.def = d;
    if (d.type == ActuatorType::Cable) {
      if (d.points.size() + 1 > kMaxPathPoints) throw InputError(d.where + ": too many cable points (256 at most)");
      a.points = map_points(m, d.points, tol, d.where);
      double buf[3 * kMaxPathPoints], grad[3 * kMaxPathPoints];
      const int k = gather_path(m, &a, a.points, zero.data(), buf);
      a.rest_measure = kernels::polyline_length(buf, k, grad);
      if (!(a.rest_measure > 0)) throw InputError(d.where + ": the cable has zero length");
    } else {
      const TriSurface surf = read_stl(d.surface_path);
      const std::string closed = kernels::check_closed_surface(surf.triangles.data(), int(surf.n_triangles()),
                                                                int(surf.n_vertices()));
      if (!closed.empty()) throw InputError(d.where + ": cavity surface " + d.surface_path + ": " + closed);
      std::vector<std::array<double, 3>> verts(surf.n_vertices());
      for (std::size_t i = 0; i < verts.size(); ++i)
        verts[i] = {surf.vertices[3 * i], surf.vertices[3 * i + 1], surf.vertices[3 * i + 2]};
      // the surface is given in the mesh file's frame: place it like the mesh
      a.vertices = map_points(m, m.place(verts), tol, d.where);
      a.triangles = surf.triangles;
      std::vector<double> pos(3 * verts.size()), grad(3 * verts.size());
      for (std::size_t i = 0; i < verts.size(); ++i) {
        const auto x = mapped_position(m, a.vertices[i], zero.data());
        std::copy_n(x.data(), 3, &pos[3 * i]);
      }
      double v = kernels::surface_volume(pos.data(), int(verts.size()), a.triangles.data(), int(surf.n_triangles()),
                                         grad.data());
      const bool flip = d.flip_normal_given ? d.flip_normal : v < 0;
      if (flip) {
        for (std::size_t t = 0; t < surf.n_triangles(); ++t) std::swap(a.triangles[3 * t + 1], a.triangles[3 * t + 2]);
        v = -v;
      }
      if (!(v > 0))
        throw InputError(d.where + ": the cavity encloses no volume with this orientation (flipNormal?)");
      a.rest_measure = v;
    }
    c.actuators.push_back(std::move(a));
  }
  for (const SensorDef& d : s.sensors) {
    SensorModel sm;
    sm.def = d;
    if (d.points.size() > kMaxPathPoints) throw InputError(d.where + ": too many sensor points (256 at most)");
    sm.points = map_points(m, d.points, tol, d.where);
    double buf[3 * kMaxPathPoints], grad[3 * kMaxPathPoints];
    const int k = gather_path(m, nullptr, sm.points, zero.data(), buf);
    sm.rest_length = kernels::polyline_length(buf, k, grad);
    c.sensors.push_back(std::move(sm));
  }
  return c;
}

void evaluate_constraints(const Model& m, const double* u, double* delta, double* measure, double* ht) {
  const ConstraintSet& c = m.constraints;
  const std::size_t nf = std::size_t(m.n_free);
  std::fill(ht, ht + nf * c.n_rows(), 0.0);
  for (std::size_t i = 0; i < c.effectors.size(); ++i) {
    const MappedPoint& p = c.effectors[i].point;
    const std::array<double, 3> x = mapped_position(m, p, u);
    for (int a = 0; a < 3; ++a) {
      const int row = 3 * int(i) + a;
      delta[row] = measure[row] = x[a];
      const double g[3] = {double(a == 0), double(a == 1), double(a == 2)};
      scatter_gradient(m, p, g, ht + nf * row);
    }
  }
  double buf[3 * kMaxPathPoints], grad[3 * kMaxPathPoints];
  for (int i = 0; i < c.n_actuators(); ++i) {
    const ActuatorModel& a = c.actuators[i];
    double* col = ht + nf * c.actuator_row(i);
    const int row = c.actuator_row(i);
    if (a.def.type == ActuatorType::Cable) {
      const int k = gather_path(m, &a, a.points, u, buf);
      const double l = kernels::polyline_length(buf, k, grad);
      measure[row] = l;
      delta[row] = a.rest_measure - l;
      const int first = a.def.has_pull_point ? 1 : 0;  // the pull point is fixed in space
      for (std::size_t j = 0; j < a.points.size(); ++j) {
        const double* g = grad + 3 * (first + j);
        const double minus_g[3] = {-g[0], -g[1], -g[2]};
        scatter_gradient(m, a.points[j], minus_g, col);
      }
    } else {
      const std::size_t nv = a.vertices.size();
      // per-thread scratch for the surface, sized on first use (no allocation when warm)
      thread_local std::vector<double> pos, g;
      if (pos.size() < 3 * nv) pos.resize(3 * nv), g.resize(3 * nv);
      for (std::size_t v = 0; v < nv; ++v) {
        const auto x = mapped_position(m, a.vertices[v], u);
        std::copy_n(x.data(), 3, &pos[3 * v]);
      }
      const double vol = kernels::surface_volume(pos.data(), int(nv), a.triangles.data(), int(a.triangles.size() / 3),
                                                 g.data());
      measure[row] = vol;
      delta[row] = vol - a.rest_measure;
      for (std::size_t v = 0; v < nv; ++v) scatter_gradient(m, a.vertices[v], &g[3 * v], col);
    }
  }
  for (std::size_t i = 0; i < c.sensors.size(); ++i) {
    const SensorModel& s = c.sensors[i];
    const int k = gather_path(m, nullptr, s.points, u, buf);
    const double l = kernels::polyline_length(buf, k, grad);
    const int row = c.sensor_row(int(i));
    measure[row] = delta[row] = l;
    for (std::size_t j = 0; j < s.points.size(); ++j) scatter_gradient(m, s.points[j], grad + 3 * j, ht + nf * row);
  }
}

}  // namespace tendril
