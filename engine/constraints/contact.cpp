#include "engine/constraints/contact.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/constraints/mesh_obstacle.hpp"
#include "engine/constraints/self_contact.hpp"
#include "engine/error.hpp"
#include "engine/mesh_gen/surface_check.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"

namespace tendril::contact {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kDefaultSlots = 256;

// Rows of r: the shape's axes in world coordinates; the third is `axis` (unit).
void frame_from_axis(const std::array<double, 3>& axis, double* r) {
  const Eigen::Vector3d a(axis[0], axis[1], axis[2]);
  // the world axis least aligned with a, made orthogonal to it
  Eigen::Vector3d t = std::abs(a.x()) <= std::abs(a.y()) && std::abs(a.x()) <= std::abs(a.z()) ? Eigen::Vector3d::UnitX()
                      : std::abs(a.y()) <= std::abs(a.z())                                     ? Eigen::Vector3d::UnitY()
                                                                                               : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e1 = (t - t.dot(a) * a).normalized(), e2 = a.cross(e1);
  for (int j = 0; j < 3; ++j) r[j] = e1[j], r[3 + j] = e2[j], r[6 + j] = a[j];
}

Eigen::Matrix3d rotation_xyz(const std::array<double, 3>& deg) {
  return (Eigen::AngleAxisd(deg[2] * kPi / 180, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(deg[1] * kPi / 180, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(deg[0] * kPi / 180, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A mesh obstacle's surface: the STL read, placed, and checked closed, manifold, consistently
// oriented and free of self-intersections (the mesher's check; inward shells are turned out).
// Its errors name the scene's `file` field and the STL's triangles.
std::shared_ptr<const MeshObstacle> load_mesh(const ObstacleDef& d) {
  SurfaceSet set;
  std::vector<SurfaceShell> shells;
  const Eigen::Matrix3d rot = rotation_xyz(d.rotation_deg);
  try {
    TriSurface surface = read_stl(d.file);
    // placed first, so that the check sees the triangles the queries will (a small scale could
    // make them degenerate); Embree's boxes hold coordinates up to about 1.8e18
    for (std::size_t i = 0; i < surface.vertices.size(); i += 3) {
      const Eigen::Vector3d x =
          rot * (d.scale * Eigen::Vector3d(surface.vertices[i], surface.vertices[i + 1], surface.vertices[i + 2]));
      for (int k = 0; k < 3; ++k) {
        surface.vertices[i + std::size_t(k)] = x[k] + d.point[std::size_t(k)];
        if (!(std::abs(surface.vertices[i + std::size_t(k)]) < 1e15))
          throw InputError(d.file + ": vertex " + std::to_string(i / 3) +
                           " lies beyond 1e15 once placed (scale, rotation, translation): not a usable obstacle");
      }
    }
    set = combine_surfaces({surface});
    shells = check_closed_surfaces(set);
  } catch (const InputError& e) {
    throw InputError(d.file_where + ": " + e.what());
  }
  for (const SurfaceShell& sh : shells)
    if (sh.parent >= 0)
      throw InputError(d.file_where + ": " + d.file +
                       ": a closed surface lies inside another; a mesh obstacle must be solid (one or more separate "
                       "closed surfaces, none inside another)");
  return std::make_shared<const MeshObstacle>(set.surface.vertices, set.surface.triangles);
}

kernels::ObstacleGeometry compile(const ObstacleDef& d) {
  kernels::ObstacleGeometry g;
  if (d.type == "mesh") {  // its triangles are placed; c is where the trajectory takes it
    g.shape = kernels::ObstacleShape::Mesh;
    return g;
  }
  for (int k = 0; k < 3; ++k) g.c[k] = d.point[k];
  if (d.type == "plane") {
    g.shape = kernels::ObstacleShape::Plane;
    for (int k = 0; k < 3; ++k) g.n[k] = d.normal[k];
  } else if (d.type == "sphere") {
    g.shape = kernels::ObstacleShape::Sphere;
    g.radius = d.radius;
  } else if (d.type == "box") {
    g.shape = kernels::ObstacleShape::Box;
    const Eigen::Matrix3d rot = rotation_xyz(d.rotation_deg);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) g.r[3 * i + j] = rot(j, i);  // row i: the box's axis i (rot's column)
      g.half[i] = 0.5 * d.size[i];
    }
  } else {
    g.shape = kernels::ObstacleShape::Cylinder;
    frame_from_axis(d.axis, g.r);
    g.radius = d.radius;
    g.half[2] = 0.5 * d.height;
  }
  return g;
}

// The boundary nodes of the mesh (on a face that belongs to one tetrahedron), ascending.
std::vector<int32_t> boundary_nodes(const Model& m) {
  std::vector<char> on(std::size_t(m.n_nodes), 0);
  for (int32_t n : boundary_triangles(m)) on[std::size_t(n)] = 1;
  std::vector<int32_t> out;
  for (int32_t n = 0; n < m.n_nodes; ++n) {
    if (!on[n]) continue;
    const bool free = m.free_index[3 * n] >= 0 || m.free_index[3 * n + 1] >= 0 || m.free_index[3 * n + 2] >= 0;
    if (free) out.push_back(n);
  }
  return out;
}

// An obstacle where it is now: the shape's geometry translated, and a mesh's surface (queried at
// the point less the translation, starting from the triangle nearest the node at its last query,
// `hint` per node, or without one from the last query's, `running`), or the body's own surface
// at the displacements queried (their frames, looked up once per displacement array: a Placed
// lives within one call, in which the arrays it is asked about do not change).
struct Placed {
  kernels::ObstacleGeometry g;
  const MeshObstacle* mesh = nullptr;
  int32_t* hint = nullptr;
  int32_t running = -1;
  const SelfSurface* self = nullptr;
  SelfFrames* frames = nullptr;
  const double* key[3] = {nullptr, nullptr, nullptr};
  const SelfFrame* frame[3] = {nullptr, nullptr, nullptr};
  int next = 0;
};

Placed placed(const ObstacleModel& om, const std::array<double, 3>& offset, int32_t* hint, SelfFrames* frames) {
  Placed p{om.geometry, om.mesh.get(), hint};
  p.self = om.self.get();
  p.frames = frames;
  for (int k = 0; k < 3; ++k) p.g.c[k] += offset[std::size_t(k)];
  return p;
}

Placed moved(const Model& m, const State& st, int o) {
  auto& cache = st.contact.nearest_triangle[std::size_t(o)];
  return placed(m.constraints.contact.obstacles[std::size_t(o)], st.contact.offset[std::size_t(o)],
                cache.empty() ? nullptr : cache.data(), st.contact.self_frames.get());
}

// Self-contact: node n against the surface at displacement u.
SelfHit self_hit(Placed& o, const double* u, int32_t n, double reach = INFINITY) {
  const SelfFrame* f = nullptr;
  for (int i = 0; i < 3 && !f; ++i)
    if (o.key[i] == u) f = o.frame[i];
  if (!f) {
    f = &o.self->frame(*o.frames, u);
    o.key[o.next] = u, o.frame[o.next] = f;
    o.next = (o.next + 1) % 3;
  }
  return o.self->query(*f, n, reach);
}

// (`reach`: distances beyond it may come back as +inf, see MeshObstacle::signed_distance)
double gap_at(const Model& m, Placed& o, const double* u, int32_t n, double* grad, double reach = INFINITY) {
  if (o.self) {
    const SelfHit h = self_hit(o, u, n, reach);
    for (int k = 0; k < 3; ++k) grad[k] = h.grad[k];
    return h.gap;
  }
  const double p[3] = {m.rest[3 * std::size_t(n)] + u[3 * std::size_t(n)], m.rest[3 * std::size_t(n) + 1] + u[3 * std::size_t(n) + 1],
                       m.rest[3 * std::size_t(n) + 2] + u[3 * std::size_t(n) + 2]};
  if (!o.mesh) return kernels::signed_distance(o.g, p, grad);
  const double q[3] = {p[0] - o.g.c[0], p[1] - o.g.c[1], p[2] - o.g.c[2]};
  int32_t* h = o.hint ? &o.hint[n] : &o.running;
  return o.mesh->signed_distance(q, grad, h, reach);
}

// contact.self: the body's surface as the last obstacle. The rest shape must be free of
// self-contact: no node within the clearance of (or inside) a surface it may touch.
ObstacleModel build_self(const Model& m, const SceneDef& s, const ContactModel& c) {
  ObstacleModel o;
  o.name = "self";
  o.type = "self";
  o.geometry.shape = kernels::ObstacleShape::Mesh;  // (the shapes' distance is +inf for it: never asked)
  const double exclusion = std::isnan(s.contact.self_exclusion) ? 2 * c.distance : s.contact.self_exclusion;
  if (!(exclusion > c.distance)) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  ": exclusion (%.4g) must exceed contact.distance (%.4g): a node would take a row with the surface "
                  "next to it",
                  exclusion, c.distance);
    throw InputError(s.contact.self_where + msg);
  }
  o.self = std::make_shared<const SelfSurface>(m, c.candidates, s.contact.self_clearance, exclusion);
  SelfFrames frames;
  Placed g = placed(o, {0, 0, 0}, nullptr, &frames);
  const std::vector<double> zero(m.rest.size(), 0.0);
  for (int32_t n : c.candidates) {
    const SelfHit h = self_hit(g, zero.data(), n);
    if (!(h.gap < -c.tolerance)) continue;
    const auto body = [&](int32_t node) {
      return m.body_names.empty() ? std::string("the body") : "body '" + m.body_names[std::size_t(m.node_body[std::size_t(node)])] + "'";
    };
    char msg[400];
    std::snprintf(msg, sizeof msg,
                  ": the rest shape already touches itself: node %d of %s at (%.6g, %.6g, %.6g) lies %.4g %s the "
                  "surface of %s (triangle of nodes %d, %d, %d; clearance %.3g, contact.tolerance %.3g). Move the "
                  "bodies apart, or raise exclusion (%.4g) if these are neighbours on one surface",
                  int(n), body(n).c_str(), m.rest[3 * std::size_t(n)], m.rest[3 * std::size_t(n) + 1], m.rest[3 * std::size_t(n) + 2],
                  std::abs(h.gap + s.contact.self_clearance), h.gap + s.contact.self_clearance < 0 ? "inside" : "from",
                  body(h.v[0]).c_str(), int(h.v[0]), int(h.v[1]), int(h.v[2]), s.contact.self_clearance, c.tolerance, exclusion);
    throw InputError(s.contact.self_where + msg);
  }
  return o;
}

}  // namespace

ContactModel build(const Model& m, const SceneDef& s) {
  ContactModel c;
  if (!s.any_contact()) return c;
  // (a node's kept pairs are a 32-bit mask over the obstacles, self-contact the last)
  const std::size_t most = s.contact.self ? 31 : 32;
  if (s.obstacles.size() > most)
    throw InputError(s.obstacles[most].where + (s.contact.self ? ": at most 31 obstacles with contact.self" : ": at most 32 obstacles"));
  c.candidates = boundary_nodes(m);
  c.distance = std::isnan(s.contact.distance) ? 0.02 * m.length_scale : s.contact.distance;
  c.tolerance = std::isnan(s.contact.tolerance) ? 1e-6 * m.length_scale : s.contact.tolerance;
  c.friction_facets = s.contact.friction_facets;
  const std::size_t pairs = c.candidates.size() * (s.obstacles.size() + (s.contact.self ? 1 : 0));
  c.slots = s.contact.max_contacts > 0 ? s.contact.max_contacts : int(std::min<std::size_t>(pairs, kDefaultSlots));
  std::vector<double> zero(m.rest.size(), 0.0);
  for (const ObstacleDef& d : s.obstacles) {
    ObstacleModel o;
    o.name = d.name;
    o.type = d.type;
    o.geometry = compile(d);
    if (d.type == "mesh") o.mesh = load_mesh(d);
    o.trajectory = d.trajectory;
    o.friction = d.friction;
    if (d.friction > 0) c.rows_per_slot = 3;
    if (s.contact.self && d.name == "self")
      throw InputError(d.where + ": the name 'self' is contact.self's (the body's own surface); name this obstacle otherwise");
    // the body must start outside the obstacle (where the scene puts it, before any translation)
    Placed g = placed(o, {0, 0, 0}, nullptr, nullptr);
    double worst = INFINITY;
    int32_t where = -1;
    for (int32_t n : c.candidates) {
      double grad[3];
      const double phi = gap_at(m, g, zero.data(), n, grad, worst);
      if (phi < worst) worst = phi, where = n;
    }
    if (where >= 0 && worst < -c.tolerance) {
      char msg[300];
      std::snprintf(msg, sizeof msg,
                    ": the body's rest shape enters the obstacle: node %d at (%.6g, %.6g, %.6g) lies %.4g inside it "
                    "(contact.tolerance %.3g)",
                    int(where), m.rest[3 * std::size_t(where)], m.rest[3 * std::size_t(where) + 1],
                    m.rest[3 * std::size_t(where) + 2], -worst, c.tolerance);
      throw InputError(d.where + msg);
    }
    c.obstacles.push_back(std::move(o));
  }
  if (s.contact.self) c.obstacles.push_back(build_self(m, s, c));
  return c;
}

void size_state(const Model& m, State& st) {
  const ContactModel& c = m.constraints.contact;
  auto& ct = st.contact;
  ct.node.assign(c.slots, -1);
  ct.obstacle.assign(c.slots, -1);
  ct.old_node.assign(c.slots, -1);
  ct.old_obstacle.assign(c.slots, -1);
  const std::size_t rows = std::size_t(c.rows_per_slot) * std::size_t(c.slots);
  ct.lambda.assign(rows, 0.0);
  ct.lambda_base.assign(rows, 0.0);
  ct.prev_node.assign(c.slots, -1);
  ct.prev_obstacle.assign(c.slots, -1);
  ct.prev_lambda.assign(rows, 0.0);
  ct.u_anchor.assign(c.friction() ? m.rest.size() : 0, 0.0);
  ct.friction_unsettled = 0;
  ct.friction_settled = true;
  ct.u_before.assign(c.any() ? m.rest.size() : 0, 0.0);
  ct.predicted.assign(c.any() ? m.rest.size() : 0, 0.0);
  ct.use_predicted = false;
  // the obstacles start where the scene puts them; a trajectory moves them goal by goal
  ct.offset.assign(c.obstacles.size(), {0, 0, 0});
  ct.nearest_triangle.resize(c.obstacles.size());
  // (a cache, kept across resets: its BVHs answer for whatever displacement they hold)
  bool self = false;
  for (const ObstacleModel& o : c.obstacles) self |= bool(o.self);
  if (!self) ct.self_frames.reset();
  else if (!ct.self_frames) ct.self_frames = std::make_shared<SelfFrames>();
  for (std::size_t o = 0; o < c.obstacles.size(); ++o)
    ct.nearest_triangle[o].assign(c.obstacles[o].mesh ? std::size_t(m.n_nodes) : 0, -1);
  ct.offset_solved = ct.offset;
  ct.offset_anchor = ct.offset;
  ct.mark.assign(c.any() ? std::size_t(m.n_nodes) : 0, 0u);
  ct.pending.clear();
  ct.pending.reserve(c.candidates.size() * c.obstacles.size());
  ct.n_assigned = 0;
  ct.changed = false;
  ct.overflow = 0;
}

void set_pose(const Model& m, State& st, int goal) {
  const ContactModel& c = m.constraints.contact;
  for (std::size_t o = 0; o < c.obstacles.size(); ++o) {
    const auto& t = c.obstacles[o].trajectory;
    st.contact.offset[o] = t.empty() ? std::array<double, 3>{0, 0, 0} : t[std::min<std::size_t>(goal, t.size() - 1)];
  }
}

int motion_increments(const Model& m, const State& st) {
  const ContactModel& c = m.constraints.contact;
  double worst = 0;
  for (std::size_t o = 0; o < c.obstacles.size(); ++o) {
    const auto& a = st.contact.offset_solved[o];
    const auto& b = st.contact.offset[o];
    const double motion = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
    if (motion == 0) continue;
    const kernels::ObstacleGeometry& g = c.obstacles[o].geometry;
    double thickness = INFINITY;  // a plane has none
    switch (g.shape) {
      case kernels::ObstacleShape::Plane: break;
      case kernels::ObstacleShape::Mesh: thickness = c.obstacles[o].mesh->thickness(); break;
      case kernels::ObstacleShape::Sphere: thickness = 2 * g.radius; break;
      case kernels::ObstacleShape::Box: thickness = 2 * std::min({g.half[0], g.half[1], g.half[2]}); break;
      case kernels::ObstacleShape::Cylinder: thickness = 2 * std::min(g.radius, g.half[2]); break;
    }
    worst = std::max(worst, motion / std::min(c.distance, 0.25 * thickness));
  }
  return int(std::min(256.0, std::max(1.0, std::ceil(worst))));
}

void anchor(const Model& m, State& st) {
  if (!m.constraints.contact.friction()) return;
  std::copy(st.u.begin(), st.u.end(), st.contact.u_anchor.begin());
  st.contact.offset_anchor = st.contact.offset_solved;
}

void balanced(const Model& m, State& st) {
  st.contact.offset_solved = st.contact.offset;
  anchor(m, st);
}

void assign(const Model& m, State& st, const double* u, const double* u_free) {
  const ContactModel& c = m.constraints.contact;
  auto& ct = st.contact;
  if (!c.any()) return;
  const int rps = c.rows_per_slot;
  const int n_old = ct.n_assigned;
  std::copy(ct.node.begin(), ct.node.end(), ct.old_node.begin());
  std::copy(ct.obstacle.begin(), ct.obstacle.end(), ct.old_obstacle.begin());
  const int no = int(c.obstacles.size());
  Placed geom[32];
  for (int o = 0; o < no; ++o) geom[o] = moved(m, st, o);
  double grad[3];
  const double* pred = ct.use_predicted ? ct.predicted.data() : nullptr;
  auto near = [&](int32_t n, int o) {
    // (only whether a pair is within the distance matters here)
    const double d = std::min(gap_at(m, geom[o], u, n, grad, c.distance), gap_at(m, geom[o], u_free, n, grad, c.distance));
    return pred ? std::min(d, gap_at(m, geom[o], pred, n, grad, c.distance)) : d;
  };
  int kept = 0;
  for (int j = 0; j < n_old; ++j) {
    const int32_t n = ct.node[j];
    const int o = ct.obstacle[j];
    // (a slot whose force is already applied in the step, lambda_base, stays until the QP removes it)
    bool applied = false;  // any of its forces (normal or tangential) already applied in the step
    for (int k = 0; k < rps; ++k) applied |= ct.lambda_base[rps * j + k] != 0;
    if (!(ct.lambda[rps * j] > 0) && !applied && !(near(n, o) < c.distance)) continue;
    ct.node[kept] = n;
    ct.obstacle[kept] = o;
    for (int k = 0; k < rps; ++k) {
      ct.lambda[rps * kept + k] = ct.lambda[rps * j + k];
      ct.lambda_base[rps * kept + k] = ct.lambda_base[rps * j + k];
    }
    ct.mark[n] |= 1u << o;
    ++kept;
  }
  ct.pending.clear();
  for (int32_t n : c.candidates)
    for (int o = 0; o < no; ++o) {
      if (ct.mark[n] & (1u << o)) continue;
      const double d = near(n, o);
      if (d < c.distance) ct.pending.push_back({d, double(n), double(o)});
    }
  std::sort(ct.pending.begin(), ct.pending.end());  // nearest first; ties by node, then obstacle
  std::size_t used = 0;
  for (; used < ct.pending.size() && kept < c.slots; ++used, ++kept) {
    ct.node[kept] = int32_t(ct.pending[used][1]);
    ct.obstacle[kept] = int(ct.pending[used][2]);
    for (int k = 0; k < rps; ++k) ct.lambda[rps * kept + k] = ct.lambda_base[rps * kept + k] = 0;
  }
  ct.overflow = int(ct.pending.size() - used);
  for (int j = kept; j < c.slots; ++j) {
    ct.node[j] = ct.obstacle[j] = -1;
    for (int k = 0; k < rps; ++k) ct.lambda[rps * j + k] = ct.lambda_base[rps * j + k] = 0;
  }
  ct.n_assigned = kept;
  for (int j = 0; j < kept; ++j) ct.mark[ct.node[j]] = 0;
  ct.changed = kept != n_old;
  for (int j = 0; j < kept && !ct.changed; ++j)
    ct.changed = ct.node[j] != ct.old_node[j] || ct.obstacle[j] != ct.old_obstacle[j];
}

void evaluate(const Model& m, const State& st, const double* u, double* delta, double* measure, double* ht) {
  const ContactModel& c = m.constraints.contact;
  if (!c.any()) return;
  const auto& ct = st.contact;
  const std::size_t nf = std::size_t(m.n_free);
  auto put = [&](int row, int32_t n, const double* dir, double value) {
    delta[row] = measure[row] = value;
    double* col = ht + nf * std::size_t(row);
    std::fill(col, col + nf, 0.0);  // the slot's earlier pair may have been another node
    for (int a = 0; a < 3; ++a) {
      const int32_t fi = m.free_index[3 * std::size_t(n) + a];
      if (fi >= 0) col[fi] = dir[a];
    }
  };
  Placed geom[32];
  for (int o = 0; o < int(c.obstacles.size()); ++o) geom[o] = moved(m, st, o);
  for (int j = 0; j < c.slots; ++j) {
    if (j >= ct.n_assigned) {
      for (int k = 0; k < c.rows_per_slot; ++k) {
        const int row = m.constraints.contact_row(j, k);
        delta[row] = measure[row] = 0;
      }
      continue;
    }
    const int32_t n = ct.node[j];
    const int o = ct.obstacle[j];
    double grad[3];
    Placed& g = geom[o];
    double phi;
    if (g.self) {  // the node against a triangle of the surface: +n on the node, -w_i n on the triangle's nodes
      const SelfHit h = self_hit(g, u, n);
      const int row = m.constraints.contact_row(j);
      if (!(h.tri >= 0 && std::isfinite(h.gap))) {
        // nothing it may touch within the horizon (the pair was near at the free motion, or an
        // earlier iterate): an open row, H = 0, that the next assignment frees
        const double zero[3] = {0, 0, 0};
        put(row, n, zero, g.self->horizon());
        for (int k = 1; k < c.rows_per_slot; ++k) put(m.constraints.contact_row(j, k), n, zero, 0);
        continue;
      }
      phi = h.gap;
      for (int k = 0; k < 3; ++k) grad[k] = h.grad[k];
      put(row, n, grad, phi);
      double* col = ht + nf * std::size_t(row);
      for (int v = 0; v < 3; ++v)
        for (int a = 0; a < 3; ++a) {
          const int32_t fi = m.free_index[3 * std::size_t(h.v[v]) + a];
          if (fi >= 0) col[fi] -= h.w[v] * grad[a];
        }
    } else {
      phi = gap_at(m, g, u, n, grad);
      put(m.constraints.contact_row(j), n, grad, phi);
    }
    if (!c.friction()) continue;
    // the slip rows: the node's motion since the anchor relative to the obstacle's, along the two
    // tangents of the normal (zero rows for a frictionless obstacle: its tangential forces stay 0)
    double t[9];
    tangent_frame(grad, t);
    const std::size_t b = 3 * std::size_t(n);
    double slip[3];
    for (int a = 0; a < 3; ++a)
      slip[a] = (u[b + a] - ct.u_anchor[b + a]) - (ct.offset[o][a] - ct.offset_anchor[o][a]);
    for (int k = 1; k <= 2; ++k) {
      const double* tk = t + 3 * (k - 1);
      const int row = m.constraints.contact_row(j, k);
      if (c.obstacles[o].friction > 0) {
        put(row, n, tk, tk[0] * slip[0] + tk[1] * slip[1] + tk[2] * slip[2]);
      } else {
        const double zero[3] = {0, 0, 0};
        put(row, n, zero, 0);
      }
    }
  }
}

void tangent_frame(const double* normal, double* t) {
  double r[9];
  frame_from_axis({normal[0], normal[1], normal[2]}, r);
  std::copy(r, r + 6, t);
}

namespace {

// The smallest gap over the candidate nodes and obstacles, or over the pairs that hold no row.
Gap smallest(const Model& m, const State& st, const double* u, bool unheld_only) {
  const ContactModel& c = m.constraints.contact;
  const auto& ct = st.contact;
  Gap out;
  double grad[3];
  for (int o = 0; o < int(c.obstacles.size()); ++o) {
    Placed g = moved(m, st, o);
    for (int32_t n : c.candidates) {
      const double phi = gap_at(m, g, u, n, grad, out.gap);
      if (!(phi < out.gap)) continue;
      bool held = false;
      for (int j = 0; unheld_only && j < ct.n_assigned && !held; ++j) held = ct.node[j] == n && ct.obstacle[j] == o;
      if (!held) out.gap = phi, out.node = n, out.obstacle = o;
    }
  }
  return out;
}

}  // namespace

Gap smallest_gap(const Model& m, const State& st, const double* u) { return smallest(m, st, u, false); }

Gap smallest_unheld_gap(const Model& m, const State& st, const double* u) { return smallest(m, st, u, true); }

int friction_sides(const Model& m, const State& st, int slot, std::array<std::array<double, 2>, 2>& normal) {
  const ContactModel& c = m.constraints.contact;
  if (!c.friction() || slot >= st.contact.n_assigned) return 0;
  const double mu = c.obstacles[std::size_t(st.contact.obstacle[slot])].friction;
  const std::size_t r = std::size_t(c.rows_per_slot) * std::size_t(slot);
  const double ln = st.contact.lambda[r], l1 = st.contact.lambda[r + 1], l2 = st.contact.lambda[r + 2];
  if (!(mu > 0) || !(ln > 0)) return 0;
  // the polygon's sides in pairs: side k's normal at angle k pi / half and its opposite; the force
  // is on a side where n_k . lambda_t = mu lambda_n
  const int half = c.friction_facets / 2;
  int on = 0;
  for (int k = 0; k < half && on < 2; ++k) {
    const double cs = std::cos(kPi * k / half), sn = std::sin(kPi * k / half);
    const double a = cs * l1 + sn * l2;
    if (std::abs(a) >= (1 - 1e-6) * mu * ln) normal[std::size_t(on++)] = a > 0 ? std::array<double, 2>{cs, sn} : std::array<double, 2>{-cs, -sn};
  }
  return on;
}

bool on_friction_bound(const Model& m, const State& st, int slot) {
  std::array<std::array<double, 2>, 2> normal;
  return friction_sides(m, st, slot, normal) > 0;
}

Summary summarize(const Model& m, const State& st, const double* u) {
  const ContactModel& c = m.constraints.contact;
  Summary s;
  s.force.assign(c.obstacles.size(), {0, 0, 0});
  s.touching.assign(c.obstacles.size(), 0);
  const auto& ct = st.contact;
  const std::size_t no = c.obstacles.size();
  if (!m.body_names.empty()) {
    s.body_force.assign(m.body_names.size() * no, {0, 0, 0});
    s.body_touching.assign(m.body_names.size() * no, 0);
  }
  s.tangential.assign(c.obstacles.size(), {0, 0, 0});
  s.sliding.assign(c.obstacles.size(), 0);
  const int rps = c.rows_per_slot;
  Placed geom[32];
  for (int o = 0; o < int(no); ++o) geom[o] = moved(m, st, o);
  for (int j = 0; j < ct.n_assigned; ++j) {
    const double ln = ct.lambda[rps * std::size_t(j)];
    if (!(ln > 0)) continue;
    double grad[3], f[3];
    const int o = ct.obstacle[j];
    SelfHit hit;  // self-contact: the triangle the node pushes on feels the opposite force
    if (geom[o].self) {
      hit = self_hit(geom[o], u, ct.node[j]);
      if (hit.tri < 0) continue;  // an open row (evaluate gives it H = 0): no force
      for (int k = 0; k < 3; ++k) grad[k] = hit.grad[k];
    } else {
      gap_at(m, geom[o], u, ct.node[j], grad);
    }
    for (int k = 0; k < 3; ++k) f[k] = ln * grad[k];
    if (c.friction()) {
      double t[6];
      tangent_frame(grad, t);
      const double l1 = ct.lambda[rps * std::size_t(j) + 1], l2 = ct.lambda[rps * std::size_t(j) + 2];
      for (int k = 0; k < 3; ++k) {
        const double ft = l1 * t[k] + l2 * t[3 + k];
        f[k] += ft;
        s.tangential[o][k] += ft;
      }
      if (on_friction_bound(m, st, j)) ++s.sliding[o];
    }
    for (int k = 0; k < 3; ++k) s.force[o][k] += f[k];
    ++s.touching[o];
    if (!s.body_force.empty()) {
      const std::size_t i = std::size_t(m.node_body[ct.node[j]]) * no + std::size_t(o);
      for (int k = 0; k < 3; ++k) s.body_force[i][k] += f[k];
      ++s.body_touching[i];
      // self: each body's share is its net contact force, the triangle's side included
      for (int v = 0; geom[o].self && v < 3; ++v) {
        const std::size_t t = std::size_t(m.node_body[hit.v[v]]) * no + std::size_t(o);
        for (int k = 0; k < 3; ++k) s.body_force[t][k] -= hit.w[v] * f[k];
      }
    }
  }
  s.smallest = smallest_gap(m, st, u);
  s.overflow = ct.overflow;
  return s;
}

}  // namespace tendril::contact
