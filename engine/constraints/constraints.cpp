#include "engine/constraints/constraints.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <unordered_map>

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

std::vector<double> segment_smoothing(const double* p, int k) {
  std::vector<double> eps(std::max(k - 1, 0));
  double total = 0;
  for (int j = 0; j + 1 < k; ++j) {
    double r2 = 0;
    for (int a = 0; a < 3; ++a) r2 += std::pow(p[3 * j + 3 + a] - p[3 * j + a], 2);
    eps[j] = std::sqrt(r2);
    total += eps[j];
  }
  const double mean = k > 1 ? total / (k - 1) : 0;
  for (double& e : eps) e = kSegmentSmoothing * (e > 0 ? e : mean);
  return eps;
}

namespace {

// A cavity's surface before mapping: STL vertices (in the mesh file's frame), or mesh nodes.
struct CavitySurface {
  std::vector<std::array<double, 3>> points;  ///< STL: vertex positions (mesh file frame)
  std::vector<int32_t> nodes;                 ///< surfaceRegion: the mesh node of each vertex
  std::vector<int32_t> triangles;             ///< n x 3, local vertex indices
  std::string what;                           ///< "cavity surface FILE" for messages
};

std::string describe_groups(const std::vector<SurfaceGroup>& groups) {
  if (groups.empty()) return "the mesh has no physical surface groups";
  std::string out = "its physical surface groups:";
  for (std::size_t i = 0; i < groups.size(); ++i) {
    out += (i ? ", " : " ") + std::to_string(groups[i].tag);
    if (!groups[i].name.empty()) out += " '" + groups[i].name + "'";
  }
  return out;
}

// The triangles of the physical surface group `d.surface_region` (a tag, or else a name).
CavitySurface region_surface(const ActuatorDef& d, const MeshSurfaceGroups& mesh) {
  const std::string& key = d.surface_region;
  const SurfaceGroup* group = nullptr;
  char* end = nullptr;
  const long tag = std::strtol(key.c_str(), &end, 10);
  const bool numeric = end != key.c_str() && *end == '\0';
  for (const SurfaceGroup& g : mesh.groups)
    if ((numeric && g.tag == tag) || (!group && !g.name.empty() && g.name == key)) group = &g;
  const std::string file = mesh.source.empty() ? std::string("the mesh") : "mesh " + mesh.source;
  if (!group)
    throw InputError(d.surface_region_where + ": " + file + " has no physical surface group " +
                     (numeric ? key : "named '" + key + "'") + " (" + describe_groups(mesh.groups) +
                     "; surfaceRegion needs a Gmsh .msh whose cavity wall is a physical group of triangles)");
  CavitySurface s;
  s.what = "cavity surface (physical group " + std::to_string(group->tag) +
           (group->name.empty() ? std::string() : " '" + group->name + "'") + " of " + file + ")";
  std::unordered_map<int32_t, int32_t> local;  // mesh node -> vertex
  for (std::size_t t = 0; t < mesh.triangle_region.size(); ++t) {
    if (mesh.triangle_region[t] != group->tag) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t n = mesh.triangles[3 * t + k];
      const auto [it, added] = local.emplace(n, int32_t(s.nodes.size()));
      if (added) s.nodes.push_back(n);
      s.triangles.push_back(it->second);
    }
  }
  if (s.triangles.empty())
    throw InputError(d.surface_region_where + ": " + s.what + " has no 3-node triangles");
  return s;
}

CavitySurface stl_surface(const ActuatorDef& d) {
  const TriSurface surf = read_stl(d.surface_path);
  CavitySurface s;
  s.what = "cavity surface " + d.surface_path;
  s.points.resize(surf.n_vertices());
  for (std::size_t i = 0; i < s.points.size(); ++i)
    s.points[i] = {surf.vertices[3 * i], surf.vertices[3 * i + 1], surf.vertices[3 * i + 2]};
  s.triangles = surf.triangles;
  return s;
}

// Maps mesh nodes exactly: a tetrahedron that holds the node, weight 1 on it.
std::vector<MappedPoint> map_nodes(const Model& m, const std::vector<int32_t>& nodes, const std::string& where) {
  std::vector<int32_t> tet_of(m.n_nodes, -1);
  for (int32_t e = m.n_tets - 1; e >= 0; --e)
    for (int k = 0; k < 4; ++k) tet_of[m.tets[4 * e + k]] = e;
  std::vector<MappedPoint> out(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const int32_t n = nodes[i];
    if (n < 0 || n >= m.n_nodes || tet_of[n] < 0)
      throw InputError(where + ": vertex " + std::to_string(i) + " (node " + std::to_string(n) +
                       ") is not a node of any tetrahedron");
    MappedPoint& p = out[i];
    p.tet = tet_of[n];
    for (int k = 0; k < 4; ++k) p.w[k] = m.tets[4 * p.tet + k] == n ? 1.0 : 0.0;
    p.min_weight = 0;
  }
  return out;
}

}  // namespace

