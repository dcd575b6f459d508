#pragma once
// Internal to engine/constraints/: what the constraint types share. A polyline through mapped
// points (cables, length sensors), the scatter of a point's gradient into a column of H^T, and
// the scan for closed segments.
#include <array>
#include <vector>

#include "engine/constraints/constraints.hpp"

namespace tendril::constraint_path {

/// Cables and sensors have at most this many points (the path buffers live on the stack).
constexpr int kMaxPoints = 256;

/// Adds g (3) at mapped point p to the column ht_col of H^T (free DOFs only).
void scatter_gradient(const Model& m, const MappedPoint& p, const double* g, double* ht_col);

/// A mapped point's position at displacement u, or at rest when u is null (no zero buffer needed).
std::array<double, 3> position(const Model& m, const MappedPoint& p, const double* u);

/// The positions (k x 3 into out, k returned) of a path's points at displacement u (null: at
/// rest), the fixed point `first` (a cable's pull point; null for none) before them.
int gather(const Model& m, const std::array<double, 3>* first, const std::vector<MappedPoint>& pts, const double* u,
           double* out);

/// Appends the segments of a path shorter than their smoothing length eps (ClosedSegment).
void closed_segments(const Model& m, bool sensor, int index, const std::array<double, 3>* first,
                     const std::vector<MappedPoint>& pts, const std::vector<double>& eps, const double* u,
                     std::vector<ClosedSegment>& out);

}  // namespace tendril::constraint_path
