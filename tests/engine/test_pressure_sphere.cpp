// Hollow sphere under internal pressure (Lame's thick-walled sphere): the volume compliance
// dV/dp of the cavity converges to the analytic value under mesh refinement.
#include <gtest/gtest.h>
#include <gmsh.h>

#include <cmath>
#include <fstream>
#include <map>
#include <algorithm>
#include <optional>
#include <set>

#include "engine/mesh_io/mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "kernels/material.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

// A hollow sphere a < r < b meshed by gmsh at characteristic length h.
TetMesh hollow_sphere(double a, double b, double h) {
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("sphere");
  const int outer = gmsh::model::occ::addSphere(0, 0, 0, b);
  const int inner = gmsh::model::occ::addSphere(0, 0, 0, a);
  std::vector<std::pair<int, int>> out;
  std::vector<std::vector<std::pair<int, int>>> map;
  gmsh::model::occ::cut({{3, outer}}, {{3, inner}}, out, map);
  gmsh::model::occ::synchronize();
  gmsh::option::setNumber("Mesh.CharacteristicLengthMax", h);
  gmsh::option::setNumber("Mesh.CharacteristicLengthMin", h);
  gmsh::model::mesh::generate(3);
  std::vector<std::size_t> tags;
  std::vector<double> coords, param;
  gmsh::model::mesh::getNodes(tags, coords, param);
  std::map<std::size_t, int32_t> index;
  TetMesh m;
  for (std::size_t i = 0; i < tags.size(); ++i) {
    index[tags[i]] = int32_t(i);
    m.nodes.insert(m.nodes.end(), coords.begin() + 3 * i, coords.begin() + 3 * i + 3);
  }
  std::vector<std::size_t> el, nodes;
  gmsh::model::mesh::getElementsByType(4, el, nodes);
  for (std::size_t t : nodes) m.tets.push_back(index.at(t));
  m.region.assign(el.size(), 0);
  m.source = "gmsh hollow sphere";
  gmsh::finalize();
  return m;
}