ConstraintSet build_constraints(const Model& m, const SceneDef& s, const MeshSurfaceGroups& surfaces) {
  ConstraintSet c;
  const double tol = s.barycentric_tolerance;
  for (const EffectorDef& d : s.effectors) {
    EffectorModel e;
    e.def = d;
    e.point = map_points(m, {d.point}, tol, d.where, s.point_mapping)[0];
    c.effectors.push_back(e);
  }
  std::vector<double> zero(3 * std::size_t(m.n_nodes), 0.0);
  for (const ActuatorDef& d : s.actuators) {
    ActuatorModel a;
    a.def = d;
    if (d.type == ActuatorType::Cable) {
      if (d.points.size() + 1 > kMaxPathPoints) throw InputError(d.where + ": too many cable points (256 at most)");
      a.points = map_points(m, d.points, tol, d.where, s.point_mapping);
      double buf[3 * kMaxPathPoints], grad[3 * kMaxPathPoints];
      const int k = gather_path(m, &a, a.points, zero.data(), buf);
      a.segment_eps = segment_smoothing(buf, k);
      a.rest_measure = kernels::polyline_length(buf, k, grad, a.segment_eps.data());
      if (!(a.rest_measure > 0)) throw InputError(d.where + ": the cable has zero length");
    } else {
      const bool by_region = !d.surface_region.empty();
      const CavitySurface surf = by_region ? region_surface(d, surfaces) : stl_surface(d);
      const std::string& where = by_region ? d.surface_region_where : d.where;
      const int nv = int(by_region ? surf.nodes.size() : surf.points.size()), nt = int(surf.triangles.size() / 3);
      const std::string closed = kernels::check_closed_surface(surf.triangles.data(), nt, nv);
      if (!closed.empty()) throw InputError(where + ": " + surf.what + ": " + closed);
      // an STL is given in the mesh file's frame: placed like the mesh, then mapped; mesh nodes map exactly
      a.vertices = by_region ? map_nodes(m, surf.nodes, where) : map_points(m, m.place(surf.points), tol, d.where, s.point_mapping);
      a.triangles = surf.triangles;
      std::vector<double> pos(3 * std::size_t(nv)), grad(3 * std::size_t(nv));
      for (int i = 0; i < nv; ++i) {
        const auto x = mapped_position(m, a.vertices[i], zero.data());
        std::copy_n(x.data(), 3, &pos[3 * i]);
      }
      double v = kernels::surface_volume(pos.data(), nv, a.triangles.data(), nt, grad.data());
      const bool flip = d.flip_normal_given ? d.flip_normal : v < 0;
      if (flip) {
        for (int t = 0; t < nt; ++t) std::swap(a.triangles[3 * t + 1], a.triangles[3 * t + 2]);
        v = -v;
      }
      if (!(v > 0))
        throw InputError(where + ": the cavity encloses no volume with this orientation (flipNormal?)");
      a.rest_measure = v;
      // the edges with their two opposite vertices (the surface is a closed, oriented manifold)
      std::map<std::pair<int32_t, int32_t>, int32_t> opposite;  // directed edge -> third vertex
      for (int t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k)
          opposite[{a.triangles[3 * t + k], a.triangles[3 * t + (k + 1) % 3]}] = a.triangles[3 * t + (k + 2) % 3];
      for (const auto& [e, c_vertex] : opposite)
        if (e.first < e.second) a.edges.insert(a.edges.end(), {e.first, e.second, c_vertex, opposite.at({e.second, e.first})});
    }
    c.actuators.push_back(std::move(a));
  }
  for (const SensorDef& d : s.sensors) {
    SensorModel sm;
    sm.def = d;
    if (d.points.size() > kMaxPathPoints) throw InputError(d.where + ": too many sensor points (256 at most)");
    sm.points = map_points(m, d.points, tol, d.where, s.point_mapping);
    double buf[3 * kMaxPathPoints], grad[3 * kMaxPathPoints];
    const int k = gather_path(m, nullptr, sm.points, zero.data(), buf);
    sm.segment_eps = segment_smoothing(buf, k);
    sm.rest_length = kernels::polyline_length(buf, k, grad, sm.segment_eps.data());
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
      const double l = kernels::polyline_length(buf, k, grad, a.segment_eps.data());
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
    const double l = kernels::polyline_length(buf, k, grad, s.segment_eps.data());
    const int row = c.sensor_row(int(i));
    measure[row] = delta[row] = l;
    for (std::size_t j = 0; j < s.points.size(); ++j) scatter_gradient(m, s.points[j], grad + 3 * j, ht + nf * row);
  }
}

