// Obstacles from closed STL surfaces (engine/constraints/mesh_obstacle.hpp, docs/contact.md).
// References:
//  - the analytic shapes' signed distances (kernels/signed_distance.hpp): a box cut into many
//    triangles must give the box's distance and gradient to round-off, inside and out;
//  - the union of two boxes for a concave L-shaped prism: outside, its exact distance is the
//    lesser of the boxes'; inside, the sign;
//  - finite differences of the distance for the gradient, on a faceted sphere;
//  - a second method in the solver: the Finger and the beam with their block and prop given as
//    STL surfaces must reproduce the runs with the analytic box (1e-9).
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "engine/batch/sweep.hpp"
#include "engine/constraints/mesh_obstacle.hpp"
#include "engine/error.hpp"
#include "engine/mesh_gen/primitive_surfaces.hpp"
#include "engine/model.hpp"
#include "engine/run.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/finger_text.hpp"
#include "support/scene_fixture.hpp"
#include "support/stl_shapes.hpp"
#include "support/test_support.hpp"

using namespace tendril;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d rotation_xyz(double x, double y, double z) {
  return (Eigen::AngleAxisd(z * kPi / 180, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(y * kPi / 180, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(x * kPi / 180, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The surface moved by x = R v + c.
TriSurface placed(TriSurface s, const Eigen::Matrix3d& r, const Eigen::Vector3d& c) {
  for (std::size_t i = 0; i < s.vertices.size(); i += 3) {
    const Eigen::Vector3d x = r * Eigen::Vector3d(s.vertices[i], s.vertices[i + 1], s.vertices[i + 2]) + c;
    for (int k = 0; k < 3; ++k) s.vertices[i + std::size_t(k)] = x[k];
  }
  return s;
}

kernels::ObstacleGeometry box_geometry(const Eigen::Matrix3d& r, const Eigen::Vector3d& c, const std::array<double, 3>& size) {
  kernels::ObstacleGeometry g;
  g.shape = kernels::ObstacleShape::Box;
  for (int i = 0; i < 3; ++i) {
    g.c[i] = c[i];
    g.half[i] = 0.5 * size[std::size_t(i)];
    for (int j = 0; j < 3; ++j) g.r[3 * i + j] = r(j, i);
  }
  return g;
}

}  // namespace

// A rotated box of 3 x 2 x 1, each face cut into 5 x 5 squares (300 triangles), against the box
// kernel at 4,000 points from inside it to a box's length outside: the same distance (1e-12) and,
// away from the inner medial surfaces where the nearest face is ambiguous, the same gradient (1e-9).
TEST(MeshObstacle, CutBoxGivesTheBoxDistanceAndGradient) {
  const std::array<double, 3> size{3, 2, 1};
  const Eigen::Matrix3d r = rotation_xyz(20, -35, 50);
  const Eigen::Vector3d c(0.3, -1.2, 2.0);
  const TriSurface s = placed(test::grid_box(size, 5), r, c);
  const MeshObstacle mesh(s.vertices, s.triangles);
  const kernels::ObstacleGeometry box = box_geometry(r, c, size);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  int inside = 0, compared = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d local(3 * U(rng), 2 * U(rng), 1.5 * U(rng));
    const Eigen::Vector3d p = r * local + c;
    double gm[3], gb[3];
    const double dm = mesh.signed_distance(p.data(), gm), db = kernels::signed_distance(box, p.data(), gb);
    ASSERT_NEAR(dm, db, 1e-12) << "point " << i;
    if (db < 0) ++inside;
    // the two nearest faces' distances inside: the gradient is unambiguous when they differ
    double e[3];
    for (int k = 0; k < 3; ++k) e[k] = 0.5 * size[std::size_t(k)] - std::abs(local[k]);
    std::sort(e, e + 3);
    if (db < 0 && e[1] - e[0] < 1e-6) continue;
    ++compared;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(gm[k], gb[k], 1e-9) << "point " << i;
  }
  EXPECT_GT(inside, 300);
  EXPECT_GT(compared, 3900);
}

// The concave L-shaped prism (a = 1, h = 0.5), the union of two boxes A and B: outside, the
// distance is min(phi_A, phi_B) exactly (1e-12); inside (both signs negative or one), the sign is
// right, including the points near the concave edge, where a wrong pseudonormal would flip it.
TEST(MeshObstacle, ConcavePrismHasTheUnionsDistanceOutsideAndItsSignInside) {
  const TriSurface s = test::l_prism(1.0, 0.5);
  const MeshObstacle mesh(s.vertices, s.triangles);
  const Eigen::Matrix3d id = Eigen::Matrix3d::Identity();
  const kernels::ObstacleGeometry a = box_geometry(id, Eigen::Vector3d(1, 0.5, 0.25), {2, 1, 0.5});
  const kernels::ObstacleGeometry b = box_geometry(id, Eigen::Vector3d(0.5, 1, 0.25), {1, 2, 0.5});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-0.5, 2.5), Z(-0.5, 1.0), N(0.9, 1.1);
  int inside = 0, outside = 0, near_edge = 0;
  for (int i = 0; i < 6000; ++i) {
    // a third of the points crowd the concave edge x = y = 1
    const double p[3] = {i % 3 ? U(rng) : N(rng), i % 3 ? U(rng) : N(rng), Z(rng)};
    double g[3], ga[3], gb[3];
    const double d = mesh.signed_distance(p, g);
    const double u = std::min(kernels::signed_distance(a, p, ga), kernels::signed_distance(b, p, gb));
    if (u > 0) {
      ASSERT_NEAR(d, u, 1e-12) << p[0] << " " << p[1] << " " << p[2];
      ++outside;
    } else if (u < -1e-9) {
      ASSERT_LT(d, 0) << p[0] << " " << p[1] << " " << p[2];
      ++inside;
      if (std::abs(p[0] - 1) < 0.1 && std::abs(p[1] - 1) < 0.1) ++near_edge;
    }
  }
  EXPECT_GT(inside, 500);
  EXPECT_GT(outside, 2000);
  EXPECT_GT(near_edge, 100);
}

// A sphere of radius 2 faceted into 8,192 triangles: the gradient equals the central finite
// difference of the distance (step 1e-6, agreement 1e-6) at points off the faceted surface, the
// distance is the sphere's within the facets' sag (2.5e-3 here), and the sign is the sphere's
// wherever |r - R| exceeds the sag.
TEST(MeshObstacle, FacetedSphereGradientIsTheFiniteDifference) {
  const TriSurface s = sphere_surface({0.5, 0, -1}, 2.0, 5);
  const MeshObstacle mesh(s.vertices, s.triangles);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1), R(0.3, 3.5);
  const double sag = 2.5e-3;
  int checked = 0;
  for (int i = 0; i < 600; ++i) {
    Eigen::Vector3d dir(U(rng), U(rng), U(rng));
    dir.normalize();
    const Eigen::Vector3d p = Eigen::Vector3d(0.5, 0, -1) + R(rng) * dir;
    double g[3], scratch[3];
    const double d = mesh.signed_distance(p.data(), g);
    const double exact = (p - Eigen::Vector3d(0.5, 0, -1)).norm() - 2.0;
    EXPECT_NEAR(d, exact, sag);
    if (std::abs(exact) > sag) EXPECT_EQ(d > 0, exact > 0);
    EXPECT_NEAR(std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), 1.0, 1e-12);
    if (std::abs(d) < 1e-3) continue;
    const double h = 1e-6;
    bool smooth = true;
    double fd[3];
    for (int k = 0; k < 3 && smooth; ++k) {
      Eigen::Vector3d pp = p, pm = p;
      pp[k] += h, pm[k] -= h;
      fd[k] = (mesh.signed_distance(pp.data(), scratch) - mesh.signed_distance(pm.data(), scratch)) / (2 * h);
      // inside, the nearest face can switch between the two evaluations (a medial surface)
      smooth = std::abs(fd[k]) <= 1 + 1e-6;
    }
    if (!smooth) continue;
    ++checked;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(fd[k], g[k], 1e-6) << "point " << i << " axis " << k;
  }
  EXPECT_GT(checked, 500);
}

