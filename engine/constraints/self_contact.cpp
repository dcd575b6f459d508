#include "engine/constraints/self_contact.hpp"

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "engine/constraints/embree_box.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "kernels/triangle_distance.hpp"

namespace tendril {

std::vector<int32_t> boundary_triangles(const Model& m) {
  static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  struct Face {
    std::array<int32_t, 3> key;
    int32_t tet;
    int local;
  };
  std::vector<Face> faces;
  faces.reserve(4 * std::size_t(m.n_tets));
  for (int32_t e = 0; e < m.n_tets; ++e)
    for (int f = 0; f < 4; ++f) {
      std::array<int32_t, 3> k{m.tets[4 * std::size_t(e) + fv[f][0]], m.tets[4 * std::size_t(e) + fv[f][1]],
                               m.tets[4 * std::size_t(e) + fv[f][2]]};
      std::sort(k.begin(), k.end());
      faces.push_back({k, e, f});
    }
  std::sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });
  std::vector<int32_t> out;
  auto x = [&](int32_t n) { return &m.rest[3 * std::size_t(n)]; };
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i == 1) {
      const Face& f = faces[i];
      const int32_t* t = &m.tets[4 * std::size_t(f.tet)];
      int32_t a = t[fv[f.local][0]], b = t[fv[f.local][1]], c = t[fv[f.local][2]];
      const int32_t opp = t[f.local];
      const double *pa = x(a), *pb = x(b), *pc = x(c), *po = x(opp);
      const double e1[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}, e2[3] = {pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]};
      const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      if (n[0] * (po[0] - pa[0]) + n[1] * (po[1] - pa[1]) + n[2] * (po[2] - pa[2]) > 0) std::swap(b, c);
      out.insert(out.end(), {a, b, c});
    }
    i = j;
  }
  return out;
}


struct SelfSurface::Device {
  RTCDevice device = nullptr;
  ~Device() {
    if (device) rtcReleaseDevice(device);
  }
};

struct SelfFrame {
  const SelfSurface* surface = nullptr;
  std::vector<double> key;  ///< the displacement it was built for
  std::vector<double> x;    ///< rest + key
  std::vector<double> box;  ///< per body: lo xyz, hi xyz of its nodes at x
  uint64_t used = 0;
  bool built = false;
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;
  ~SelfFrame() {
    if (scene) rtcReleaseScene(scene);
    if (geometry) rtcReleaseGeometry(geometry);
  }
};

// One query in flight (a node's nearest triangle it may touch), or a collection of every
// triangle within the radius (the exclusion lists).
struct SelfQuery {
  const SelfSurface* s;
  const SelfFrame* f;
  int32_t node;
  double p[3];
  double slack = 0;
  double depth = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  int32_t best_tri = -1;
  double best_sd = 0;
  kernels::TrianglePoint best{};
  std::vector<int32_t>* collect = nullptr;  ///< collecting: every triangle nearer than `limit`
  double limit = 0;

  static void bounds(const RTCBoundsFunctionArguments* args) {
    const auto* f = static_cast<const SelfFrame*>(args->geometryUserPtr);
    embree_box::triangle(f->x.data(), &f->surface->triangles_[3 * std::size_t(args->primID)], args->bounds_o);
  }

  static bool visit(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<SelfQuery*>(args->userPtr);
    const int32_t tri = int32_t(args->primID);
    const int32_t* t = &q->s->triangles_[3 * std::size_t(tri)];
    const double* x = q->f->x.data();
    const double *a = &x[3 * std::size_t(t[0])], *b = &x[3 * std::size_t(t[1])], *c = &x[3 * std::size_t(t[2])];
    const kernels::TrianglePoint r = kernels::closest_on_triangle(q->p, a, b, c);
    if (q->collect) {
      if (r.d2 < q->limit * q->limit) q->collect->push_back(tri);
      return false;
    }
    if (t[0] == q->node || t[1] == q->node || t[2] == q->node) return false;
    if (q->s->excluded(q->node, tri)) return false;
    if (r.d2 > q->best_d2 || (r.d2 == q->best_d2 && tri > q->best_tri)) return false;
    // the side the node is on: the plane's distance inside the face; at an edge or a vertex,
    // behind only where p - q lies within 60 degrees of the inward pseudonormal
    double n[3];
    q->s->pseudonormal(x, tri, int(r.feature), n);
    const double side = n[0] * (q->p[0] - r.q[0]) + n[1] * (q->p[1] - r.q[1]) + n[2] * (q->p[2] - r.q[2]);
    const double d = std::sqrt(r.d2);
    const double sd = r.feature == kernels::TriangleFeature::Face ? side : (side < -0.5 * d ? -d : d);
    // behind a triangle of its own body by more than the depth: the far side of its own wall
    if (sd < -q->depth && q->s->tri_body_[std::size_t(tri)] == q->s->node_body_[std::size_t(q->node)]) return false;
    q->best_d2 = r.d2, q->best_tri = tri, q->best = r, q->best_sd = sd;
    const float radius = embree_box::up((std::sqrt(r.d2) + q->slack) * (1 + 1e-6));
    if (radius < args->query->radius) {
      args->query->radius = radius;
      return true;
    }
    return false;
  }
};

