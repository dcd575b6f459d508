#pragma once
// Scene definitions built in code for the engine tests (no files needed).
#include <Eigen/Dense>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"
#include "engine/tasks/constrained_task.hpp"

namespace tendril::test {

/// A cantilever along x, clamped at x = 0: length l, square section h, cells (n, m, m).
inline SceneDef cantilever_scene(double l, double h, double young, double poisson) {
  SceneDef s;
  s.path = "cantilever (test)";
  s.material.young = young;
  s.material.poisson = poisson;
  FixedDef clamp;
  clamp.select.kind = Selector::Kind::Box;
  clamp.select.box = {-1e-9 * l, -h, -h, 1e-9 * l, 2 * h, 2 * h};
  clamp.select.where = "fixed[0]";
  s.fixed.push_back(clamp);
  return s;
}

/// Adds a uniform body load (force per volume q_vol in -z) as gravity on a density of 1.
inline void add_body_load(SceneDef& s, double force_per_volume) {
  s.material.mass_density = 1.0;
  s.gravity = {0, 0, -force_per_volume};
}

/// A body clamped on its x <= 0 face (E 100, nu 0.3), for meshes built in code.
inline SceneDef clamped_at_x0_scene(const std::string& path) {
  SceneDef s;
  s.path = path;
  s.material.young = 100;
  s.material.poisson = 0.3;
  FixedDef clamp;
  clamp.select.kind = Selector::Kind::Box;
  clamp.select.box = {-1, -1, -1, 1e-9, 2, 2};
  clamp.select.where = "fixed[0]";
  s.fixed.push_back(clamp);
  return s;
}

/// A constrained task run from rest, with the Model kept for inspection.
struct TaskRun {
  std::shared_ptr<const Model> model;
  ConstrainedResult result;
};
inline TaskRun run_task(const SceneDef& s) {
  TaskRun r;
  r.model = build_model(s);
  State st = r.model->make_state();
  r.result = solve_constrained(*r.model, st, s.task_spec());
  return r;
}

/// A forward or inverse scene solved from rest on a fresh State, with the factorizations it took.
struct Solved {
  ConstrainedResult result;
  int64_t factorizations = 0;
};
inline Solved solve_scene(const SceneDef& s) {
  auto model = build_model(s);
  State st = model->make_state();
  Solved r;
  r.result = solve_constrained(*model, st, s.task_spec());
  r.factorizations = st.refactorizations;
  return r;
}

/// One prescribed group per node: u = A X + b on the given nodes (replacing s.fixed).
inline void prescribe_affine(SceneDef& s, const TetMesh& mesh, const std::vector<int>& nodes, const Eigen::Matrix3d& a,
                             const Eigen::Vector3d& b) {
  s.fixed.clear();
  for (int n : nodes) {
    FixedDef f;
    f.select.kind = Selector::Kind::Nodes;
    f.select.nodes = {n};
    f.select.where = "affine";
    const Eigen::Vector3d x(mesh.nodes[3 * n], mesh.nodes[3 * n + 1], mesh.nodes[3 * n + 2]);
    const Eigen::Vector3d u = a * x + b;
    f.displacement = {u[0], u[1], u[2]};
    s.fixed.push_back(f);
  }
}

/// The symmetric tangent over the free DOFs as a dense matrix, from its upper-triangle values.
inline Eigen::MatrixXd dense_from_csc(const Model& m, const std::vector<double>& values) {
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(m.n_free, m.n_free);
  for (int32_t c = 0; c < m.n_free; ++c)
    for (int32_t p = m.pattern.colptr[c]; p < m.pattern.colptr[c + 1]; ++p) {
      k(m.pattern.rowind[p], c) = values[p];
      k(c, m.pattern.rowind[p]) = values[p];
    }
  return k;
}

/// Central differences (step h) of the internal forces over the free DOFs at displacement u:
/// column j is d F / d u_j (n_free x n_free), each probe on a fresh State (rotations recomputed).
inline Eigen::MatrixXd fd_force_jacobian(const Model& m, const std::vector<double>& u, double h = 1e-6) {
  Eigen::MatrixXd fd(m.n_free, m.n_free);
  State probe = m.make_state();
  for (int32_t j = 0; j < m.n_free; ++j) {
    Eigen::VectorXd fp(m.n_free), fm(m.n_free);
    for (int sign : {1, -1}) {
      probe.u = u;
      probe.u[m.free_dofs[j]] += sign * h;
      step::rotations(m, probe);
      step::internal_forces(m, probe, false, step::Balance::Static);
      Eigen::VectorXd& f = sign > 0 ? fp : fm;
      for (int32_t i = 0; i < m.n_free; ++i) f[i] = probe.force[m.free_dofs[i]];
    }
    fd.col(j) = (fp - fm) / (2 * h);
  }
  return fd;
}

}  // namespace tendril::test