// The warm start and the reach change the time only: from any hint triangle the same distance
// and gradient to the last bit (ties go to the lowest triangle), and with a reach the exact answer
// below it, +inf only beyond it and outside the bounding box.
TEST(MeshObstacle, HintAndReachDoNotChangeTheAnswer) {
  const TriSurface s = sphere_surface({0, 0, 0}, 1.0, 4);
  const MeshObstacle mesh(s.vertices, s.triangles);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(-2.5, 2.5);
  std::uniform_int_distribution<int32_t> T(0, int32_t(s.n_triangles()) - 1);
  int cut = 0;
  for (int i = 0; i < 2000; ++i) {
    const double p[3] = {U(rng), U(rng), U(rng)};
    double g0[3], g1[3], g2[3];
    const double d0 = mesh.signed_distance(p, g0);
    int32_t hint = T(rng);
    const double d1 = mesh.signed_distance(p, g1, &hint);
    ASSERT_EQ(d0, d1) << "point " << i;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(g0[k], g1[k]);
    int32_t again = hint;
    double g3[3];
    ASSERT_EQ(mesh.signed_distance(p, g3, &again), d0);
    EXPECT_EQ(again, hint);
    const double reach = 0.3;
    const double d2 = mesh.signed_distance(p, g2, nullptr, reach);
    const bool outside_box = std::abs(p[0]) > 1 || std::abs(p[1]) > 1 || std::abs(p[2]) > 1;
    if (d0 < reach || !outside_box) {
      ASSERT_EQ(d2, d0) << "point " << i;
    } else {
      ASSERT_TRUE(d2 == d0 || d2 == INFINITY) << "point " << i;
      cut += d2 == INFINITY;
    }
  }
  EXPECT_GT(cut, 500);
  // the concave prism, each query warm-started from the answer of a point 0.01 away (the
  // tight search a node meets between Newton iterations): the cold answers to the bit
  const TriSurface ls = test::l_prism(1.0, 0.5);
  const MeshObstacle lm(ls.vertices, ls.triangles);
  std::uniform_real_distribution<double> V(-0.5, 2.5), E(-0.01, 0.01);
  for (int i = 0; i < 4000; ++i) {
    const double q[3] = {i % 2 ? V(rng) : 1 + 0.1 * E(rng) * 100, i % 2 ? V(rng) : 1 + 0.1 * E(rng) * 100, V(rng) * 0.3};
    const double near_q[3] = {q[0] + E(rng), q[1] + E(rng), q[2] + E(rng)};
    double ga[3], gb[3];
    int32_t hint = -1;
    lm.signed_distance(near_q, ga, &hint);
    const double warm = lm.signed_distance(q, ga, &hint), cold = lm.signed_distance(q, gb);
    ASSERT_EQ(warm, cold) << "point " << i;
    for (int k = 0; k < 3; ++k) ASSERT_EQ(ga[k], gb[k]) << "point " << i;
  }
  // a NaN point gives NaN, as the analytic shapes do; a point far beyond float's range is answered
  double g[3];
  const double nan_point[3] = {NAN, 0, 0}, far_point[3] = {1e100, 0, 0};
  EXPECT_TRUE(std::isnan(mesh.signed_distance(nan_point, g)));
  EXPECT_NEAR(mesh.signed_distance(far_point, g), 1e100, 1e86);
  EXPECT_NEAR(g[0], 1, 1e-12);
}

