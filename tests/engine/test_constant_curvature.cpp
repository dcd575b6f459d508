// The constant-curvature baseline (engine/control/constant_curvature.hpp, thesis 3.7.1.1)
// against independent references: the backbone arc integrated step by step (small rotations and
// translations composed), lengths of lines on a true arc, and the FEM of a beam bent uniformly
// by a cable along one side (a constant moment), where the model must hold, and bent by a side
// load at its tip, where it must not.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "engine/control/cc_baseline.hpp"
#include "engine/error.hpp"
#include "engine/control/constant_curvature.hpp"
#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Lines at distance d and angles sigma on an arc of backbone length ell, bent by theta towards phi.
std::array<double, 3> arc_lengths(double ell, double theta, double phi, const CcSection& s) {
  std::array<double, 3> l;
  for (int i = 0; i < 3; ++i) l[i] = ell - theta * s.d * std::cos(phi - s.sigma[i]);
  return l;
}

// The arc's end transform by composing n small steps: advance ell/n along the local z, turn
// theta/n about the axis perpendicular to the bending plane.
Eigen::Matrix4d integrated_arc(double ell, double theta, double phi, int n) {
  const Eigen::Vector3d axis(-std::sin(phi), std::cos(phi), 0);  // bending towards +phi
  Eigen::Matrix4d step = Eigen::Matrix4d::Identity();
  // one step: a chord of the small arc, then the small rotation (exact for an arc)
  const double a = theta / n, h = ell / n;
  const double chord = a > 0 ? 2 * (h / a) * std::sin(a / 2) : h;
  Eigen::Matrix3d half = Eigen::AngleAxisd(a / 2, axis).toRotationMatrix();
  step.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, axis).toRotationMatrix();
  step.topRightCorner<3, 1>() = half * Eigen::Vector3d(0, 0, chord);
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int k = 0; k < n; ++k) t = t * step;
  return t;
}

}  // namespace