std::vector<ClosedSegment> closed_segments(const Model& m, const double* u) {
  const ConstraintSet& c = m.constraints;
  std::vector<ClosedSegment> out;
  double buf[3 * kMaxPathPoints], rest[3 * kMaxPathPoints];
  const std::vector<double> zero(3 * std::size_t(m.n_nodes), 0.0);
  auto length = [](const double* p, int j) {
    double r2 = 0;
    for (int a = 0; a < 3; ++a) r2 += std::pow(p[3 * j + 3 + a] - p[3 * j + a], 2);
    return std::sqrt(r2);
  };
  auto scan = [&](bool sensor, int index, const ActuatorModel* cable, const std::vector<MappedPoint>& pts,
                  const std::vector<double>& eps) {
    const int k = gather_path(m, cable, pts, u, buf);
    gather_path(m, cable, pts, zero.data(), rest);
    const int first = cable && cable->def.has_pull_point ? 1 : 0;  // path entry 0 is the pull point
    for (int j = 0; j + 1 < k; ++j) {
      const double r = length(buf, j);
      if (r < eps[j]) out.push_back({sensor, index, j - first, length(rest, j), r});
    }
  };
  for (int i = 0; i < c.n_actuators(); ++i)
    if (c.actuators[i].def.type == ActuatorType::Cable) scan(false, i, &c.actuators[i], c.actuators[i].points, c.actuators[i].segment_eps);
  for (std::size_t i = 0; i < c.sensors.size(); ++i) scan(true, int(i), nullptr, c.sensors[i].points, c.sensors[i].segment_eps);
  return out;
}

void add_cable_curvature(const Model& m, const double* u, const double* lambda, double* values) {
  const ConstraintSet& c = m.constraints;
  TENDRIL_CHECK(m.cable_stiffness && m.cable_segment_begin.size() == c.actuators.size() + 1,
                "the cable curvature needs the pattern built with it");
  double buf[3 * kMaxPathPoints], block[24 * 24];
  const double no_weights[4] = {0, 0, 0, 0};
  for (int i = 0; i < c.n_actuators(); ++i) {
    const ActuatorModel& a = c.actuators[i];
    if (a.def.type != ActuatorType::Cable || !(lambda[i] > 0)) continue;
    const int k = gather_path(m, &a, a.points, u, buf);
    const int first = a.def.has_pull_point ? 1 : 0;
    for (int j = 0; j + 1 < k; ++j) {
      const double* wa = j - first >= 0 ? a.points[j - first].w.data() : no_weights;
      const double* wb = a.points[j + 1 - first].w.data();
      kernels::segment_length_hessian(buf + 3 * j, buf + 3 * j + 3, wa, wb, lambda[i], block, a.segment_eps[j]);
      const int32_t* slots = &m.cable_slots[std::size_t(24 * 24) * (m.cable_segment_begin[i] + j)];
      for (int e = 0; e < 24 * 24; ++e)
        if (slots[e] >= 0) values[slots[e]] += block[e];
    }
  }
}

void add_pressure_curvature(const Model& m, const double* u, const double* lambda, double* values) {
  const ConstraintSet& c = m.constraints;
  TENDRIL_CHECK(m.pressure_stiffness && m.cavity_edge_begin.size() == c.actuators.size() + 1,
                "the pressure stiffness needs the pattern built with it");
  double h[9];
  for (int i = 0; i < c.n_actuators(); ++i) {
    const ActuatorModel& a = c.actuators[i];
    if (a.def.type != ActuatorType::Cavity || lambda[i] == 0) continue;
    for (std::size_t e = 0; e < a.edges.size() / 4; ++e) {
      const int32_t* ed = &a.edges[4 * e];
      const std::array<double, 3> pc = mapped_position(m, a.vertices[ed[2]], u), pd = mapped_position(m, a.vertices[ed[3]], u);
      kernels::volume_edge_hessian(pc.data(), pd.data(), h);
      const MappedPoint &va = a.vertices[ed[0]], &vb = a.vertices[ed[1]];
      const std::size_t base = std::size_t(144) * (m.cavity_edge_begin[i] + e);
      const int32_t* slots = &m.cavity_slots[base];
      const uint8_t* times = &m.cavity_times[base];
      // entry (node k of a, axis r; node l of b, axis s) = -p wa_k wb_l h_rs, and its mirror
      for (int k = 0; k < 4; ++k)
        for (int l = 0; l < 4; ++l) {
          const double w = -lambda[i] * va.w[k] * vb.w[l];
          if (w == 0) continue;
          for (int r = 0; r < 3; ++r)
            for (int s2 = 0; s2 < 3; ++s2) {
              const int q = 36 * k + 9 * l + 3 * r + s2;
              if (slots[q] >= 0) values[slots[q]] += times[q] * w * h[3 * r + s2];
            }
        }
    }
  }
}

}  // namespace tendril
