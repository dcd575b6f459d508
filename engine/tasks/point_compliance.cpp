#include "engine/tasks/point_compliance.hpp"

#include <Eigen/Dense>

#include "engine/constraints/constraints.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"

namespace tendril {

std::array<double, 9> point_compliance(const Model& m, State& st, const TaskSpec& task,
                                       const std::vector<int32_t>& nodes, const std::vector<double>& weights) {
  std::array<double, 9> out{};
  if (nodes.empty()) return out;
  step::rotations(m, st);
  step::tangent(m, st, step::Balance::Static);
  // the tangent of the equilibrium, load terms included (consistent tangent), made definite the way
  // the solves make it
  step::factorize_tangent(m, st, step::Balance::Static);
  const int nf = m.n_free;
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(nf, 3);
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      const int32_t f = m.free_index[3 * nodes[i] + a];
      if (f >= 0) t(f, a) += weights.empty() ? 1.0 / double(nodes.size()) : weights[i];
    }
  Eigen::MatrixXd z(nf, 3);
  st.factor->solve(t.data(), z.data(), 3);
  Eigen::Matrix3d c = t.transpose() * z;
  // unknown actuators (displacement control) keep their delta: the Schur complement on their rows
  const ConstraintSet& cs = m.constraints;
  std::vector<int> rows;
  for (int i = 0; i < cs.n_actuators(); ++i)
    if (step::actuator_is_unknown(m, i, task)) rows.push_back(cs.actuator_row(i));
  if (!rows.empty()) {
    evaluate_constraints(m, st.u.data(), st.delta.data(), st.measure.data(), st.ht.data());
    Eigen::Map<const Eigen::MatrixXd> ht_all(st.ht.data(), nf, cs.n_rows());
    Eigen::MatrixXd ht(nf, Eigen::Index(rows.size())), kh(nf, Eigen::Index(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) ht.col(Eigen::Index(r)) = ht_all.col(rows[r]);
    st.factor->solve(ht.data(), kh.data(), int(rows.size()));
    const Eigen::MatrixXd w = ht.transpose() * kh;  // W_uu
    const Eigen::MatrixXd hz = ht.transpose() * z;  // H_u K^-1 T
    c -= hz.transpose() * w.completeOrthogonalDecomposition().solve(hz);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[3 * i + j] = 0.5 * (c(i, j) + c(j, i));
  return out;
}

}  // namespace tendril