// One section: the closed form equals the integrated arc (rotation and end point), for
// bends from nearly straight to a half turn, in every direction.
TEST(ConstantCurvature, SectionIsTheIntegratedArc) {
  const CcSection s{8.0, {0.3, 0.3 + 2 * kPi / 3, 0.3 + 4 * kPi / 3}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uphi(-kPi, kPi), utheta(1e-6, kPi), uell(50, 150);
  for (int k = 0; k < 50; ++k) {
    const double ell = uell(rng), theta = k == 0 ? 1e-9 : utheta(rng), phi = uphi(rng);
    const Eigen::Matrix4d cc = cc_section_transform(arc_lengths(ell, theta, phi, s), s);
    const Eigen::Matrix4d ref = integrated_arc(ell, theta, phi, 1000);
    EXPECT_LT((cc.topRightCorner<3, 1>() - ref.topRightCorner<3, 1>()).norm(), 1e-9 * ell) << k;
    EXPECT_LT((cc.topLeftCorner<3, 3>() - ref.topLeftCorner<3, 3>()).norm(), 1e-9) << k;
  }
  // straight: the tip at the mean length on the axis
  const Eigen::Matrix4d straight = cc_section_transform({100, 100, 100}, s);
  EXPECT_NEAR(straight(2, 3), 100, 1e-12);
  EXPECT_NEAR(std::hypot(straight(0, 3), straight(1, 3)), 0, 1e-12);
}

// Two sections: the chain equals the two integrated arcs composed.
TEST(ConstantCurvature, ChainComposesTheSections) {
  const std::vector<CcSection> secs = {{42, {0, 2 * kPi / 3, 4 * kPi / 3}}, {36.75, {0, 2 * kPi / 3, 4 * kPi / 3}}};
  const auto l1 = arc_lengths(103, 0.4, 0.5, secs[0]), l2 = arc_lengths(101, 0.7, -2.0, secs[1]);
  const std::array<double, 3> tip = cc_tip({l1, l2}, secs);
  const Eigen::Matrix4d ref = integrated_arc(103, 0.4, 0.5, 2000) * integrated_arc(101, 0.7, -2.0, 2000);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(tip[a], ref(a, 3), 1e-8);
}

namespace {

// A 10 x 10 x 100 mm beam clamped at z = 0, a cable along x = 3 (guides every 10 mm) pulling its
// tip, three length sensors along it at radius 4 and angles 90, 210, 330 degrees, the tip centre
// as effector; an optional side load on the tip.
std::string beam_text(double side_load) {
  std::string sensors;
  for (double deg : {90.0, 210.0, 330.0}) {
    const double c = 4 * std::cos(deg * kPi / 180), s = 4 * std::sin(deg * kPi / 180);
    sensors += "  - {name: s" + std::to_string(int(deg)) + ", points: [";
    for (int z = 0; z <= 100; z += 10)
      sensors += std::string(z ? ", " : "") + "[" + std::to_string(c) + ", " + std::to_string(s) + ", " + std::to_string(z) + "]";
    sensors += "]}\n";
  }
  std::string guides;
  for (int z = 10; z <= 100; z += 10) guides += std::string(z > 10 ? ", " : "") + "[3, 0, " + std::to_string(z) + "]";
  std::string t = "units: mm-kg-s\nmaterial: {youngModulus: 1000, poissonRatio: 0.0}\nfixed:\n  - box: [-6, -6, -0.01, 6, 6, 0.01]\n";
  if (side_load != 0)
    t += "loads:\n  - {box: [-6, -6, 99.99, 6, 6, 100.01], force: [0, " + std::to_string(side_load) + ", 0]}\n";
  t += "actuators:\n  - {name: c, type: cable, pullPoint: [3, 0, 0], points: [" + guides +
       "], valueType: displacement, value: 2}\n";
  t += "sensors:\n" + sensors;
  t += "effectors:\n  - {name: tip, point: [0, 0, 100]}\n";
  t += "task: forward\nsolver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 200}\n";
  t += "ccBaseline:\n  sections: [[s90, s210, s330]]\n  range: [2, 2]\n  samples: 1\n";
  return t;
}

struct BeamRun {
  std::array<double, 3> fem, cc;
  double deflection;
};

BeamRun run_beam(double side_load) {
  const SceneDef s = parse_scene(beam_text(side_load), "<beam>", ".", true);
  const auto m = build_model(s, box_mesh({10, 10, 100}, {6, 6, 60}, {-5, -5, 0}));
  State st = m->make_state();
  TaskSpec spec{TaskKind::Forward, StaticMode::Converged};
  const ConstrainedResult r = solve_constrained(*m, st, spec);
  EXPECT_TRUE(r.converged) << r.status;
  const ConstraintSample& last = r.samples.back();
  std::array<double, 3> base;
  double length;
  const std::vector<CcSection> secs = cc_sections(s, base, length);
  BeamRun b;
  b.fem = last.effector[0];
  b.cc = cc_tip({{last.sensor[0], last.sensor[1], last.sensor[2]}}, secs, base);
  b.deflection = std::hypot(b.fem[0], b.fem[1]);
  return b;
}

double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

}  // namespace

// The cable's constant moment bends the FEM beam (nu = 0, 6 x 6 x 60 cells) into a near arc: the
// CC model, fed the FEM's three sensor lengths, puts the tip within 4% of the tip's deflection of
// the FEM's (measured 0.40 mm on 14.1 mm, 2.8%: the linear tets' bending-shear coupling on this
// box mesh tilts the bend slightly out of its plane, which the sensors read). A side load at the
// tip makes the curvature grow towards the base, where the CC model's uniform curvature gives
// F L^3 / 4EI for the cantilever's F L^3 / 3EI: its error at least 4 times larger (measured 1.96
// mm, 4.9 times) and at least 15% of the side deflection (theory: 25%).
TEST(ConstantCurvature, HoldsForUniformBendingAndBreaksUnderASideLoad) {
  const BeamRun uniform = run_beam(0);
  ASSERT_GT(uniform.deflection, 5.0);  // mm: a real bend of the 100 mm beam
  const double e_uniform = distance(uniform.cc, uniform.fem);
  EXPECT_LT(e_uniform, 0.04 * uniform.deflection) << "deflection " << uniform.deflection;
  const BeamRun side = run_beam(-25.0);  // mN, along -y on the tip: about 9 mm of side deflection
  const double e_side = distance(side.cc, side.fem);
  const double side_deflection = std::abs(side.fem[1] - uniform.fem[1]);
  EXPECT_GT(side_deflection, 5.0);
  EXPECT_GT(e_side, 4 * e_uniform) << "uniform " << e_uniform << ", side " << e_side;
  EXPECT_GT(e_side, 0.15 * side_deflection);
  RecordProperty("cc_error_uniform_mm", std::to_string(e_uniform));
  RecordProperty("cc_error_side_mm", std::to_string(e_side));
  RecordProperty("deflection_mm", std::to_string(uniform.deflection));
}

// The CBHA study (scenes/cbha/cc-baseline.yaml, fewer samples): the CC model holds on the free
// trunk and its error grows under the side load, as the README's table shows.
TEST(ConstantCurvature, CbhaBaselineErrorGrowsUnderASideLoad) {
  SceneDef s = load_scene(test::source_path("scenes/cbha/cc-baseline.yaml"));
  s.cc_baseline.samples = 6;
  const CcBaselineOutcome o = run_cc_baseline(s);
  ASSERT_EQ(o.cases.size(), 3u);
  for (const CcCaseSummary& c : o.cases) EXPECT_EQ(c.converged, c.samples) << c.name;
  EXPECT_LT(o.cases[0].rms, 0.002 * o.length);              // free: well under 1% of the length
  EXPECT_GT(o.cases[1].rms, 1.3 * o.cases[0].rms);          // payload: more (measured 1.9x)
  EXPECT_GT(o.cases[2].rms, 10 * o.cases[0].rms);           // side load: an order of magnitude more (46x)
  EXPECT_NEAR(o.length, 206, 0.5);
}

// A ccBaseline naming a sensor the scene lacks, or a free actuator, is refused naming the field.
TEST(ConstantCurvature, BadStudiesAreClearErrors) {
  std::string text = beam_text(0);
  auto expect_error = [](const std::string& t, const std::string& message) {
    try {
      parse_scene(t, "<beam>", ".", true);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  std::string unknown = text;
  unknown.replace(unknown.find("[[s90, s210, s330]]"), 19, "[[s90, s210, nope]]");
  expect_error(unknown, "no sensor is named 'nope'");
  std::string free_actuator = text;
  free_actuator.replace(free_actuator.find(", valueType: displacement, value: 2"), 35, "");
  expect_error(free_actuator, "needs a valueType");
  // three lines not 120 degrees apart: the model's formulas do not apply (refused when run)
  {
    std::string uneven = text;
    uneven.replace(uneven.find("[[s90, s210, s330]]"), 19, "[[s90, s210, s210]]");
    const SceneDef s = parse_scene(uneven, "<beam>", ".", true);
    std::array<double, 3> base;
    double length;
    try {
      cc_sections(s, base, length);
      ADD_FAILURE() << "accepted uneven sensors";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("120 degrees apart"), std::string::npos) << e.what();
    }
  }
  std::string bad_range = text;
  bad_range.replace(bad_range.find("range: [2, 2]"), 13, "range: [3, 2]");
  expect_error(bad_range, "ccBaseline.range");
}