void SelfSurface::pseudonormal(const double* x, int32_t tri, int feature, double* n) const {
  auto face_normal = [&](int32_t t, double* out) {
    const int32_t* v = &triangles_[3 * std::size_t(t)];
    const double *a = &x[3 * std::size_t(v[0])], *b = &x[3 * std::size_t(v[1])], *c = &x[3 * std::size_t(v[2])];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    out[0] = e1[1] * e2[2] - e1[2] * e2[1], out[1] = e1[2] * e2[0] - e1[0] * e2[2], out[2] = e1[0] * e2[1] - e1[1] * e2[0];
    const double len = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
    for (int k = 0; k < 3; ++k) out[k] = len > 0 ? out[k] / len : 0.0;
  };
  using F = kernels::TriangleFeature;
  const F f = F(feature);
  n[0] = n[1] = n[2] = 0;
  if (f == F::Face) {
    face_normal(tri, n);
    return;
  }
  if (f == F::EdgeAB || f == F::EdgeBC || f == F::EdgeCA) {
    const int k = f == F::EdgeAB ? 0 : f == F::EdgeBC ? 1 : 2;
    double m1[3], m2[3] = {0, 0, 0};
    face_normal(tri, m1);
    const int32_t other = edge_neighbour_[3 * std::size_t(tri) + std::size_t(k)];
    if (other >= 0) face_normal(other, m2);
    for (int j = 0; j < 3; ++j) n[j] = m1[j] + m2[j];
  } else {
    const int32_t v = triangles_[3 * std::size_t(tri) + std::size_t(f == F::VertexA ? 0 : f == F::VertexB ? 1 : 2)];
    for (int32_t i = vertex_start_[std::size_t(v)]; i < vertex_start_[std::size_t(v) + 1]; ++i) {
      const int32_t t = vertex_tris_[std::size_t(i)];
      const int32_t* w = &triangles_[3 * std::size_t(t)];
      const int at = w[0] == v ? 0 : w[1] == v ? 1 : 2;
      const double* p0 = &x[3 * std::size_t(w[at])];
      const double *p1 = &x[3 * std::size_t(w[(at + 1) % 3])], *p2 = &x[3 * std::size_t(w[(at + 2) % 3])];
      const double u1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]}, u2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
      const double l1 = std::sqrt(u1[0] * u1[0] + u1[1] * u1[1] + u1[2] * u1[2]);
      const double l2 = std::sqrt(u2[0] * u2[0] + u2[1] * u2[1] + u2[2] * u2[2]);
      const double cs = l1 > 0 && l2 > 0 ? (u1[0] * u2[0] + u1[1] * u2[1] + u1[2] * u2[2]) / (l1 * l2) : 1.0;
      const double angle = std::acos(std::clamp(cs, -1.0, 1.0));
      double m[3];
      face_normal(t, m);
      for (int j = 0; j < 3; ++j) n[j] += angle * m[j];
    }
  }
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int j = 0; j < 3; ++j) n[j] = len > 0 ? n[j] / len : 0.0;
}

bool SelfSurface::excluded(int32_t n, int32_t tri) const {
  return std::binary_search(excluded_begin(n), excluded_end(n), tri);
}