namespace {

using Solved = test::Solved<ConstrainedResult>;

Solved solve(const std::string& tag, const std::string& text) { return test::solve_constrained_text(tag, text); }

// A 30 x 10 x 40 block over the Finger's tip, turned 3 degrees about x and 5 about z: as the box
// and as an STL of the same box (each face cut 4 x 4), placed by the same rotation.
std::string box_block() {
  return "obstacles:\n  - {name: block, type: box, center: [-95, 23, 7.5], size: [30, 10, 40], rotation: [3, 0, 5]}\n";
}
std::string mesh_block(const std::string& tag) {
  const std::string stl = test::write_stl_ascii(test::temp_dir(tag) / "block.stl", test::grid_box({30, 10, 40}, 4));
  return "obstacles:\n  - {name: block, type: mesh, file: " + stl + ", translation: [-95, 23, 7.5], rotation: [3, 0, 5]}\n";
}

// The same tensions, effector positions and contact forces (1e-9); with `touching`, the same
// number of touching nodes too (the inverse QP may leave one node pushing at 1e-10 of the force
// in one run and not the other: round-off on a degenerate choice).
void expect_same(const ConstrainedResult& a, const ConstrainedResult& b, bool touching = true) {
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const ConstraintSample &x = a.samples[i], &y = b.samples[i];
    ASSERT_EQ(x.lambda.size(), y.lambda.size());
    for (std::size_t k = 0; k < x.lambda.size(); ++k) EXPECT_NEAR(x.lambda[k], y.lambda[k], 1e-9 * (1 + std::abs(x.lambda[k])));
    for (std::size_t e = 0; e < x.effector.size(); ++e)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(x.effector[e][k], y.effector[e][k], 1e-9);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(x.contact_force[0][k], y.contact_force[0][k], 1e-9 * (1 + std::abs(x.contact_force[0][1])));
    if (touching) EXPECT_EQ(x.contact_touching[0], y.contact_touching[0]) << "sample " << i;
  }
}

}  // namespace

