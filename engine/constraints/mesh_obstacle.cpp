#include "engine/constraints/mesh_obstacle.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "engine/constraints/embree_box.hpp"
#include "engine/error.hpp"
#include "kernels/triangle_distance.hpp"

namespace tendril {

struct MeshObstacle::Bvh {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Bvh() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

// One query in flight: the point, and the nearest triangle found so far.
struct MeshQuery {
  const MeshObstacle* mesh;
  double p[3];
  double slack = 0;  ///< |p - the float point Embree queries|: the radius is padded by it
  double best_d2 = std::numeric_limits<double>::infinity();
  int32_t best_tri = -1;
  kernels::TrianglePoint best{};

  static void bounds(const RTCBoundsFunctionArguments* args) {
    const auto* m = static_cast<const MeshObstacle*>(args->geometryUserPtr);
    embree_box::triangle(m->vertices_.data(), &m->triangles_[3 * std::size_t(args->primID)], args->bounds_o);
  }

  static bool visit(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<MeshQuery*>(args->userPtr);
    const MeshObstacle& m = *q->mesh;
    const int32_t tri = int32_t(args->primID);
    const int32_t* t = &m.triangles_[3 * std::size_t(tri)];
    const kernels::TrianglePoint r = kernels::closest_on_triangle(
        q->p, &m.vertices_[3 * std::size_t(t[0])], &m.vertices_[3 * std::size_t(t[1])], &m.vertices_[3 * std::size_t(t[2])]);
    // ties go to the lower triangle, whatever order the BVH visits them in
    if (r.d2 > q->best_d2 || (r.d2 == q->best_d2 && tri > q->best_tri)) return false;
    q->best_d2 = r.d2, q->best_tri = tri, q->best = r;
    const float radius = embree_box::up((std::sqrt(r.d2) + q->slack) * (1 + 1e-6));  // Embree culls in float
    if (radius < args->query->radius) {
      args->query->radius = radius;
      return true;
    }
    return false;
  }
};

MeshObstacle::MeshObstacle(std::vector<double> vertices, std::vector<int32_t> triangles)
    : vertices_(std::move(vertices)), triangles_(std::move(triangles)) {
  const std::size_t nv = vertices_.size() / 3, nt = triangles_.size() / 3;
  for (int k = 0; k < 3; ++k) lo_[k] = INFINITY, hi_[k] = -INFINITY;
  for (std::size_t v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) lo_[k] = std::min(lo_[k], vertices_[3 * v + k]), hi_[k] = std::max(hi_[k], vertices_[3 * v + k]);
  scale_ = std::sqrt((hi_[0] - lo_[0]) * (hi_[0] - lo_[0]) + (hi_[1] - lo_[1]) * (hi_[1] - lo_[1]) +
                     (hi_[2] - lo_[2]) * (hi_[2] - lo_[2]));

  // the pseudonormals: faces, edges (the two faces' normals summed), vertices (angle-weighted)
  face_normal_.assign(3 * nt, 0.0);
  vertex_normal_.assign(3 * nv, 0.0);
  std::vector<std::pair<std::pair<int32_t, int32_t>, int32_t>> edges;  // (sorted ends, triangle-edge slot)
  edges.reserve(3 * nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const int32_t* t = &triangles_[3 * f];
    const double* x[3] = {&vertices_[3 * std::size_t(t[0])], &vertices_[3 * std::size_t(t[1])], &vertices_[3 * std::size_t(t[2])]};
    const double e1[3] = {x[1][0] - x[0][0], x[1][1] - x[0][1], x[1][2] - x[0][2]};
    const double e2[3] = {x[2][0] - x[0][0], x[2][1] - x[0][1], x[2][2] - x[0][2]};
    double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) face_normal_[3 * f + k] = len > 0 ? n[k] / len : 0.0;
    for (int v = 0; v < 3; ++v) {
      const double* a = x[v];
      const double* b = x[(v + 1) % 3];
      const double* c = x[(v + 2) % 3];
      const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      const double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), lw = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      const double cosang = lu > 0 && lw > 0 ? (u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) / (lu * lw) : 1.0;
      const double angle = std::acos(std::clamp(cosang, -1.0, 1.0));
      for (int k = 0; k < 3; ++k) vertex_normal_[3 * std::size_t(t[v]) + k] += angle * face_normal_[3 * f + k];
      const int32_t i = t[v], j = t[(v + 1) % 3];
      edges.push_back({{std::min(i, j), std::max(i, j)}, int32_t(3 * f + v)});
    }
  }
  std::sort(edges.begin(), edges.end());
  edge_of_.assign(3 * nt, -1);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    const int32_t id = int32_t(edge_normal_.size() / 3);
    edge_normal_.insert(edge_normal_.end(), {0.0, 0.0, 0.0});
    for (; j < edges.size() && edges[j].first == edges[i].first; ++j) {
      const int32_t slot = edges[j].second;
      edge_of_[std::size_t(slot)] = id;
      for (int k = 0; k < 3; ++k) edge_normal_[3 * std::size_t(id) + k] += face_normal_[3 * std::size_t(slot / 3) + k];
    }
    i = j;
  }

  bvh_ = std::make_unique<Bvh>();
  bvh_->device = rtcNewDevice(nullptr);
  if (!bvh_->device) throw SolveError("contact: Embree could not start (rtcNewDevice) for a mesh obstacle");
  bvh_->scene = rtcNewScene(bvh_->device);
  rtcSetSceneBuildQuality(bvh_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry g = rtcNewGeometry(bvh_->device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, unsigned(nt));
  rtcSetGeometryUserData(g, this);
  rtcSetGeometryBoundsFunction(g, &MeshQuery::bounds, nullptr);
  rtcCommitGeometry(g);
  rtcAttachGeometry(bvh_->scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(bvh_->scene);
  if (rtcGetDeviceError(bvh_->device) != RTC_ERROR_NONE)
    throw SolveError("contact: Embree could not build the BVH of a mesh obstacle");
  thickness_ = inner_thickness();
}

// The least thickness along the faces' inward normals: from each face's centroid a ray into the
// solid, to where it leaves (Embree's ray queries on a float copy of the triangles, built and
// dropped here). A thin plate tilted in the world has its own thickness here, whatever its
// bounding box. Rays that leave within 1e-6 of the size (round-off at the start) are cast again
// from there; +inf when no ray finds the far side (not expected of a closed surface).
double MeshObstacle::inner_thickness() const {
  const std::size_t nv = vertices_.size() / 3, nt = triangles_.size() / 3;
  RTCScene scene = rtcNewScene(bvh_->device);
  RTCGeometry g = rtcNewGeometry(bvh_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
  for (std::size_t i = 0; i < 3 * nv; ++i) vb[i] = static_cast<float>(vertices_[i]);
  auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), nt));
  for (std::size_t i = 0; i < 3 * nt; ++i) ib[i] = static_cast<uint32_t>(triangles_[i]);
  rtcCommitGeometry(g);
  rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  rtcCommitScene(scene);
  double thinnest = INFINITY;
  const float skip = static_cast<float>(1e-6 * scale_);
  for (std::size_t f = 0; f < nt; ++f) {
    double c[3] = {0, 0, 0};
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) c[k] += vertices_[3 * std::size_t(triangles_[3 * f + std::size_t(v)]) + std::size_t(k)] / 3;
    float tnear = skip;
    for (int attempt = 0; attempt < 4; ++attempt) {
      RTCRayHit rh{};
      rh.ray.org_x = static_cast<float>(c[0]), rh.ray.org_y = static_cast<float>(c[1]), rh.ray.org_z = static_cast<float>(c[2]);
      rh.ray.dir_x = static_cast<float>(-face_normal_[3 * f]), rh.ray.dir_y = static_cast<float>(-face_normal_[3 * f + 1]);
      rh.ray.dir_z = static_cast<float>(-face_normal_[3 * f + 2]);
      rh.ray.tnear = tnear;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      rtcIntersect1(scene, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
      if (rh.hit.primID == f) {  // its own face again, at round-off
        tnear = rh.ray.tfar + skip;
        continue;
      }
      thinnest = std::min(thinnest, double(rh.ray.tfar));
      break;
    }
  }
  rtcReleaseScene(scene);
  return thinnest;
}

