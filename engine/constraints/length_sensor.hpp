#pragma once
// The string-length sensor (thesis 3.13): a string through guide points mapped into the body,
// like a cable without a pull point and without force. Row: delta = measure = L, H = dL/dx.
#include <vector>

#include "engine/constraints/constraints.hpp"

namespace tendril::length_sensor {

/// Maps the points and measures the rest length (InputError naming d.where).
void build(const Model& m, const SensorDef& d, const PointMapSettings& map, SensorModel& s);

/// The row at displacement u: measure and delta (both L) and the column of H^T (added to ht_col).
void evaluate(const Model& m, const SensorModel& s, const double* u, double& measure, double& delta, double* ht_col);

/// Appends its segments whose two points have met (index: the sensor's).
void closed_segments(const Model& m, const SensorModel& s, int index, const double* u, std::vector<ClosedSegment>& out);

}  // namespace tendril::length_sensor