// The Finger curled 10 mm into the turned block, forward, and the inverse task reaching the tip
// position found: the STL block gives the box's tension, tip and contact force (1e-9), with the
// same touching nodes forward, and no node inside it.
TEST(MeshObstacle, FingerOnAnStlBlockMatchesTheBox) {
  const std::string disp = "    valueType: displacement\n    value: 10\n";
  const std::string fwd = "effectors:\n  - {name: tip, point: [-103, 7.5, 7.5]}\ntask: forward\n";
  Solved box = solve("mesh-finger-box", test::finger_text(disp, fwd + box_block()));
  Solved mesh = solve("mesh-finger-mesh", test::finger_text(disp, fwd + mesh_block("mesh-finger-stl")));
  ASSERT_TRUE(box.r.converged && mesh.r.converged) << mesh.r.status;
  ASSERT_GT(box.r.samples.back().contact_touching[0], 0);
  EXPECT_LT(box.r.samples.back().contact_force[0][1], -1.0);
  expect_same(box.r, mesh.r);
  EXPECT_EQ(box.r.iterations, mesh.r.iterations);
  EXPECT_GE(mesh.r.samples.back().contact_gap, -mesh.m->constraints.contact.tolerance);

  const ConstraintSample& f = box.r.samples.back();
  const std::string goal = test::inverse_tip_goal(f.effector[0][0], f.effector[0][1]);
  Solved ibox = solve("mesh-finger-ibox", test::finger_text("", goal + box_block()));
  Solved imesh = solve("mesh-finger-imesh", test::finger_text("", goal + mesh_block("mesh-finger-istl")));
  ASSERT_TRUE(ibox.r.converged && imesh.r.converged) << imesh.r.status;
  EXPECT_TRUE(imesh.r.goals_reached) << imesh.r.status;
  expect_same(ibox.r, imesh.r, false);
}

// The beam of scenes/beam (100 x 10 x 10 mm, SI, E 50 MPa) clamped at x = 0, weightless, with
// `obstacle` (a static task).
std::string weightless_beam(const std::string& obstacle) {
  return "units: SI\nmesh: " + test::source_path("scenes/beam/beam.msh") +
         "\nmaterial: {youngModulus: 5.0e7, poissonRatio: 0.3, massDensity: 1100}\n"
         "gravity: [0, 0, 0]\nfixed:\n  - box: [-0.001, -0.001, -0.001, 0.0001, 0.011, 0.011]\n" + obstacle +
         "task: static\nsolver: {linear: cholmod, tolerance: 1.0e-10, maxIterations: 100}\n";
}

// The beam's tip prop, `shape` its type and placement keys, moved up 1.1 and then 2.1 mm.
std::string moving_prop(const std::string& shape) {
  return "obstacles:\n  - {name: prop, " + shape + ", trajectory: [[0, 0, 0.0011], [0, 0, 0.0021]]}\n";
}

// A plate under the beam's tip, `shape` its type and placement keys, tilted 10 degrees about x
// and lifted 4 mm in one goal.
std::string lifted_plate(const std::string& shape) {
  return "obstacles:\n  - {name: plate, " + shape + ", rotation: [10, 0, 0], trajectory: [[0, 0, 0.004]]}\n";
}

