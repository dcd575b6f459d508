#pragma once
// A rigid obstacle bounded by a closed triangle surface (an STL file): its signed distance and
// outward gradient at any point, the gap function of its contact rows (contact.cpp), from
// Embree's closest-point queries (rtcPointQuery) over a BVH built once per Model.
//   distance: the nearest point over the triangles (kernels/triangle_distance.hpp), exact in
//             double precision (the BVH's float bounds are rounded outwards, so no triangle is
//             culled that could hold the nearest point);
//   sign:     the angle-weighted pseudonormal of the nearest feature (the face's normal, the sum of
//             an edge's two face normals, a vertex's angle-weighted normal), which is exact for a
//             closed, consistently oriented, self-intersection-free surface (Baerentzen and
//             Aanaes 2005), so the sign needs no ray casting;
//   gradient: the face's normal where the nearest point is inside a face (phi is then the plane's
//             distance, exact near the surface), else (p - q) / |p - q| with the sign, or the
//             feature's pseudonormal on the surface itself.
// Immutable after build and safe to query from any number of threads (one Model, many States;
// the hints a caller passes are its own: the contact rows keep them in each State, so one State
// is not to be queried from two threads at once).
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tendril {

class MeshObstacle {
 public:
  /// vertices: n x 3; triangles: m x 3, every shell closed and oriented outwards (the caller
  /// checks it: engine/mesh_gen/surface_check.hpp). Throws SolveError if Embree cannot start.
  MeshObstacle(std::vector<double> vertices, std::vector<int32_t> triangles);
  ~MeshObstacle();
  MeshObstacle(const MeshObstacle&) = delete;
  MeshObstacle& operator=(const MeshObstacle&) = delete;

  /// Signed distance of p to the surface (positive outside), and its gradient in grad (unit).
  /// `hint` (in and out, optional): a triangle near p (-1: none), which bounds the search from
  /// the start, and on return the nearest triangle. The answer does not depend on it (ties go to
  /// the lowest triangle number), only the time does: a point moved a little since its last query
  /// visits a few triangles. `reach`: only distances below it matter to the caller; a point
  /// outside the bounding box with no triangle that near gets +inf (and grad (0, 0, 1)) without
  /// the full search, whose cost grows with the distance (Embree's bounding boxes cull a wide
  /// sphere loosely). Inside the box the search is always whole: the sign needs it.
  double signed_distance(const double* p, double* grad, int32_t* hint = nullptr, double reach = INFINITY) const;

  const std::vector<double>& vertices() const { return vertices_; }
  const std::vector<int32_t>& triangles() const { return triangles_; }
  /// The least thickness of the solid along its faces' inward normals (from each face's centroid
  /// to where the solid ends): what a moving obstacle's increments are sized by.
  double thickness() const { return thickness_; }
  /// Axis-aligned bounds of the vertices.
  const double* lo() const { return lo_; }
  const double* hi() const { return hi_; }

 private:
  struct Bvh;
  friend struct MeshQuery;
  std::vector<double> vertices_;
  std::vector<int32_t> triangles_;
  std::vector<double> face_normal_;    ///< m x 3, unit
  std::vector<int32_t> edge_of_;       ///< m x 3: the edge id of (ab, bc, ca)
  std::vector<double> edge_normal_;    ///< edges x 3: the sum of the two faces' normals
  std::vector<double> vertex_normal_;  ///< n x 3: angle-weighted sum of the faces' normals
  double lo_[3], hi_[3];
  double scale_ = 1;                   ///< the bounding box's diagonal
  double thickness_ = INFINITY;
  double inner_thickness() const;
  std::unique_ptr<Bvh> bvh_;
};

}  // namespace tendril
