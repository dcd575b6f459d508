#include "engine/constraints/length_sensor.hpp"

#include "engine/constraints/path.hpp"
#include "engine/error.hpp"
#include "engine/model.hpp"
#include "kernels/constraint_geometry.hpp"

namespace tendril::length_sensor {

using constraint_path::kMaxPoints;

void build(const Model& m, const SensorDef& d, const PointMapSettings& map, SensorModel& s) {
  s.name = d.name;
  s.target = d.target;
  s.trajectory = d.trajectory;
  if (d.points.size() > kMaxPoints) throw InputError(d.where + ": too many sensor points (256 at most)");
  s.points = map_points(m, d.points, map.tolerance, d.where, map.rule);
  double buf[3 * kMaxPoints], grad[3 * kMaxPoints];
  const int k = constraint_path::gather(m, nullptr, s.points, nullptr, buf);
  s.segment_eps = segment_smoothing(buf, k);
  s.rest_length = kernels::polyline_length(buf, k, grad, s.segment_eps.data());
}

void evaluate(const Model& m, const SensorModel& s, const double* u, double& measure, double& delta, double* ht_col) {
  double buf[3 * kMaxPoints], grad[3 * kMaxPoints];
  const int k = constraint_path::gather(m, nullptr, s.points, u, buf);
  const double l = kernels::polyline_length(buf, k, grad, s.segment_eps.data());
  measure = delta = l;
  for (std::size_t j = 0; j < s.points.size(); ++j) constraint_path::scatter_gradient(m, s.points[j], grad + 3 * j, ht_col);
}

void closed_segments(const Model& m, const SensorModel& s, int index, const double* u, std::vector<ClosedSegment>& out) {
  constraint_path::closed_segments(m, true, index, nullptr, s.points, s.segment_eps, u, out);
}

}  // namespace tendril::length_sensor