// The Finger (cable at 10 mm, forward) with one obstacle of the given keys.
std::string finger_with_obstacle(const std::string& keys) {
  return test::finger_text("    valueType: displacement\n    value: 10\n", "task: forward\nobstacles:\n  - {" + keys + "}\n");
}

// The groove scene as a workspace sweep of the cable over 0..14 mm (8 samples, chains of 2).
std::string groove_sweep_text() {
  return test::edited_source("scenes/finger-obstacle/finger-groove.yaml",
                             {{"mesh: ../finger/finger.vtk", "mesh: " + test::source_path("scenes/finger/finger.vtk")},
                              {"    trajectory: [2, 4, 6, 8, 10, 12, 14]", "    value: 0"}}) +
         "sweep:\n  type: workspace\n  sampling: grid\n  chainLength: 2\n  inputs:\n"
         "    - {actuator: cable, range: [0, 14], count: 8}\n";
}

// The beam's tip prop moved up twice along its trajectory (a mesh obstacle's translation): the
// STL prop lifts the tip as the box prop does (1e-9 of the force), goal by goal.
TEST(MeshObstacle, MovingStlPropMatchesTheMovingBox) {
  Solved box = solve("mesh-prop-box", weightless_beam(moving_prop("type: box, center: [0.105, 0.005, -0.0051], size: [0.011, "
                                                                  "0.03, 0.01]")));
  const std::string stl = test::write_stl_ascii(test::temp_dir("mesh-prop-stl") / "prop.stl", test::grid_box({0.011, 0.03, 0.01}, 3));
  Solved mesh = solve("mesh-prop-mesh",
                      weightless_beam(moving_prop("type: mesh, file: " + stl + ", translation: [0.105, 0.005, -0.0051]")));
  ASSERT_TRUE(box.r.converged && mesh.r.converged) << mesh.r.status;
  ASSERT_EQ(box.r.samples.size(), 2u);
  EXPECT_GT(box.r.samples[1].contact_force[0][2], 1.5 * box.r.samples[0].contact_force[0][2]);
  expect_same(box.r, mesh.r);
}

