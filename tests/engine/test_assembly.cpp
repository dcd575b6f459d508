// Assembly against an independent dense reference, thread-count independence, the
// matrix-free product against the assembled one.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Dense>
#include <random>

#include "engine/step/stages.hpp"
#include "engine_fixtures.hpp"
#include "kernels/assemble.hpp"
#include "kernels/tet_element.hpp"
#include "solvers/sparse.hpp"

using namespace tendril;

namespace {

std::shared_ptr<const Model> deformed_box_model(int n, SceneDef s = test::cantilever_scene(1, 0.5, 100, 0.3)) {
  return build_model(s, box_mesh({1, 0.5, 0.5}, {2 * n, n, n}));
}

void perturb(const Model& m, State& st, double amp, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-amp, amp);
  for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] += u(rng);
}

// Dense K over the free DOFs from per-element 12x12 blocks R K0 R^T summed element by element.
Eigen::MatrixXd dense_reference(const Model& m, const State& st) {
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(m.n_free, m.n_free);
  for (int32_t e = 0; e < m.n_tets; ++e) {
    const Eigen::Matrix3d r = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&st.rot[9 * e]);
    const Eigen::Matrix<double, 3, 4> rg = r * kernels::tet_gradients(&m.inv_dm[9 * e]);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) {
        const Eigen::Matrix3d b = kernels::tangent_block(rg.col(i), rg.col(j), m.volume[e], m.lambda[e], m.mu[e]);
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) {
            const int32_t ri = m.free_index[3 * m.tets[4 * e + i] + a], ci = m.free_index[3 * m.tets[4 * e + j] + c];
            if (ri >= 0 && ci >= 0) k(ri, ci) += b(a, c);
          }
      }
  }
  return k;
}

using test::dense_from_csc;

}  // namespace

// Reference: the dense sum of element blocks, accumulated independently of the pattern,
// the scatter map and the coloring. Tolerance: rounding of the summation order. The elastic
// tangent here; the consistent one is checked against finite differences below.
TEST(Assembly, TangentEqualsDenseElementSum) {
  SceneDef s = test::cantilever_scene(1, 0.5, 100, 0.3);
  s.solver.consistent_tangent = false;
  auto m = deformed_box_model(3, s);
  State st = m->make_state();
  perturb(*m, st, 0.05, 11);
  step::rotations(*m, st);
  step::internal_forces(*m, st, true, step::Balance::Static);
  const Eigen::MatrixXd ref = dense_reference(*m, st);
  EXPECT_LT((dense_from_csc(*m, st.values) - ref).norm(), 1e-12 * ref.norm());
}

// Reference: central finite differences (h = 1e-6) of the assembled internal forces over the free
// DOFs, at a strongly deformed state (displacements of 20% of the element size on a rotated
// cantilever): the consistent tangent (solver.tangent: consistent) with polar is their derivative
// (the Hessian of its energy), symmetric; the elastic tangent misses it by far more.
TEST(Assembly, ConsistentTangentMatchesFiniteDifferencesOfForces) {
  for (auto method : {kernels::RotationMethod::Polar}) {
    SceneDef s = test::cantilever_scene(1, 0.5, 100, 0.3);
    s.method = method;
    s.solver.consistent_tangent = true;
    auto m = deformed_box_model(2, s);
    ASSERT_TRUE(m->tangent.consistent && !m->tangent.project);
    State st = m->make_state();
    for (int32_t n = 0; n < m->n_nodes; ++n) {  // a bend: rotations of up to 0.6 rad along x
      const double x = m->rest[3 * n], z = m->rest[3 * n + 2], a = 0.6 * x;
      if (m->free_index[3 * n] < 0) continue;
      st.u[3 * n] = (x * std::cos(a) - z * std::sin(a)) - x;
      st.u[3 * n + 2] = (x * std::sin(a) + z * std::cos(a)) - z;
    }
    perturb(*m, st, 0.05, 21);
    step::rotations(*m, st);
    step::internal_forces(*m, st, true, step::Balance::Static);
    const Eigen::MatrixXd k = dense_from_csc(*m, st.values);
    const Eigen::MatrixXd fd = test::fd_force_jacobian(*m, st.u);
    const Eigen::MatrixXd sym = 0.5 * (fd + fd.transpose());
    EXPECT_LT((fd - k).norm(), 1e-6 * k.norm()) << "method " << int(method);
    EXPECT_LT((fd - fd.transpose()).norm(), 1e-6 * k.norm());
    // the elastic tangent misses it by far more than the tolerance
    SceneDef se = s;
    se.solver.consistent_tangent = false;
    auto me = deformed_box_model(2, se);
    State ste = me->make_state();
    ste.u = st.u;
    step::rotations(*me, ste);
    step::internal_forces(*me, ste, true, step::Balance::Static);
    EXPECT_GT((sym - dense_from_csc(*me, ste.values)).norm(), 1e-2 * k.norm());
  }
}

