// Self-contact and contact between bodies (`contact: {self: true}`, docs/contact.md,
// engine/constraints/self_contact.hpp). References:
//   - central finite differences of the gap function: its gradient is +n on the node and -w_i n
//     on the nodes of the triangle it faces (1e-6);
//   - a second method: a body held fixed is a rigid obstacle, so a beam resting on a fixed pad
//     body equals the same beam on the analytic box of the pad's shape;
//   - superposition: a cantilever pushed by P onto a second one across a gap g0 shares the push,
//     F = (c_u P - g0) / (c_u + c_l), with c_u and c_l the two beams' compliances at the contact
//     measured on each beam alone;
//   - an independent signed distance (MeshObstacle over the deformed surface, pseudonormals): no
//     node of one body lies inside the other;
//   - bad input, and the rest shape's check.
// Two bodies that meet corner on corner, their meshes conforming, do not converge yet
// (docs/contact.md, "Self-contact").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/constraints/mesh_obstacle.hpp"
#include "engine/constraints/self_contact.hpp"
#include "engine/error.hpp"
#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/output/write_msh.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/scene_fixture.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

using Solved = test::Solved<ConstrainedResult>;

Solved solve(const std::string& tag, const std::string& text) { return test::solve_constrained_text(tag, text); }

std::string beam_mesh() { return test::source_path("scenes/beam/beam.msh"); }

// A box mesh written as Gmsh 2.2 in the test's folder: [origin, origin + size], cells per axis.
std::string box_file(const std::string& tag, const std::array<double, 3>& size, const std::array<int, 3>& cells,
                     const std::array<double, 3>& origin) {
  const std::string path = (test::temp_dir(tag) / "box.msh").string();
  write_msh22(path, box_mesh(size, cells, origin));
  return path;
}

const char* kSolver = "solver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}\n";

// The pad under the beam's tip: x in [0.0995, 0.1105], y in [-0.01, 0.02], z in [-0.01 - g, -g].
constexpr double kPadGap = 1e-5;

std::string beam_on_pad_text(const std::string& pad) {
  return "units: SI\nbodies:\n  - {name: beam, mesh: " + beam_mesh() + "}\n  - {name: pad, mesh: " + pad +
         "}\nmaterial: {youngModulus: 5.0e7, poissonRatio: 0.45, massDensity: 1100}\ngravity: [0, 0, -9.81]\n"
         "fixed:\n  - box: [-0.001, -0.001, -0.001, 0.0001, 0.011, 0.011]\n  - box: [0.099, -0.011, -0.011, 0.111, 0.021, -0.000009]\n"
         "contact: {self: true, distance: 0.002}\ntask: static\n" + kSolver;
}

std::string beam_on_box_text() {
  char box[200];
  std::snprintf(box, sizeof box, "obstacles:\n  - {name: pad, type: box, center: [0.105, 0.005, %.17g], size: [0.011, 0.03, 0.01]}\n",
                -0.005 - kPadGap);
  return "units: SI\nmesh: " + beam_mesh() +
         "\nmaterial: {youngModulus: 5.0e7, poissonRatio: 0.45, massDensity: 1100}\ngravity: [0, 0, -9.81]\n"
         "fixed:\n  - box: [-0.001, -0.001, -0.001, 0.0001, 0.011, 0.011]\n" + box +
         "contact: {distance: 0.002}\ntask: static\n" + kSolver;
}

// Two equal cantilevers clamped at x = 0: `upper` (the beam) and, with `lower`, a copy of it g0
// below; the upper tip pushed down by P (weightless, E 50 MPa: small deflections).
std::string two_beams_text(bool lower, double g0, double p) {
  char text[900];
  std::snprintf(text, sizeof text,
                "units: SI\nbodies:\n  - {name: upper, mesh: %s}\n%s"
                "material: {youngModulus: 5.0e7, poissonRatio: 0.3, massDensity: 1100}\ngravity: [0, 0, 0]\n"
                "fixed:\n  - box: [-0.001, -0.03, -0.03, 0.0001, 0.03, 0.03]\n"
                "loads:\n  - {box: [0.0999, -0.001, 0.0099, 0.1001, 0.011, 0.0101], force: [0, 0, %.17g]}\n"
                "contact: {self: true, distance: 0.001}\ntask: static\n",
                beam_mesh().c_str(),
                lower ? ("  - {name: lower, mesh: " + beam_mesh() + ", transform: {translation: [0, 0, " +
                         std::to_string(-0.01 - g0) + "]}}\n")
                            .c_str()
                      : "",
                -p);
  return std::string(text) + kSolver;
}