SelfSurface::SelfSurface(const Model& m, const std::vector<int32_t>& candidates, double clearance, double exclusion)
    : rest_(m.rest), clearance_(clearance), exclusion_(exclusion), scale_(m.length_scale) {
  triangles_ = boundary_triangles(m);
  const std::size_t nt = triangles_.size() / 3;
  node_body_ = m.node_body.empty() ? std::vector<int32_t>(std::size_t(m.n_nodes), 0) : m.node_body;
  for (int32_t b : node_body_) n_bodies_ = std::max(n_bodies_, b + 1);
  device_ = std::make_unique<Device>();
  device_->device = rtcNewDevice(nullptr);
  if (!device_->device) throw SolveError("contact: Embree could not start (rtcNewDevice) for self-contact");
  tri_body_.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) tri_body_[t] = node_body_[std::size_t(triangles_[3 * t])];
  // adjacency: the triangle across each edge (the boundary of a tetrahedral mesh is closed: two
  // per edge where it is manifold; -1 where not), the triangles around each node
  {
    std::vector<std::array<int32_t, 3>> edges;  // (lower node, higher node, triangle-edge slot)
    edges.reserve(3 * nt);
    for (std::size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const int32_t i = triangles_[3 * t + std::size_t(k)], j = triangles_[3 * t + std::size_t((k + 1) % 3)];
        edges.push_back({std::min(i, j), std::max(i, j), int32_t(3 * t + std::size_t(k))});
      }
    std::sort(edges.begin(), edges.end());
    edge_neighbour_.assign(3 * nt, -1);
    for (std::size_t i = 0; i + 1 < edges.size(); ++i)
      if (edges[i][0] == edges[i + 1][0] && edges[i][1] == edges[i + 1][1] &&
          (i + 2 >= edges.size() || edges[i + 2][0] != edges[i][0] || edges[i + 2][1] != edges[i][1]) &&
          (i == 0 || edges[i - 1][0] != edges[i][0] || edges[i - 1][1] != edges[i][1])) {
        edge_neighbour_[std::size_t(edges[i][2])] = edges[i + 1][2] / 3;
        edge_neighbour_[std::size_t(edges[i + 1][2])] = edges[i][2] / 3;
      }
    vertex_start_.assign(std::size_t(m.n_nodes) + 1, 0);
    for (int32_t v : triangles_) ++vertex_start_[std::size_t(v) + 1];
    for (std::size_t v = 0; v < std::size_t(m.n_nodes); ++v) vertex_start_[v + 1] += vertex_start_[v];
    vertex_tris_.assign(triangles_.size(), -1);
    std::vector<int32_t> fill(vertex_start_.begin(), vertex_start_.end() - 1);
    for (std::size_t t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) vertex_tris_[std::size_t(fill[std::size_t(triangles_[3 * t + std::size_t(k)])]++)] = int32_t(t);
  }
  // the exclusions: per candidate node, the triangles of its own body within `exclusion` at rest
  excluded_start_.assign(std::size_t(m.n_nodes) + 1, 0);
  SelfFrames rest_cache;
  const std::vector<double> zero(m.rest.size(), 0.0);
  const SelfFrame& f = frame(rest_cache, zero.data());
  std::vector<std::vector<int32_t>> per(std::size_t(m.n_nodes));
  std::vector<int32_t> near;
  for (int32_t n : candidates) {
    near.clear();
    SelfQuery q{this, &f, n, {f.x[3 * std::size_t(n)], f.x[3 * std::size_t(n) + 1], f.x[3 * std::size_t(n) + 2]}};
    q.collect = &near;
    q.limit = exclusion_;
    RTCPointQuery pq;
    constexpr double kFar = 1e30;
    pq.x = static_cast<float>(std::clamp(q.p[0], -kFar, kFar)), pq.y = static_cast<float>(std::clamp(q.p[1], -kFar, kFar));
    pq.z = static_cast<float>(std::clamp(q.p[2], -kFar, kFar));
    pq.time = 0;
    const double slack = std::sqrt((pq.x - q.p[0]) * (pq.x - q.p[0]) + (pq.y - q.p[1]) * (pq.y - q.p[1]) + (pq.z - q.p[2]) * (pq.z - q.p[2]));
    pq.radius = embree_box::up((exclusion_ + slack) * (1 + 1e-6));
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(f.scene, &pq, &ctx, &SelfQuery::visit, &q);
    auto& mine = per[std::size_t(n)];
    for (int32_t t : near) {
      const int32_t* v = &triangles_[3 * std::size_t(t)];
      const bool same_body = m.node_body.empty() || m.node_body[std::size_t(v[0])] == m.node_body[std::size_t(n)];
      if (same_body) mine.push_back(t);
    }
    std::sort(mine.begin(), mine.end());
  }
  for (int32_t n = 0; n < m.n_nodes; ++n)
    excluded_start_[std::size_t(n) + 1] = excluded_start_[std::size_t(n)] + int32_t(per[std::size_t(n)].size());
  excluded_.reserve(std::size_t(excluded_start_.back()));
  for (const auto& v : per) excluded_.insert(excluded_.end(), v.begin(), v.end());
}

SelfSurface::~SelfSurface() = default;

