#pragma once
// Points attached to the body by barycentric weights in a tetrahedron (thesis 3.5).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tendril {

struct Model;

/// p = sum_k w[k] x[tets[4 tet + k]]; the weights sum to 1 (negative outside the element).
struct MappedPoint {
  int32_t tet = -1;
  std::array<double, 4> w{};
  double min_weight = 0;  ///< the smallest weight: >= 0 inside, < 0 extrapolated
};

/// Maps points given in the placed rest frame: the containing tetrahedron, or else the one
/// whose smallest barycentric weight is largest (extrapolation, with a warning naming `where`).
/// A point whose best weight is below -tolerance is an InputError naming it.
std::vector<MappedPoint> map_points(const Model& m, const std::vector<std::array<double, 3>>& points,
                                    double tolerance, const std::string& where);

/// Position (3 doubles) of a mapped point at displacement u (n_nodes x 3).
std::array<double, 3> mapped_position(const Model& m, const MappedPoint& p, const double* u);

}  // namespace tendril
