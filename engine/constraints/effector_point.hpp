#pragma once
// The end-effector point (thesis 3.5): a point mapped barycentrically into the body. Three rows,
// its x, y and z: delta = measure = the position (the inverse QP subtracts the goal), H = dp/dx.
#include "engine/constraints/constraints.hpp"

namespace tendril::effector_point {

/// Maps the point (InputError naming d.where when it is too far outside the body).
void build(const Model& m, const EffectorDef& d, const PointMapSettings& map, EffectorModel& e);

/// Its three rows at displacement u: measure and delta (3 each) and three columns of H^T, each
/// n_free long, from ht (added).
void evaluate(const Model& m, const EffectorModel& e, const double* u, double* measure, double* delta, double* ht);

}  // namespace tendril::effector_point