// Two cantilevers of the beam mesh: `upper` clamped at x = 0 and pushed down by P at its tip
// (x = 0.1), and `lower` 0.5 mm below it, moved 10 mm along x and half a cell along y (so that
// the upper tip's edge presses inside the lower's top face, off its nodes), clamped at x = 0.01.
// Weightless, E 50 MPa: small deflections. Either beam may be left out.
std::string cantilevers_text(bool upper, bool lower, const std::string& loads) {
  std::string t = "units: SI\nbodies:\n";
  if (upper) t += "  - {name: upper, mesh: " + beam_mesh() + "}\n";
  if (lower) t += "  - {name: lower, mesh: " + beam_mesh() + ", transform: {translation: [0.01, 0.00125, -0.0105]}}\n";
  t += "material: {youngModulus: 5.0e7, poissonRatio: 0.3, massDensity: 1100}\ngravity: [0, 0, 0]\nfixed:\n";
  if (upper) t += "  - box: [-0.001, -0.03, -0.001, 0.0001, 0.03, 0.03]\n";
  if (lower) t += "  - box: [0.0099, -0.03, -0.03, 0.0101, 0.03, -0.0004]\n";
  t += "loads:\n" + loads + (upper && lower ? "contact: {self: true, distance: 0.0002}\n" : "") + "task: static\n" + kSolver;
  return t;
}

const char* kPushUpper = "  - {box: [0.0999, -0.001, 0.0099, 0.1001, 0.011, 0.0101], force: [0, 0, -0.25]}\n";
const char* kPushLower = "  - {box: [0.0999, -0.001, -0.0006, 0.1001, 0.012, -0.0004], force: [0, 0, -0.1]}\n";

// The mean z displacement of `body`'s nodes at world x = 0.1 and, with `z`, at that rest height.
double mean_dz(const Model& m, const State& st, int body, double z = NAN) {
  double s = 0;
  int k = 0;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    if (std::abs(m.rest[3 * n] - 0.1) < 1e-9 && (m.node_body.empty() || m.node_body[n] == body) &&
        (std::isnan(z) || std::abs(m.rest[3 * n + 2] - z) < 1e-9))
      s += st.u[3 * n + 2], ++k;
  return s / k;
}

const SelfSurface& self_surface(const Model& m) {
  for (const auto& o : m.constraints.contact.obstacles)
    if (o.self) return *o.self;
  throw std::logic_error("no self-contact");
}

// The deformed boundary of `body` as a rigid obstacle (MeshObstacle: its own BVH and
// pseudonormals), for an independent signed distance.
std::unique_ptr<MeshObstacle> deformed_body(const Model& m, const State& st, int body) {
  std::vector<double> x(m.rest.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = m.rest[i] + st.u[i];
  std::vector<int32_t> tris;
  const auto& all = self_surface(m).triangles();
  for (std::size_t t = 0; t < all.size(); t += 3)
    if (m.node_body[all[t]] == body) tris.insert(tris.end(), {all[t], all[t + 1], all[t + 2]});
  return std::make_unique<MeshObstacle>(x, tris);
}

}  // namespace