MeshObstacle::~MeshObstacle() = default;

double MeshObstacle::signed_distance(const double* p, double* grad, int32_t* hint, double reach) const {
  const bool outside_box = p[0] < lo_[0] || p[1] < lo_[1] || p[2] < lo_[2] || p[0] > hi_[0] || p[1] > hi_[1] || p[2] > hi_[2];
  if (!outside_box || !(reach >= 0)) reach = INFINITY;
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {  // as the shapes do: NaN out
    grad[0] = grad[1] = 0, grad[2] = 1;
    return std::numeric_limits<double>::quiet_NaN();
  }
  MeshQuery q{this, {p[0], p[1], p[2]}};
  RTCPointQuery pq;
  constexpr double kFar = 1e30;  // (a point beyond float's range is queried from within it)
  pq.x = static_cast<float>(std::clamp(p[0], -kFar, kFar)), pq.y = static_cast<float>(std::clamp(p[1], -kFar, kFar));
  pq.z = static_cast<float>(std::clamp(p[2], -kFar, kFar));
  pq.time = 0;
  q.slack = std::sqrt((pq.x - p[0]) * (pq.x - p[0]) + (pq.y - p[1]) * (pq.y - p[1]) + (pq.z - p[2]) * (pq.z - p[2]));
  pq.radius = std::numeric_limits<float>::infinity();
  const int32_t nt = int32_t(triangles_.size() / 3);
  if (hint && *hint >= 0 && *hint < nt) {  // the hint's distance bounds the search
    const int32_t* t = &triangles_[3 * std::size_t(*hint)];
    q.best = kernels::closest_on_triangle(p, &vertices_[3 * std::size_t(t[0])], &vertices_[3 * std::size_t(t[1])],
                                          &vertices_[3 * std::size_t(t[2])]);
    q.best_d2 = q.best.d2, q.best_tri = *hint;
    if (std::isfinite(q.best_d2)) pq.radius = embree_box::up((std::sqrt(q.best_d2) + q.slack) * (1 + 1e-6));
  }
  if (reach < INFINITY) pq.radius = std::min(pq.radius, embree_box::up((reach + q.slack) * (1 + 1e-6)));
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(bvh_->scene, &pq, &ctx, &MeshQuery::visit, &q);
  if (reach < INFINITY && !(q.best_d2 < reach * reach)) {  // nothing within reach, outside the box
    grad[0] = grad[1] = 0, grad[2] = 1;
    return INFINITY;
  }
  if (hint) *hint = q.best_tri;
  if (q.best_tri < 0 || !std::isfinite(q.best_d2)) {  // no triangles (build refuses this) or a non-finite point
    grad[0] = grad[1] = 0, grad[2] = 1;
    return INFINITY;
  }
  // (Embree queries the point rounded to float; the radius it culls with is padded by that
  // rounding, so the triangle found is the nearest to the double point)
  const std::size_t f = std::size_t(q.best_tri);
  const int32_t* t = &triangles_[3 * f];
  const double* pn = nullptr;
  switch (q.best.feature) {
    case kernels::TriangleFeature::Face: pn = &face_normal_[3 * f]; break;
    case kernels::TriangleFeature::EdgeAB: pn = &edge_normal_[3 * std::size_t(edge_of_[3 * f])]; break;
    case kernels::TriangleFeature::EdgeBC: pn = &edge_normal_[3 * std::size_t(edge_of_[3 * f + 1])]; break;
    case kernels::TriangleFeature::EdgeCA: pn = &edge_normal_[3 * std::size_t(edge_of_[3 * f + 2])]; break;
    case kernels::TriangleFeature::VertexA: pn = &vertex_normal_[3 * std::size_t(t[0])]; break;
    case kernels::TriangleFeature::VertexB: pn = &vertex_normal_[3 * std::size_t(t[1])]; break;
    case kernels::TriangleFeature::VertexC: pn = &vertex_normal_[3 * std::size_t(t[2])]; break;
  }
  const double e[3] = {p[0] - q.best.q[0], p[1] - q.best.q[1], p[2] - q.best.q[2]};
  if (q.best.feature == kernels::TriangleFeature::Face) {
    // the face's plane: exact and smooth however close p is
    const double* a = &vertices_[3 * std::size_t(t[0])];
    for (int k = 0; k < 3; ++k) grad[k] = pn[k];
    return pn[0] * (p[0] - a[0]) + pn[1] * (p[1] - a[1]) + pn[2] * (p[2] - a[2]);
  }
  const double d = std::sqrt(q.best.d2);
  const double side = e[0] * pn[0] + e[1] * pn[1] + e[2] * pn[2];
  const double sign = side < 0 ? -1.0 : 1.0;
  if (d > 1e-12 * scale_) {
    for (int k = 0; k < 3; ++k) grad[k] = sign * e[k] / d;
    return sign * d;
  }
  const double ln = std::sqrt(pn[0] * pn[0] + pn[1] * pn[1] + pn[2] * pn[2]);
  for (int k = 0; k < 3; ++k) grad[k] = ln > 0 ? pn[k] / ln : (k == 2 ? 1.0 : 0.0);
  return sign * d;
}

}  // namespace tendril