const SelfFrame& SelfSurface::frame(SelfFrames& cache, const double* u) const {
  const std::size_t n3 = rest_.size();
  ++cache.clock;
  SelfFrame* oldest = nullptr;
  for (auto& slot : cache.frame) {
    if (slot && slot->surface == this && slot->built && std::memcmp(slot->key.data(), u, n3 * sizeof(double)) == 0) {
      slot->used = cache.clock;
      return *slot;
    }
  }
  for (auto& slot : cache.frame) {
    if (!slot || slot->surface != this) {
      slot = std::make_shared<SelfFrame>();
      slot->surface = this;
    }
    if (!oldest || slot->used < oldest->used) oldest = slot.get();
  }
  SelfFrame& f = *oldest;
  RTCDevice device = device_->device;
  if (!f.scene) {
    f.scene = rtcNewScene(device);
    rtcSetSceneFlags(f.scene, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(f.scene, RTC_BUILD_QUALITY_LOW);
    f.geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(f.geometry, unsigned(triangles_.size() / 3));
    rtcSetGeometryUserData(f.geometry, &f);
    rtcSetGeometryBoundsFunction(f.geometry, &SelfQuery::bounds, nullptr);
    rtcAttachGeometry(f.scene, f.geometry);
  }
  f.key.assign(u, u + n3);
  f.x.resize(n3);
  for (std::size_t i = 0; i < n3; ++i) f.x[i] = rest_[i] + u[i];
  f.box.assign(6 * std::size_t(n_bodies_), 0.0);
  for (int32_t b = 0; b < n_bodies_; ++b)
    for (int k = 0; k < 3; ++k) f.box[6 * std::size_t(b) + std::size_t(k)] = INFINITY, f.box[6 * std::size_t(b) + 3 + std::size_t(k)] = -INFINITY;
  for (std::size_t v = 0; v < n3 / 3; ++v) {
    double* bx = &f.box[6 * std::size_t(node_body_[v])];
    for (int k = 0; k < 3; ++k) bx[k] = std::min(bx[k], f.x[3 * v + std::size_t(k)]), bx[3 + k] = std::max(bx[3 + k], f.x[3 * v + std::size_t(k)]);
  }
  f.built = false;
  rtcCommitGeometry(f.geometry);
  // (isolated: the build's TBB tasks must not steal a caller's, which may be a sweep's sample)
  tbb::this_task_arena::isolate([&] { rtcCommitScene(f.scene); });
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw SolveError("contact: Embree could not build the self-contact BVH");
  f.built = true;
  f.used = cache.clock;
  return f;
}

SelfHit SelfSurface::query(const SelfFrame& f, int32_t n, double reach) const {
  SelfHit h;
  const double* p = &f.x[3 * std::size_t(n)];
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
    h.gap = std::numeric_limits<double>::quiet_NaN();
    return h;
  }
  SelfQuery q{this, &f, n, {p[0], p[1], p[2]}};
  q.depth = depth();
  RTCPointQuery pq;
  constexpr double kFar = 1e30;  // (a runaway iterate beyond float's range is queried from within it)
  pq.x = static_cast<float>(std::clamp(p[0], -kFar, kFar)), pq.y = static_cast<float>(std::clamp(p[1], -kFar, kFar));
  pq.z = static_cast<float>(std::clamp(p[2], -kFar, kFar));
  pq.time = 0;
  q.slack = std::sqrt((pq.x - p[0]) * (pq.x - p[0]) + (pq.y - p[1]) * (pq.y - p[1]) + (pq.z - p[2]) * (pq.z - p[2]));
  // a gap below reach is a distance below reach + clearance, or a node up to `depth` behind a
  // triangle of its own body; inside another body's box it may be any depth inside that body
  double radius = std::min(horizon(), reach < INFINITY ? std::max(depth(), reach + clearance_) : INFINITY);
  for (int32_t b = 0; b < n_bodies_; ++b) {
    if (b == node_body_[std::size_t(n)]) continue;
    const double* bx = &f.box[6 * std::size_t(b)];
    if (p[0] >= bx[0] && p[1] >= bx[1] && p[2] >= bx[2] && p[0] <= bx[3] && p[1] <= bx[4] && p[2] <= bx[5]) radius = INFINITY;
  }
  pq.radius = radius < INFINITY ? embree_box::up((radius + q.slack) * (1 + 1e-6)) : std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(f.scene, &pq, &ctx, &SelfQuery::visit, &q);
  if (q.best_tri < 0 || !(q.best_d2 <= radius * radius * (1 + 1e-12))) return h;
  const int32_t* t = &triangles_[3 * std::size_t(q.best_tri)];
  h.tri = q.best_tri;
  for (int k = 0; k < 3; ++k) h.v[k] = t[k], h.w[k] = q.best.w[k];
  h.gap = q.best_sd - clearance_;
  double nt[3];  // the feature's pseudonormal (the face's normal inside it)
  pseudonormal(f.x.data(), q.best_tri, int(q.best.feature), nt);
  const double d = std::sqrt(q.best_d2);
  if (q.best.feature == kernels::TriangleFeature::Face || !(d > 1e-12 * scale_)) {
    for (int k = 0; k < 3; ++k) h.grad[k] = nt[k];
  } else {  // the distance's own gradient, signed
    const double sign = q.best_sd < 0 ? -1.0 : 1.0;
    for (int k = 0; k < 3; ++k) h.grad[k] = sign * (p[k] - q.best.q[k]) / d;
  }
  return h;
}

}  // namespace tendril
