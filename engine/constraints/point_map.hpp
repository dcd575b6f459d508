#pragma once
// Points attached to the body by barycentric weights in a tetrahedron (thesis 3.5).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tendril {

struct Model;

/// Which tetrahedron a point is mapped into (`pointMapping`). Both take, for a point inside the
/// body, the tetrahedron that contains it most deeply (largest smallest barycentric weight; the
/// first in mesh order on a tie). They differ for a point outside every tetrahedron:
///   Sofa     the tetrahedron whose centroid is nearest (squared distance), the first in mesh
///            order on a tie: SOFA's BarycentricMapperMeshTopology, which scans the tetrahedra
///            in order with the score d = -min_k w_k when d <= 0, else |p - centroid|^2, and
///            keeps the first strictly smaller score;
///   Deepest  the tetrahedron whose smallest barycentric weight is largest (the least
///            extrapolation).
enum class PointMapping { Sofa, Deepest };

/// p = sum_k w[k] x[tets[4 tet + k]]; the weights sum to 1 (negative outside the element).
struct MappedPoint {
  int32_t tet = -1;
  std::array<double, 4> w{};
  double min_weight = 0;  ///< the smallest weight: >= 0 inside, < 0 extrapolated
};

/// Maps points given in the placed rest frame by `rule`. A point outside the body is
/// extrapolated (with a warning naming `where`); one farther out than -tolerance in the
/// barycentric coordinate of its least-extrapolating tetrahedron (whatever the rule) is an
/// InputError naming it.
std::vector<MappedPoint> map_points(const Model& m, const std::vector<std::array<double, 3>>& points,
                                    double tolerance, const std::string& where,
                                    PointMapping rule = PointMapping::Sofa);

/// Position (3 doubles) of a mapped point at displacement u (n_nodes x 3).
std::array<double, 3> mapped_position(const Model& m, const MappedPoint& p, const double* u);

}  // namespace tendril