// Invariant: linear formulation, F(x) = K0 (x - X) exactly on the free rows.
TEST(Assembly, LinearForcesAreTangentTimesDisplacement) {
  SceneDef s = test::cantilever_scene(1, 0.5, 100, 0.3);
  s.formulation = Formulation::Linear;
  auto m = deformed_box_model(3, s);
  State st = m->make_state();
  perturb(*m, st, 0.05, 12);
  step::internal_forces(*m, st, true, step::Balance::Static);
  const Eigen::MatrixXd k = dense_from_csc(*m, st.values);
  Eigen::VectorXd u(m->n_free), f(m->n_free);
  for (int32_t i = 0; i < m->n_free; ++i) {
    u[i] = st.u[m->free_dofs[i]];
    f[i] = st.force[m->free_dofs[i]];
  }
  EXPECT_LT((k * u - f).norm(), 1e-12 * f.norm());
}

// Invariant: results are bitwise identical whatever the thread count (the coloring fixes
// the order in which each entry is summed). The mesh is large enough to run in parallel.
TEST(Assembly, ThreadCountIndependent) {
  auto m = deformed_box_model(12);
  ASSERT_GT(m->n_tets, 4096);
  std::vector<double> f1, v1, f2, v2;
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    State st = m->make_state();
    perturb(*m, st, 0.03, 13);
    step::rotations(*m, st);
    step::internal_forces(*m, st, true, step::Balance::Static);
    (threads == 1 ? f1 : f2) = st.force;
    (threads == 1 ? v1 : v2) = st.values;
  }
  EXPECT_EQ(f1, f2);
  EXPECT_EQ(v1, v2);
}

// Reference: the assembled symmetric matrix product (upper triangle CSC, serial).
TEST(Assembly, MatrixFreeProductEqualsAssembled) {
  auto m = deformed_box_model(8);
  State st = m->make_state();
  perturb(*m, st, 0.05, 14);
  step::rotations(*m, st);
  step::internal_forces(*m, st, true, step::Balance::Static);
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> v(m->n_free), y_csc(m->n_free), full(3 * m->n_nodes, 0.0), y_full(3 * m->n_nodes);
  for (int32_t i = 0; i < m->n_free; ++i) full[m->free_dofs[i]] = v[i] = u(rng);
  solvers::sym_csc_multiply(solvers::SymCsc{&m->pattern, st.values.data()}, v.data(), y_csc.data());
  kernels::tangent_multiply(m->elements(), m->coloring, st.rot.data(), m->n_nodes, full.data(), y_full.data(),
                            st.u.data(), m->tangent);
  double err = 0, ref = 0;
  for (int32_t i = 0; i < m->n_free; ++i) {
    err += std::pow(y_full[m->free_dofs[i]] - y_csc[i], 2);
    ref += y_csc[i] * y_csc[i];
  }
  EXPECT_LT(std::sqrt(err), 1e-12 * std::sqrt(ref));
  // diagonal
  kernels::tangent_diagonal(m->elements(), m->coloring, st.rot.data(), m->n_nodes, y_full.data(), st.u.data(),
                            m->tangent);
  for (int32_t i = 0; i < m->n_free; ++i)
    EXPECT_NEAR(y_full[m->free_dofs[i]], st.values[m->diag_slot[i]], 1e-12 * std::abs(st.values[m->diag_slot[i]]));
}