// Bad STL input names the scene's field and the file: an open surface, a surface inside another,
// a missing file, a key a mesh obstacle does not take, and a block the rest shape enters.
TEST(MeshObstacle, BadSurfacesAreRefusedNamingTheFieldAndFile) {
  const auto dir = test::temp_dir("mesh-bad");
  auto err = [&](const std::string& keys) {
    try {
      build_model(load_scene(test::write_text(dir / "s.yaml", finger_with_obstacle(keys))));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  TriSurface open = test::grid_box({30, 10, 40}, 2);
  open.triangles.resize(open.triangles.size() - 3);
  const std::string open_stl = test::write_stl_ascii(dir / "open.stl", open);
  const std::string e1 = err("name: lid, type: mesh, file: " + open_stl + ", translation: [-95, 23, 7.5]");
  EXPECT_NE(e1.find("obstacles[0].file"), std::string::npos) << e1;
  EXPECT_NE(e1.find("open.stl"), std::string::npos) << e1;
  EXPECT_NE(e1.find("the surface is open"), std::string::npos) << e1;

  const TriSurface nested = test::merged(test::grid_box({30, 10, 40}, 1), test::grid_box({10, 4, 10}, 1));
  const std::string e2 =
      err("name: shell, type: mesh, file: " + test::write_stl_ascii(dir / "hollow.stl", nested) + ", translation: [-95, 23, 7.5]");
  EXPECT_NE(e2.find("obstacles[0].file"), std::string::npos) << e2;
  EXPECT_NE(e2.find("lies inside another"), std::string::npos) << e2;

  const std::string e3 = err("type: mesh, file: " + (dir / "nowhere.stl").string());
  EXPECT_NE(e3.find("obstacles[0].file"), std::string::npos) << e3;
  EXPECT_NE(e3.find("nowhere.stl"), std::string::npos) << e3;

  const std::string e4 = err("type: mesh, file: " + open_stl + ", radius: 2");
  EXPECT_NE(e4.find("obstacles[0].radius: not a key of a mesh obstacle"), std::string::npos) << e4;
  EXPECT_NE(err("type: mesh").find("file is required for a mesh obstacle"), std::string::npos);

  const std::string closed = test::write_stl_ascii(dir / "closed.stl", test::grid_box({30, 10, 40}, 2));
  const std::string e5 = err("name: inblock, type: mesh, file: " + closed + ", translation: [-95, 12, 7.5]");
  EXPECT_NE(e5.find("obstacle 'inblock'"), std::string::npos) << e5;
  EXPECT_NE(e5.find("rest shape enters the obstacle"), std::string::npos) << e5;
  EXPECT_NE(err("type: mesh, file: " + closed + ", scale: 0").find("obstacles[0].scale"), std::string::npos);
  const std::string e6 = err("type: mesh, file: " + closed + ", scale: 1.0e20");
  EXPECT_NE(e6.find("beyond 1e15"), std::string::npos) << e6;

  // two boxes that overlap in one file
  const TriSurface two = test::merged(test::grid_box({30, 10, 40}, 1), test::grid_box({10, 30, 10}, 1));
  const std::string e7 =
      err("type: mesh, file: " + test::write_stl_ascii(dir / "crossed.stl", two) + ", translation: [-95, 40, 7.5]");
  EXPECT_NE(e7.find("obstacles[0].file"), std::string::npos) << e7;
  EXPECT_NE(e7.find("intersect"), std::string::npos) << e7;
}

// An STL facing inwards is turned out, and a binary STL reads as the ASCII one: the same block
// gives the same distances at points around it.
TEST(MeshObstacle, InwardAndBinarySurfacesGiveTheSameObstacle) {
  const auto dir = test::temp_dir("mesh-forms");
  TriSurface box = test::grid_box({30, 10, 40}, 2);
  TriSurface inward = box;
  for (std::size_t t = 0; t < inward.triangles.size(); t += 3) std::swap(inward.triangles[t + 1], inward.triangles[t + 2]);
  auto gaps = [&](const std::string& stl) {
    SceneDef s =
        load_scene(test::write_text(dir / "s.yaml", finger_with_obstacle("type: mesh, file: " + stl + ", translation: [-95, 23, 7.5]")));
    const auto m = build_model(s);
    std::vector<double> out;
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> U(-40, 40);
    for (int i = 0; i < 500; ++i) {
      const double p[3] = {-95 + U(rng), 23 + U(rng) / 2, 7.5 + U(rng)};
      double g[3];
      out.push_back(m->constraints.contact.obstacles[0].mesh->signed_distance(p, g));
    }
    return out;
  };
  const std::vector<double> a = gaps(test::write_stl_ascii(dir / "out.stl", box));
  const std::vector<double> b = gaps(test::write_stl_ascii(dir / "in.stl", inward));
  const std::vector<double> c = gaps(test::write_stl_binary(dir / "bin.stl", box));
  int inside = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i], b[i]) << i;
    EXPECT_NEAR(a[i], c[i], 1e-12) << i;  // the box's coordinates are floats exactly
    inside += a[i] < 0;
  }
  EXPECT_GT(inside, 20);
}


