#pragma once
// The cable actuator (thesis 3.6-3.11): a tendon from an optional fixed pull point through
// frictionless guide points mapped into the body. Row: delta = L0 - L (the shortening, SOFA's
// sign), H = -dL/dx; lambda the tension. Its load stiffness is the tension's curvature
// lambda d2L/dx2, one 24 x 24 block per segment.
#include <array>
#include <vector>

#include "engine/constraints/constraints.hpp"

namespace tendril::cable {

/// The names a cable's quantities have in the scene format and the outputs.
extern const ActuatorVocabulary kVocabulary;

/// Maps the cable's points and measures its rest length (InputError naming d.where).
void build(const Model& m, const ActuatorDef& d, const PointMapSettings& map, ActuatorModel& a);

/// The row at displacement u: measure (L), delta (L0 - L) and the column of H^T (added to ht_col).
void evaluate(const Model& m, const ActuatorModel& a, const double* u, double& measure, double& delta, double* ht_col);

/// Tangent couplings: one block per segment between consecutive path points.
int n_blocks(const ActuatorModel& a);
/// The 8 nodes of segment j's two ends (-1 for the fixed pull point), in the order of
/// kernels::segment_length_hessian.
std::array<int32_t, 8> block_nodes(const Model& m, const ActuatorModel& a, int j);

/// Adds lambda d2L/dx2 at u to the tangent values (a slack or pushing cable adds nothing);
/// `first_block`: the index of its first block in Model::cable_slots.
void add_curvature(const Model& m, const ActuatorModel& a, int first_block, const double* u, double lambda,
                   double* values);

/// Appends its segments whose two points have met (index: the actuator's).
void closed_segments(const Model& m, const ActuatorModel& a, int index, const double* u, std::vector<ClosedSegment>& out);

}  // namespace tendril::cable
