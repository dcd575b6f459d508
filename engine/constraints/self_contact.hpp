#pragma once
// Self-contact (issue 13): the body's own boundary surface as an obstacle that moves with it, so
// that the walls of a bent chamber, the folds of a bellows or two bodies of one scene stop at
// each other. Contact rows (contact.cpp) pair a surface node p with the nearest boundary triangle
// t = (a, b, c) it may touch, at its closest point q = w_a a + w_b b + w_c c:
//   g = n . (p - q) - clearance, n the triangle's outward normal where q is inside it (g is then
//       the distance to the triangle's plane), else (p - q) / |p - q| signed by the triangle's
//       normal (q on an edge or a vertex);
//   H = dg/dx = +n on p's DOFs, -w_i n on the triangle's nodes (exact: n's and w's own
//       derivatives are orthogonal to p - q), so the force lambda n pushes p out and the
//       triangle back, and the pair's forces sum to zero.
// Which triangles a node may touch (the node-to-surface pairs that are contact and not the
// body's own continuity):
//   - none that holds the node, nor, within one body, any whose rest distance to the node is
//     below `exclusion` (the node's neighbourhood on the surface: without this a node would
//     touch the triangles next to it); bodies of one scene exclude nothing of each other;
//   - none of its own body that the node lies behind by more than `depth` = exclusion / 2 (the
//     far side of the node's own wall, seen through the material: only a node that has just
//     crossed a surface is behind it). Another body's surface is whole: its nearest triangle
//     decides, as for a rigid mesh obstacle.
// Behind or in front: inside a face, the side of its plane; at an edge or a vertex, behind only
// where p - q lies within 60 degrees of the feature's inward pseudonormal (more than 30 degrees
// below its tangent plane: a node lying in the plane of a far part of its own flat face, its
// neighbourhood cut out, is in front of it, whatever its round-off).
// The queries are Embree point queries (rtcPointQuery) over the deformed surface, a BVH built
// per displacement (Frame), in double precision per triangle (kernels/triangle_distance.hpp) with
// Embree's float boxes rounded outwards, as MeshObstacle does: the answer does not depend on the
// BVH, and ties go to the lowest triangle. A query looks no further than `horizon()` (beyond it
// a node is not near any triangle of its own body it may touch: +inf), except from inside
// another body's bounding box, where the search is whole: a node may be any depth inside
// another body, as inside a rigid mesh obstacle. One Embree device per SelfSurface (default
// threads: a device limited to one thread would cap the whole process's TBB parallelism); each
// frame has its own scene on it, built inside an isolated TBB arena.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

namespace tendril {

struct Model;

/// What a node's self-contact query found: the gap (signed, less the clearance), its gradient
/// with respect to the node (unit), and the triangle and weights of the closest point.
struct SelfHit {
  double gap = INFINITY;
  double grad[3] = {0, 0, 1};
  int32_t tri = -1;
  int32_t v[3] = {-1, -1, -1};  ///< the triangle's nodes
  double w[3] = {0, 0, 0};      ///< the closest point's barycentric weights on them
};

/// The surface at one displacement: its node positions and their BVH (one per State and
/// displacement; see SelfSurface::frame).
struct SelfFrame;

/// A State's frames: the last few displacements queried (the contact rows look at u, the free
/// motion and a step's prediction in turn), rebuilt when a displacement is none of them.
struct SelfFrames {
  std::array<std::shared_ptr<SelfFrame>, 3> frame;
  uint64_t clock = 0;
};

/// The boundary faces of the tetrahedra (those of one tetrahedron only), 3 nodes each, oriented
/// away from their tetrahedron's fourth node, in the order of their sorted node triples.
std::vector<int32_t> boundary_triangles(const Model& m);

class SelfSurface {
 public:
  /// The Model's boundary triangles (outward), and for each candidate node (boundary nodes with a
  /// free DOF) the triangles it never touches. `m`'s mesh, rest positions and bodies must be final.
  SelfSurface(const Model& m, const std::vector<int32_t>& candidates, double clearance, double exclusion);
  ~SelfSurface();
  SelfSurface(const SelfSurface&) = delete;
  SelfSurface& operator=(const SelfSurface&) = delete;

  /// The frame of displacement u (n_nodes x 3): one of `cache`'s when it holds u bit for bit,
  /// else the least recently used one rebuilt (a BVH build). Throws SolveError if Embree fails.
  const SelfFrame& frame(SelfFrames& cache, const double* u) const;

  /// Node n (a candidate) against the surface of `f`: the nearest triangle it may touch. Only gaps
  /// below `reach` matter to the caller: beyond them (and beyond the horizon) gap is +inf.
  SelfHit query(const SelfFrame& f, int32_t n, double reach = INFINITY) const;

  double clearance() const { return clearance_; }
  double exclusion() const { return exclusion_; }
  double depth() const { return 0.5 * exclusion_; }
  /// The farthest a query looks (the exclusion radius plus the clearance).
  double horizon() const { return exclusion_ + clearance_; }
  const std::vector<int32_t>& triangles() const { return triangles_; }
  /// The triangles node n may never touch, ascending (empty for a node that is not a candidate).
  const int32_t* excluded_begin(int32_t n) const { return excluded_.data() + excluded_start_[std::size_t(n)]; }
  const int32_t* excluded_end(int32_t n) const { return excluded_.data() + excluded_start_[std::size_t(n) + 1]; }

 private:
  friend struct SelfQuery;
  std::vector<double> rest_;           ///< the Model's rest positions (n_nodes x 3)
  int32_t n_bodies_ = 1;
  struct Device;
  std::unique_ptr<Device> device_;     ///< Embree's, shared by every frame (thread-safe)
  double clearance_, exclusion_;
  double scale_;                       ///< the rest shape's size (round-off thresholds)
  std::vector<int32_t> triangles_;     ///< boundary triangles, outward, 3 per triangle
  std::vector<int32_t> excluded_start_, excluded_;  ///< per node, CSR
  std::vector<int32_t> node_body_, tri_body_;       ///< the body of each node and triangle (all 0 with one body)
  std::vector<int32_t> edge_neighbour_;             ///< 3 per triangle: the triangle across edge ab, bc, ca
  std::vector<int32_t> vertex_start_, vertex_tris_; ///< per node, CSR: the triangles around it
  bool excluded(int32_t n, int32_t tri) const;
  /// The unit pseudonormal of a triangle's feature at positions x: the face's normal, the sum of
  /// an edge's two faces' normals, a vertex's angle-weighted normal (Baerentzen and Aanaes).
  void pseudonormal(const double* x, int32_t tri, int feature, double* n) const;
};

}  // namespace tendril