// The boundary faces of the tetrahedra that lie on the inner sphere, as an ASCII STL.
void write_inner_surface(const TetMesh& m, double r_mid, const std::string& path) {
  std::map<std::array<int32_t, 3>, std::pair<int, std::array<int32_t, 3>>> faces;
  static const int f[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (std::size_t e = 0; e < m.n_tets(); ++e)
    for (const auto& fi : f) {
      std::array<int32_t, 3> tri{m.tets[4 * e + fi[0]], m.tets[4 * e + fi[1]], m.tets[4 * e + fi[2]]};
      std::array<int32_t, 3> key = tri;
      std::sort(key.begin(), key.end());
      auto& entry = faces[key];
      ++entry.first;
      entry.second = tri;
    }
  std::ofstream out(path);
  out.precision(17);
  out << "solid inner\n";
  for (const auto& [key, entry] : faces) {
    if (entry.first != 1) continue;
    double r = 0;
    for (int32_t n : key) r += std::sqrt(m.nodes[3 * n] * m.nodes[3 * n] + m.nodes[3 * n + 1] * m.nodes[3 * n + 1] +
                                         m.nodes[3 * n + 2] * m.nodes[3 * n + 2]) / 3;
    if (r > r_mid) continue;
    out << "facet normal 0 0 0\nouter loop\n";
    for (int32_t n : entry.second) out << "vertex " << m.nodes[3 * n] << " " << m.nodes[3 * n + 1] << " " << m.nodes[3 * n + 2] << "\n";
    out << "endloop\nendfacet\n";
  }
  out << "endsolid inner\n";
}

int nearest_node(const TetMesh& m, double x, double y, double z) {
  int best = 0;
  double d = INFINITY;
  for (std::size_t n = 0; n < m.n_nodes(); ++n) {
    const double dd = std::pow(m.nodes[3 * n] - x, 2) + std::pow(m.nodes[3 * n + 1] - y, 2) + std::pow(m.nodes[3 * n + 2] - z, 2);
    if (dd < d) d = dd, best = int(n);
  }
  return best;
}

// The hollow sphere a = 1 < r < b = 2 meshed at h, held against rigid motion by three nodes, with
// its inner surface as a pressure-controlled cavity (no trajectory yet), of the material `law`
// (hyperelastic) or, without one, the linear material (E 1, nu 0.3, linear formulation).
struct Sphere {
  TetMesh mesh;
  SceneDef scene;
};
Sphere sphere_scene(double h, const std::optional<kernels::HyperLaw>& law) {
  const double a = 1, b = 2;
  Sphere sp;
  sp.mesh = hollow_sphere(a, b, h);
  const auto dir = test::temp_dir("sphere");
  write_inner_surface(sp.mesh, 0.5 * (a + b), (dir / "inner.stl").string());
  SceneDef& s = sp.scene;
  s.path = "sphere (test)";
  s.material.young = 1;
  s.material.poisson = 0.3;
  s.material.hyper = law;
  s.formulation = law ? Formulation::Corotational : Formulation::Linear;
  s.task = TaskKind::Forward;
  auto hold = [&](int node, std::array<bool, 3> axes) {
    FixedDef f;
    f.select.kind = Selector::Kind::Nodes;
    f.select.nodes = {node};
    f.select.where = "support";
    f.axes = axes;
    s.fixed.push_back(f);
  };
  hold(nearest_node(sp.mesh, b, 0, 0), {true, true, true});
  hold(nearest_node(sp.mesh, 0, b, 0), {true, false, true});
  hold(nearest_node(sp.mesh, 0, 0, b), {true, false, false});
  ActuatorDef cavity;
  cavity.name = "cavity";
  cavity.type = ActuatorType::Cavity;
  cavity.surface_path = (dir / "inner.stl").string();
  cavity.value_type = ValueType::Force;
  s.actuators.push_back(cavity);
  return sp;
}

// The cavity's volume growth of the hollow sphere under pressure p, ramped in `steps` goals.
double volume_growth(double h, double p, const std::optional<kernels::HyperLaw>& law, int steps) {
  Sphere sp = sphere_scene(h, law);
  for (int k = 1; k <= steps; ++k) sp.scene.actuators[0].trajectory.push_back(p * k / steps);
  auto model = build_model(sp.scene, sp.mesh);
  State st = model->make_state();
  const ConstrainedResult r = solve_constrained(*model, st, sp.scene.task_spec());
  EXPECT_TRUE(r.converged) << r.status;
  return r.samples.back().delta[0];
}

// dV/dp of the linear material (E 1, nu 0.3) at a small pressure.
double volume_compliance(double h) {
  const double p = 1e-4;
  return volume_growth(h, p, std::nullopt, 1) / p;
}

// The radial problem of the hollow sphere A < R < B for an isotropic hyperelastic law, solved as an
// ODE: r(R) with stretches l_r = r', l_t = r / R; nominal stresses P_r = dW/dl_r, P_t = dW/dl_t
// (from the law's principal derivatives); equilibrium dP_r/dR + 2 (P_r - P_t) / R = 0, i.e.
// W_rr r'' = -W_rt (r'/R - r/R^2) - 2 (P_r - P_t) / R (W_rt: the derivative of P_r in l_t, which is
// both the second and the third stretch); P_r(B) = 0 and, with the pressure p on the
// deformed inner surface, P_r(A) = -p l_t(A)^2. Shooting on r'(A) (bisection), RK4 in 4000 steps.
// Returns the cavity's volume growth 4 pi / 3 (r(A)^3 - A^3).
// P_r(B) of the radial solution that starts from the inner radius r0 under the pressure p: zero
// at the answer (it grows with r0 at a fixed p).
double outer_traction(const kernels::HyperLaw& law, double p, double r0, double ra, double rb, int n = 4000) {
  auto derivs = [&](double l_r, double l_t, double& pr, double& pt, double& wrr, double& wrt) {
    const kernels::PrincipalDerivatives d = kernels::principal_derivatives(law, Eigen::Vector3d(l_r, l_t, l_t));
    pr = d.d(0), pt = d.d(1), wrr = d.h(0, 0), wrt = d.h(0, 1) + d.h(0, 2);  // l_t is both l_2 and l_3
  };
  // r'(A) chosen so that P_r(A) = -p l_t^2: solve for l_r
  const double lt = r0 / ra;
  double lo = 0.05, hi = 5;  // P_r increases with l_r
  for (int it = 0; it < 200; ++it) {
    const double lr = 0.5 * (lo + hi);
    double pr, pt, wrr, wrt;
    derivs(lr, lt, pr, pt, wrr, wrt);
    (pr > -p * lt * lt ? hi : lo) = lr;
  }
  double r = r0, v = 0.5 * (lo + hi);
  const double hstep = (rb - ra) / n;
  auto rhs = [&](double rr, double r_, double v_, double& dr, double& dv) {
    double pr, pt, wrr, wrt;
    derivs(v_, r_ / rr, pr, pt, wrr, wrt);
    dr = v_;
    dv = (-wrt * (v_ / rr - r_ / (rr * rr)) - 2 * (pr - pt) / rr) / wrr;
  };
  for (int k = 0; k < n; ++k) {
    const double rr = ra + k * hstep;
    double k1r, k1v, k2r, k2v, k3r, k3v, k4r, k4v;
    rhs(rr, r, v, k1r, k1v);
    rhs(rr + hstep / 2, r + hstep / 2 * k1r, v + hstep / 2 * k1v, k2r, k2v);
    rhs(rr + hstep / 2, r + hstep / 2 * k2r, v + hstep / 2 * k2v, k3r, k3v);
    rhs(rr + hstep, r + hstep * k3r, v + hstep * k3v, k4r, k4v);
    r += hstep / 6 * (k1r + 2 * k2r + 2 * k3r + k4r);
    v += hstep / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  double pr, pt, wrr, wrt;
  derivs(v, r / rb, pr, pt, wrr, wrt);
  return pr;
}

// The radial problem of the hollow sphere A < R < B for an isotropic hyperelastic law, solved as an
// ODE: r(R) with stretches l_r = r', l_t = r / R; nominal stresses P_r = dW/dl_r, P_t = dW/dl_t
// (from the law's principal derivatives); equilibrium dP_r/dR + 2 (P_r - P_t) / R = 0, i.e.
// W_rr r'' = -W_rt (r'/R - r/R^2) - 2 (P_r - P_t) / R (W_rt: the derivative of P_r in l_t, which is
// both the second and the third stretch); P_r(B) = 0 and, with the pressure p on the
// deformed inner surface, P_r(A) = -p l_t(A)^2. Shooting on r'(A) (bisection), RK4 in 4000 steps.
// Returns the cavity's volume growth 4 pi / 3 (r(A)^3 - A^3).
double radial_volume_growth(const kernels::HyperLaw& law, double p, double ra, double rb) {
  double lo = ra, hi = 3 * ra;  // P_r(B) grows with the inner radius
  for (int it = 0; it < 80; ++it) {
    const double mid = 0.5 * (lo + hi);
    (outer_traction(law, p, mid, ra, rb) > 0 ? hi : lo) = mid;
  }
  const double r0 = 0.5 * (lo + hi);
  return 4 * M_PI / 3 * (r0 * r0 * r0 - ra * ra * ra);
}

// The pressure that holds the inner radius at r0 (P_r(B) falls as p grows at a fixed r0), and its
// largest value over r0: the limit pressure of the radial solution (golden-section search to 1e-3
// in r0, where p is flat; RK4 in 400 steps, bisections to 5e-9).
double radial_pressure(const kernels::HyperLaw& law, double r0, double ra, double rb) {
  double lo = 0, hi = 5;
  for (int it = 0; it < 30; ++it) {
    const double mid = 0.5 * (lo + hi);
    (outer_traction(law, mid, r0, ra, rb, 400) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
double radial_limit_pressure(const kernels::HyperLaw& law, double ra, double rb) {
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double a = 1.01 * ra, b = 3 * ra;
  for (int it = 0; it < 16; ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (radial_pressure(law, x1, ra, rb) > radial_pressure(law, x2, ra, rb))
      b = x2;
    else
      a = x1;
  }
  return radial_pressure(law, 0.5 * (a + b), ra, rb);
}

}  // namespace

// Reference: the radial ODE above (independent of the mesh, the assembly and the cavity's follower
// load) for a compressible Neo-Hooke (mu 1, K 10 mu) inflated at p = 0.4 mu: the inner radius grows
// by about 15% (half the limit pressure of the incompressible sphere, near 0.86 mu). Under refinement (h = 0.3, 0.21, 0.15) the FE volume growth approaches it, and
// Richardson extrapolation of the last two with the observed order lands within 1.5%. The
// incompressible closed form p = 2 mu [1/l_b + 1/(4 l_b^4) - 1/l_a - 1/(4 l_a^4)] (l = r / R at the
// inner and outer radius) gives a smaller growth, as it must (a compressible wall is softer; the
// ODE's growth is above it and within 15% of it). Measured: 1.576, 1.855, 2.080 against 2.3315
// (incompressible 2.2427).
TEST(PressureSphere, NeoHookeInflationConvergesToTheRadialSolution) {
  kernels::HyperLaw nh;
  nh.c10 = 0.5;            // mu = 1
  nh.inv_d[0] = 10.0 / 2;  // K = 10
  const double p = 0.4;
  const double ode = radial_volume_growth(nh, p, 1, 2);
  std::vector<double> fe;
  for (double h : {0.3, 0.21, 0.15}) fe.push_back(volume_growth(h, p, nh, 2));
  std::printf("volume growth: %.6g %.6g %.6g, radial ODE %.6g\n", fe[0], fe[1], fe[2], ode);
  const double e1 = std::abs(fe[1] - ode), e2 = std::abs(fe[2] - ode);
  EXPECT_LT(e2, e1);
  const double order = std::log(e1 / e2) / std::log(0.21 / 0.15);
  const double extrapolated = fe[2] + (fe[2] - fe[1]) / (std::pow(0.21 / 0.15, std::max(order, 0.5)) - 1);
  RecordProperty("observed_order", std::to_string(order));
  EXPECT_NEAR(extrapolated / ode, 1.0, 0.015);
  // the incompressible closed form at the same pressure: solve p(l_a) by bisection
  auto p_incompressible = [](double la) {
    const double lb = std::cbrt((std::pow(2.0, 3) + std::pow(la, 3) - 1) / std::pow(2.0, 3));
    return 2 * (1 / lb + 1 / (4 * std::pow(lb, 4)) - 1 / la - 1 / (4 * std::pow(la, 4)));
  };
  double lo = 1, hi = 2;
  for (int it = 0; it < 100; ++it) (p_incompressible(0.5 * (lo + hi)) > p ? hi : lo) = 0.5 * (lo + hi);
  const double la = 0.5 * (lo + hi), closed = 4 * M_PI / 3 * (la * la * la - 1);
  EXPECT_GT(ode, closed);
  EXPECT_LT(ode, 1.15 * closed);
}

// Reference: Lame. u(a) = p a^3 / (E (b^3 - a^3)) [(1 - 2 nu) a + (1 + nu) b^3 / (2 a^2)],
// dV/dp = 4 pi a^2 u(a) / p. Linear tetrahedra are too stiff, so dV/dp rises towards Lame
// under refinement (h = 0.3, 0.21, 0.15); the finest is within 5%, and Richardson
// extrapolation of the last two with the observed order lands within 1%.
TEST(PressureSphere, VolumeComplianceConvergesToLame) {
  const double a = 1, b = 2, young = 1, nu = 0.3;
  const double ua = a * a * a / (young * (b * b * b - a * a * a)) * ((1 - 2 * nu) * a + (1 + nu) * b * b * b / (2 * a * a));
  const double lame = 4 * M_PI * a * a * ua;
  std::vector<double> c;
  for (double h : {0.3, 0.21, 0.15}) c.push_back(volume_compliance(h));
  std::printf("dV/dp: %.6g %.6g %.6g, Lame %.6g\n", c[0], c[1], c[2], lame);
  const double e0 = std::abs(c[0] - lame), e1 = std::abs(c[1] - lame), e2 = std::abs(c[2] - lame);
  EXPECT_LT(e1, e0);
  EXPECT_LT(e2, e1);
  EXPECT_LT(e2, 0.05 * lame);
  const double order = std::log(e1 / e2) / std::log(0.21 / 0.15);
  const double extrapolated = c[2] + (c[2] - c[1]) / (std::pow(0.21 / 0.15, order) - 1);
  RecordProperty("observed_order", std::to_string(order));
  EXPECT_NEAR(extrapolated / lame, 1.0, 0.01);
}

// The limit pressure of the Neo-Hooke sphere (mu 1, K 10, b/a 2) meshed at h = 0.3, found by the
// next test under volume control; the test after it pressurizes the same mesh past it.
constexpr double kSphereLimitPressure = 0.912809;
kernels::HyperLaw sphere_neo_hooke() {
  kernels::HyperLaw nh;
  nh.c10 = 0.5;
  nh.inv_d[0] = 10.0 / 2;
  return nh;
}

// Volume control (the cavity's volumeGrowth imposed, the pressure its multiplier) passes through
// the pressure's peak: the discrete limit pressure. The radial ODE's limit pressure lies below it
// (linear tetrahedra are stiff; measured 0.766).
TEST(PressureSphere, NeoHookeLimitPressureByVolumeControl) {
  const kernels::HyperLaw nh = sphere_neo_hooke();
  // growths 5, 10, 15, 18, 19, 20, where the pressure flattens (measured: 0.9118, 0.9126, 0.9128
  // at 18, 19, 20; the incompressible sphere peaks at 21.4); beyond it the volume-controlled path
  // does not converge yet (the tangent turns indefinite: docs/nonlinear.md)
  Sphere vol = sphere_scene(0.3, nh);
  vol.scene.actuators[0].value_type = ValueType::Displacement;
  vol.scene.actuators[0].trajectory = {5, 10, 15, 18, 19, 20};
  auto mv = build_model(vol.scene, vol.mesh);
  State sv = mv->make_state();
  const ConstrainedResult rv = solve_constrained(*mv, sv, vol.scene.task_spec());
  ASSERT_TRUE(rv.converged) << rv.status;
  ASSERT_EQ(rv.samples.size(), 6u);
  // the vertex of the parabola through the last three samples: the pressure's peak
  const double p0 = rv.samples[3].lambda[0], p1 = rv.samples[4].lambda[0], p2 = rv.samples[5].lambda[0];
  ASSERT_LT(p2 - p1, 0.5 * (p1 - p0));  // flattening
  const double p_limit = p1 + 0.125 * (p2 - p0) * (p2 - p0) / (2 * p1 - p0 - p2);
  EXPECT_LT(p_limit - p2, 1e-3 * p2);
  EXPECT_NEAR(p_limit, kSphereLimitPressure, 1e-5);
  const double p_ode = radial_limit_pressure(nh, 1, 2);
  std::printf("limit pressure: volume control %.6g, radial ODE %.6g\n", p_limit, p_ode);
  EXPECT_GT(p_limit, p_ode);
  EXPECT_LT(p_limit, 1.3 * p_ode);
}

// The same sphere pressurized to 1.25 times that limit pressure: the pressure-controlled run stops
// where the pressure peaks and says so from the tangent (LDL^T inertia and the load path's current
// stiffness), within 1% of the volume-controlled peak. A run that stops for another reason (Newton
// capped at one iteration) is no limit point.
TEST(PressureSphere, NeoHookeLimitPointByInertia) {
  const kernels::HyperLaw nh = sphere_neo_hooke();
  const double p_limit = kSphereLimitPressure;
  auto pressurized = [&](double p, int max_iterations) {
    Sphere pre = sphere_scene(0.3, nh);
    pre.scene.actuators[0].value = p;
    pre.scene.solver.max_iterations = max_iterations;
    auto mp = build_model(pre.scene, pre.mesh);
    State sp = mp->make_state();
    const ConstrainedResult r = solve_constrained(*mp, sp, pre.scene.task_spec());
    EXPECT_TRUE(r.diverged) << r.status;
    EXPECT_TRUE(r.limit.checked) << r.status;
    return r;
  };
  const ConstrainedResult rp = pressurized(1.25 * p_limit, 12);  // failed increments near the peak stop early
  EXPECT_TRUE(rp.limit.limit_point) << rp.status;
  EXPECT_NE(rp.status.find("limit point at load fraction"), std::string::npos) << rp.status;
  EXPECT_NEAR(rp.limit.load_fraction * 1.25 * p_limit, p_limit, 0.01 * p_limit) << rp.status;
  std::printf("pressure control: %s (%d iterations)\n", rp.status.c_str(), rp.iterations);

  // a run that stops for want of iterations, well below the limit: not a limit point
  const ConstrainedResult rs = pressurized(0.5 * p_limit, 1);
  EXPECT_FALSE(rs.limit.limit_point) << rs.status;
  EXPECT_NE(rs.status.find("not a limit point"), std::string::npos) << rs.status;
}
