#include "engine/constraints/effector_point.hpp"

#include "engine/constraints/path.hpp"
#include "engine/model.hpp"

namespace tendril::effector_point {

void build(const Model& m, const EffectorDef& d, const PointMapSettings& map, EffectorModel& e) {
  e.name = d.name;
  e.position = d.point;
  e.goal = d.goal;
  e.use = d.use;
  e.trajectory = d.trajectory;
  e.payload = d.payload;
  e.point = map_points(m, {d.point}, map.tolerance, d.where, map.rule)[0];
}

void evaluate(const Model& m, const EffectorModel& e, const double* u, double* measure, double* delta, double* ht) {
  const std::size_t nf = std::size_t(m.n_free);
  const std::array<double, 3> x = mapped_position(m, e.point, u);
  for (int a = 0; a < 3; ++a) {
    delta[a] = measure[a] = x[a];
    const double g[3] = {double(a == 0), double(a == 1), double(a == 2)};
    constraint_path::scatter_gradient(m, e.point, g, ht + nf * a);
  }
}

}  // namespace tendril::effector_point