// The bundled scene scenes/finger-obstacle/finger-groove.yaml: the Finger curls into a V-groove
// cut in a block's underside (groove.stl, 48 triangles, concave at the groove's apex). Near the
// groove the solid is the union of two half-spaces (y - z >= 18.5 and y + z >= 33.5), so the
// same scene with the two tilted planes as obstacles is a second method: every step's tension,
// tip and total contact force agree (1e-9), and the groove's walls push the tip down and towards
// each other's side (their z forces on a wall's nodes point away from it).
TEST(MeshObstacle, FingerInTheGrooveMatchesTwoPlanes) {
  SceneDef groove = load_scene(test::source_path("scenes/finger-obstacle/finger-groove.yaml"));
  ASSERT_EQ(groove.obstacles.size(), 1u);
  ASSERT_EQ(groove.obstacles[0].type, "mesh");
  SceneDef planes = groove;
  planes.obstacles.clear();
  for (double sz : {1.0, -1.0}) {
    ObstacleDef d;
    d.name = sz > 0 ? "left" : "right";
    d.type = "plane";
    d.point = {0, 26, 7.5};
    d.normal = {0, -1 / std::sqrt(2.0), sz / std::sqrt(2.0)};
    d.where = "test";
    planes.obstacles.push_back(d);
  }
  const auto mg = build_model(groove), mp = build_model(planes);
  State sg = mg->make_state(), sp = mp->make_state();
  const ConstrainedResult rg = solve_constrained(*mg, sg, groove.task_spec());
  const ConstrainedResult rp = solve_constrained(*mp, sp, planes.task_spec());
  ASSERT_TRUE(rg.converged && rp.converged) << rg.status;
  ASSERT_EQ(rg.samples.size(), rp.samples.size());
  for (std::size_t i = 0; i < rg.samples.size(); ++i) {
    const ConstraintSample &g = rg.samples[i], &p = rp.samples[i];
    EXPECT_NEAR(g.lambda[0], p.lambda[0], 1e-9 * g.lambda[0]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(g.effector[0][k], p.effector[0][k], 1e-9);
      EXPECT_NEAR(g.contact_force[0][k], p.contact_force[0][k] + p.contact_force[1][k], 1e-9 * (1 + std::abs(g.lambda[0])));
    }
    EXPECT_EQ(g.contact_touching[0], p.contact_touching[0] + p.contact_touching[1]);
    EXPECT_GE(g.contact_gap, -mg->constraints.contact.tolerance);
  }
  const ConstraintSample& last = rp.samples.back();
  EXPECT_GT(last.contact_touching[0], 0);
  EXPECT_GT(last.contact_touching[1], 0);
  EXPECT_LT(rg.samples.back().contact_force[0][1], -100);  // mN: the groove holds the tip down
  EXPECT_GT(last.contact_force[0][2], 0);                  // the left wall pushes towards +z
  EXPECT_LT(last.contact_force[1][2], 0);
}

// The least thickness along the inward normals, which sizes a moving obstacle's increments: a
// rotated box's least edge, a thin plate tilted 10 degrees its own 0.5 (its bounding box is 5.7
// thick), the L-prism's height, a faceted sphere about its diameter (1e-9, 1e-9, 1e-12, 1%).
TEST(MeshObstacle, ThicknessIsTheThinnestWayThrough) {
  auto thickness = [](const TriSurface& s) { return MeshObstacle(s.vertices, s.triangles).thickness(); };
  EXPECT_NEAR(thickness(placed(test::grid_box({3, 2, 1}, 4), rotation_xyz(20, -35, 50), Eigen::Vector3d(1, 2, 3))), 1.0, 1e-6);
  const TriSurface plate = placed(test::grid_box({11, 30, 0.5}, 3), rotation_xyz(10, 0, 0), Eigen::Vector3d::Zero());
  EXPECT_NEAR(thickness(plate), 0.5, 1e-6);
  const MeshObstacle pm(plate.vertices, plate.triangles);
  EXPECT_GT(pm.hi()[2] - pm.lo()[2], 5.0);
  EXPECT_NEAR(thickness(test::l_prism(1.0, 0.5)), 0.5, 1e-6);
  EXPECT_NEAR(thickness(sphere_surface({0, 0, 0}, 2.0, 4)), 4.0, 0.04);
}

// A thin plate (0.5 mm) tilted 10 degrees about x under the beam's tip, lifted 4 mm in one goal:
// as an STL it lifts the tip as the box does (the increments follow the plate's own thickness,
// so no node passes through it), goal for goal to 1e-9.
TEST(MeshObstacle, TiltedThinPlateLiftsTheBeamAsTheBoxDoes) {
  Solved box = solve("mesh-plate-box", weightless_beam(lifted_plate("type: box, center: [0.105, 0.005, -0.0015], size: [0.011, "
                                                                    "0.03, 0.0005]")));
  const std::string stl =
      test::write_stl_ascii(test::temp_dir("mesh-plate-stl") / "plate.stl", test::grid_box({0.011, 0.03, 0.0005}, 2));
  Solved mesh = solve("mesh-plate-mesh",
                      weightless_beam(lifted_plate("type: mesh, file: " + stl + ", translation: [0.105, 0.005, -0.0015]")));
  ASSERT_TRUE(box.r.converged && mesh.r.converged) << mesh.r.status;
  EXPECT_GT(box.r.samples.back().contact_force[0][2], 0.1);  // N: the plate pushes the tip up
  expect_same(box.r, mesh.r);
}