// The gap of a node facing a triangle, perturbed DOF by DOF: its gradient is +n on the node and
// -w_i n on the triangle's three nodes, zero elsewhere (central differences, 1e-6 of |n| = 1),
// on the two beams bent towards each other (the lower one moved sideways, off the upper one's
// corners) so that the pairs meet faces, edges and vertices.
TEST(SelfContact, GapGradientEqualsFiniteDifferences) {
  const auto dir = test::temp_dir("self-fd");
  const SceneDef s = load_scene(test::write_text(dir / "s.yaml", two_beams_text(true, 0.0005, 1.0)));
  const auto m = build_model(s);
  const SelfSurface& surf = self_surface(*m);
  // a smooth displacement: the upper beam sags onto the lower one and twists a little
  std::vector<double> u(m->rest.size(), 0.0);
  for (int32_t n = 0; n < m->n_nodes; ++n) {
    const double x = m->rest[3 * n], y = m->rest[3 * n + 1];
    const double bend = (m->node_body[n] == 0 ? -1.0 : 0.3) * 0.0004 * (x / 0.1) * (x / 0.1);
    u[3 * n + 2] = bend + 0.0001 * (y - 0.005) * x / 0.1;
    u[3 * n] = 0.00003 * std::sin(200 * y);
    if (m->node_body[n] == 1) u[3 * n] -= 0.00037, u[3 * n + 1] = 0.0003;  // off the upper beam's grid lines and corners
  }
  SelfFrames cache;
  int checked = 0, faces = 0, others = 0, compared = 0;
  double worst = 0;
  const double h = 1e-8;
  for (int32_t n : m->constraints.contact.candidates) {
    const SelfHit hit = surf.query(surf.frame(cache, u.data()), n);
    // (at a distance of 0 from an edge or a vertex the gap has a kink, and its curvature 1 / d
    // makes central differences err by (h / d)^2 near it: pairs closer than 20 um are left out)
    if (!(hit.gap < 0.0008) || hit.tri < 0 || std::abs(hit.gap) < 2e-5) continue;
    const bool face = hit.w[0] > 1e-6 && hit.w[1] > 1e-6 && hit.w[2] > 1e-6;  // else on an edge or at a vertex
    if ((face ? faces : others) == 20) continue;  // 20 of each kind
    // the derivative along every DOF of the four nodes, and of one node elsewhere
    const int32_t nodes[5] = {n, hit.v[0], hit.v[1], hit.v[2], (n + 37) % m->n_nodes};
    for (int i = 0; i < 5; ++i) {
      if (i == 4 && (nodes[4] == hit.v[0] || nodes[4] == hit.v[1] || nodes[4] == hit.v[2] || nodes[4] == n)) continue;
      for (int a = 0; a < 3; ++a) {
        std::vector<double> up = u, down = u;
        up[3 * nodes[i] + a] += h;
        down[3 * nodes[i] + a] -= h;
        const SelfHit hp = surf.query(surf.frame(cache, up.data()), n), hm = surf.query(surf.frame(cache, down.data()), n);
        if (hp.tri != hit.tri || hm.tri != hit.tri) continue;  // the nearest triangle changed: a kink
        ++compared;
        const double fd = (hp.gap - hm.gap) / (2 * h);
        const double exact = i == 0 ? hit.grad[a] : i < 4 ? -hit.w[i - 1] * hit.grad[a] : 0.0;
        worst = std::max(worst, std::abs(fd - exact));
      }
    }
    ++checked;
    (face ? faces : others) += 1;
  }
  EXPECT_EQ(faces, 20);
  EXPECT_EQ(others, 20);
  EXPECT_EQ(checked, 40);
  EXPECT_GT(compared, 500);  // of at most 40 x 15 derivatives (a changed nearest triangle skips one)
  EXPECT_LT(worst, 1e-6);
}

// A body whose every node is fixed is a rigid obstacle: the beam sagging onto a fixed pad body
// (a box mesh of 4 x 12 x 4 cells) takes the same displacements, node for node, and the pad the
// same force, as the beam on the analytic box of the pad's shape.
TEST(SelfContact, FixedBodyIsTheRigidObstacleOfItsShape) {
  const std::string pad = box_file("self-pad-mesh", {0.011, 0.03, 0.01}, {4, 12, 4}, {0.0995, -0.01, -0.01 - kPadGap});
  const Solved two = solve("self-pad", beam_on_pad_text(pad));
  ASSERT_TRUE(two.r.converged) << two.r.status;
  const Solved one = solve("self-pad-box", beam_on_box_text());
  ASSERT_TRUE(one.r.converged) << one.r.status;
  const int32_t n = one.m->n_nodes;
  double worst = 0, size = 0;
  for (int32_t i = 0; i < 3 * n; ++i) {
    worst = std::max(worst, std::abs(two.st.u[i] - one.st.u[i]));
    size = std::max(size, std::abs(one.st.u[i]));
  }
  EXPECT_LT(worst, 1e-7 * size) << "size " << size;
  // the same nodes touch
  auto touching = [](const State& st) {
    std::vector<int32_t> v;
    for (int j = 0; j < st.contact.n_assigned; ++j)
      if (st.contact.lambda[std::size_t(j)] > 0) v.push_back(st.contact.node[std::size_t(j)]);
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(touching(two.st), touching(one.st));
  const auto& f2 = two.r.samples.back(), &f1 = one.r.samples.back();
  ASSERT_EQ(f2.contact_force.size(), 1u);  // the self entry
  EXPECT_GT(f1.contact_touching[0], 0);
  EXPECT_EQ(f2.contact_touching[0], f1.contact_touching[0]);
  EXPECT_GT(f1.contact_force[0][2], 0);
  EXPECT_NEAR(f2.contact_force[0][2], f1.contact_force[0][2], 1e-7 * f1.contact_force[0][2]);
  EXPECT_GE(f2.contact_gap, -two.m->constraints.contact.tolerance);
}

// The upper cantilever pushed by P onto the lower one across g0 = 0.5 mm: they share the push as
// superposition says, F = (c_u P - g0) / (c_u + c_l), c_u the upper tip's compliance and c_l the
// lower's at the contact (x = 0.1, its top face), each measured alone. Measured 0.07% off; the
// tips move as c_u (P - F) and c_l F (0.2%); 1% asked: the contact acts on the upper tip's
// bottom edge, the push on its top. No node of either beam lies inside the other's deformed
// surface (an independent signed distance), and they do touch.
TEST(SelfContact, TwoCantileversShareAPushAsSuperpositionSays) {
  const double p = 0.25, pl = 0.1, g0 = 0.0005;
  const Solved upper = solve("self-two-upper", cantilevers_text(true, false, kPushUpper));
  ASSERT_TRUE(upper.r.converged) << upper.r.status;
  const Solved lower = solve("self-two-lower", cantilevers_text(false, true, kPushLower));
  ASSERT_TRUE(lower.r.converged) << lower.r.status;
  const double cu = -mean_dz(*upper.m, upper.st, 0) / p, cl = -mean_dz(*lower.m, lower.st, 0, -0.0005) / pl;
  ASSERT_GT(cu * p, 1.5 * g0);  // the push closes the gap with room to spare
  const double f = (cu * p - g0) / (cu + cl);
  const Solved two = solve("self-two", cantilevers_text(true, true, kPushUpper));
  ASSERT_TRUE(two.r.converged) << two.r.status;
  const auto& s = two.r.samples.back();
  ASSERT_EQ(s.contact_body_force.size(), 2u);  // 2 bodies x the self entry
  EXPECT_GT(s.contact_touching[0], 0);
  // each body's net contact force (its nodes' pushes and its triangles' reactions): F up on the
  // upper beam, F down on the lower one, and they cancel
  EXPECT_NEAR(s.contact_body_force[0][2], f, 0.01 * f);
  EXPECT_NEAR(s.contact_body_force[1][2], -f, 0.01 * f);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.contact_body_force[0][k] + s.contact_body_force[1][k], 0, 1e-9 * f);
  EXPECT_NEAR(-mean_dz(*two.m, two.st, 0), cu * (p - f), 0.01 * cu * (p - f));
  EXPECT_NEAR(-mean_dz(*two.m, two.st, 1, -0.0005), cl * f, 0.01 * cl * f);
  const double tol = two.m->constraints.contact.tolerance;
  EXPECT_GE(s.contact_gap, -tol);
  for (int b = 0; b < 2; ++b) {
    const auto other = deformed_body(*two.m, two.st, 1 - b);
    double least = INFINITY;
    for (int32_t n : two.m->constraints.contact.candidates) {
      if (two.m->node_body[n] != b) continue;
      const double x[3] = {two.m->rest[3 * n] + two.st.u[3 * n], two.m->rest[3 * n + 1] + two.st.u[3 * n + 1],
                           two.m->rest[3 * n + 2] + two.st.u[3 * n + 2]};
      double g[3];
      least = std::min(least, other->signed_distance(x, g));
    }
    EXPECT_GE(least, -tol) << "body " << b;
    if (b == 0) {
      EXPECT_LT(least, 1e-6 * g0) << "the upper beam does not touch";
    }
  }
}

// What is refused, naming the field.
TEST(SelfContact, BadInputNamesTheField) {
  auto err = [](const std::string& text) {
    try {
      const auto dir = test::temp_dir("self-bad");
      build_model(load_scene(test::write_text(dir / "s.yaml", text)));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string base = two_beams_text(true, 0.0005, 1.0);
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  const std::string self = "contact: {self: true, distance: 0.001}";
  EXPECT_NE(err(with(self, "contact: {self: {exclusion: 0.0005}, distance: 0.001}")).find("exclusion (0.0005) must exceed contact.distance"),
            std::string::npos);
  EXPECT_NE(err(with(self, "contact: {self: {clearance: -1}}")).find("contact.self.clearance"), std::string::npos);
  EXPECT_NE(err(with(self, "contact: {self: {gap: 1}}")).find("gap"), std::string::npos);
  EXPECT_NE(err(with(self, "contact: {self: maybe}")).find("contact.self"), std::string::npos);
  // the lower beam moved up into the upper one
  EXPECT_NE(err(with("translation: [0, 0, -0.010500]", "translation: [0, 0, -0.009]")).find("the rest shape already touches itself"),
            std::string::npos);
  EXPECT_NE(err(with(self, "contact: {self: true}\nobstacles:\n  - {name: self, type: plane, point: [0, 0, -1], normal: [0, 0, 1]}"))
                .find("the name 'self' is contact.self's"),
            std::string::npos);
  EXPECT_NE(err(with(self, "contact: {distance: 0.001}")).find("contact options need obstacles or self: true"), std::string::npos);
}