// What the cache of nearest triangles holds does not change a solve: the groove scene from a
// State whose cache is filled with arbitrary triangles gives a fresh State's answer to the bit.
TEST(MeshObstacle, NearestTriangleCacheDoesNotChangeTheSolve) {
  const SceneDef s = load_scene(test::source_path("scenes/finger-obstacle/finger-groove.yaml"));
  const auto m = build_model(s);
  State fresh = m->make_state(), scrambled = m->make_state();
  std::mt19937 rng(17);
  const auto triangles = int32_t(m->constraints.contact.obstacles[0].mesh->triangles().size() / 3);
  for (int32_t& t : scrambled.contact.nearest_triangle[0]) t = std::uniform_int_distribution<int32_t>(0, triangles - 1)(rng);
  const ConstrainedResult a = solve_constrained(*m, fresh, s.task_spec());
  const ConstrainedResult b = solve_constrained(*m, scrambled, s.task_spec());
  ASSERT_TRUE(a.converged && b.converged);
  EXPECT_EQ(a.iterations, b.iterations);
  for (std::size_t i = 0; i < fresh.u.size(); ++i) ASSERT_EQ(fresh.u[i], scrambled.u[i]) << "dof " << i;
}

// A workspace sweep of the groove scene on the machine's threads (2 here) and on one (chains of
// two samples, so the threads query the one BVH at once, each State with its own cache): the same
// results.csv columns to the bit, and each chain's first sample (which starts from rest) equals
// the forward task solved from rest at that pull (1e-7). (The second samples start from the first,
// and the groove has several equilibria at 12-14 mm: from rest at 12 mm the tension is 1322.2 mN,
// through 10 mm it is 1327.5.)
TEST(MeshObstacle, WorkspaceSweepOnTwoThreadsMatchesOneAndTheForwardTask) {
  const auto dir = test::temp_dir("mesh-sweep");
  std::filesystem::copy_file(test::source_path("scenes/finger-obstacle/groove.stl"), dir / "groove.stl",
                             std::filesystem::copy_options::overwrite_existing);
  const std::string scene = test::write_text(dir / "s.yaml", groove_sweep_text());
  auto table = [&](const std::string& out) {
    run_sweep(scene, (dir / out).string(), false);
    std::ifstream in(dir / out / "results.csv");
    std::string line;
    std::getline(in, line);
    std::vector<std::string> head;
    std::stringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) head.push_back(c);
    std::map<double, std::array<double, 3>> rows;  // pull -> tension, block force y, z
    auto col = [&](const std::string& name) { return std::size_t(std::find(head.begin(), head.end(), name) - head.begin()); };
    while (std::getline(in, line)) {
      std::vector<double> v;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
      EXPECT_EQ(v[col("converged")], 1);
      rows[v[col("cable.input")]] = {v[col("cable.lambda")], v[col("block.force.y")], v[col("block.force.z")]};
    }
    return rows;
  };
  const auto two = table("out2");
  std::map<double, std::array<double, 3>> one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = table("out1");
  }
  ASSERT_EQ(two.size(), 8u);
  EXPECT_EQ(two, one);
  for (double pull : {4.0, 8.0, 12.0}) {
    SceneDef f = load_scene(test::source_path("scenes/finger-obstacle/finger-groove.yaml"));
    f.actuators[0].trajectory.clear();
    f.actuators[0].value = pull;
    const auto fm = build_model(f);
    State fst = fm->make_state();
    const ConstrainedResult r = solve_constrained(*fm, fst, f.task_spec());
    ASSERT_TRUE(r.converged);
    const auto& row = two.at(pull);
    EXPECT_NEAR(row[0], r.samples.back().lambda[0], 1e-7 * r.samples.back().lambda[0]) << pull;
    EXPECT_NEAR(row[1], r.samples.back().contact_force[0][1], 1e-6 * (1 + std::abs(row[1]))) << pull;
  }
  EXPECT_LT(two.at(12.0)[1], -10.0);  // in contact at 12 mm
}
