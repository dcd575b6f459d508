// A cavity given by a physical surface group of the volume mesh (surfaceRegion) against the
// same cavity given as an STL: a box with a box-shaped hole meshed by gmsh, the hole's six
// faces a physical group "cavity".
#include <gtest/gtest.h>
#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <fstream>
#include <map>

#include "engine/constraints/constraints.hpp"
#include "engine/error.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/test_support.hpp"

using namespace tendril;
namespace fs = std::filesystem;

namespace {

constexpr int kCavityTag = 10;
constexpr double kCavityVolume = 2.0 * 1.0 * 1.0;  // the hole [1, 3] x [0.5, 1.5] x [0.5, 1.5]

// The body [0, 4] x [0, 2] x [0, 2] minus the hole, meshed at size h, written as `mesh.msh`
// (version 2.2 or 4.1); the hole's triangles, as gmsh holds them, also as `cavity.stl`.
void write_holed_box(const fs::path& dir, double version, bool binary, double h = 0.4) {
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("holed box");
  const int outer = gmsh::model::occ::addBox(0, 0, 0, 4, 2, 2);
  const int hole = gmsh::model::occ::addBox(1, 0.5, 0.5, 2, 1, 1);
  std::vector<std::pair<int, int>> out;
  std::vector<std::vector<std::pair<int, int>>> map;
  gmsh::model::occ::cut({{3, outer}}, {{3, hole}}, out, map);
  gmsh::model::occ::synchronize();
  std::vector<std::pair<int, int>> faces;
  const double e = 1e-6;
  gmsh::model::getEntitiesInBoundingBox(1 - e, 0.5 - e, 0.5 - e, 3 + e, 1.5 + e, 1.5 + e, faces, 2);
  std::vector<int> face_tags;
  for (const auto& f : faces) face_tags.push_back(f.second);
  gmsh::model::addPhysicalGroup(3, {out[0].second}, 1);
  gmsh::model::addPhysicalGroup(2, face_tags, kCavityTag);
  gmsh::model::setPhysicalName(2, kCavityTag, "cavity");
  gmsh::option::setNumber("Mesh.MeshSizeMax", h);
  gmsh::option::setNumber("Mesh.MeshSizeMin", h);
  gmsh::model::mesh::generate(3);
  gmsh::option::setNumber("Mesh.MshFileVersion", version);
  gmsh::option::setNumber("Mesh.Binary", binary ? 1 : 0);
  gmsh::write((dir / "mesh.msh").string());
  // the STL straight from gmsh's in-memory mesh (not through Tendril's reader)
  std::vector<std::size_t> tags;
  std::vector<double> xyz, param;
  gmsh::model::mesh::getNodes(tags, xyz, param);
  std::map<std::size_t, std::size_t> index;
  for (std::size_t i = 0; i < tags.size(); ++i) index[tags[i]] = i;
  std::FILE* stl = std::fopen((dir / "cavity.stl").string().c_str(), "w");
  std::fprintf(stl, "solid cavity\n");
  for (int f : face_tags) {
    std::vector<std::size_t> et, en;
    gmsh::model::mesh::getElementsByType(2, et, en, f);
    for (std::size_t t = 0; t < et.size(); ++t) {
      std::fprintf(stl, "facet normal 0 0 0\nouter loop\n");
      for (int k = 0; k < 3; ++k) {
        const double* p = &xyz[3 * index.at(en[3 * t + k])];
        std::fprintf(stl, "vertex %.17g %.17g %.17g\n", p[0], p[1], p[2]);
      }
      std::fprintf(stl, "endloop\nendfacet\n");
    }
  }
  std::fprintf(stl, "endsolid cavity\n");
  std::fclose(stl);
  gmsh::finalize();
}

// A forward scene on dir/mesh.msh: the left face clamped, the cavity at `pressure`, with the
// cavity line given (surface: or surfaceRegion:).
std::string write_scene(const fs::path& dir, const std::string& name, const std::string& cavity, double pressure) {
  return test::write_text(dir / name,
                          "mesh: mesh.msh\n"
                          "material: {youngModulus: 100, poissonRatio: 0.3}\n"
                          "fixed: [{box: [-0.01, -1, -1, 0.01, 3, 3]}]\n"
                          "task: forward\n"
                          "actuators:\n"
                          "  - name: cav\n"
                          "    type: cavity\n"
                          "    " + cavity + "\n"
                          "    valueType: pressure\n"
                          "    value: " + std::to_string(pressure) + "\n"
                          "solver: {tolerance: 1.0e-12, maxIterations: 200}\n"
                          "lambdaTolerance: 1.0e-12\n");
}

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class CavityRegion : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(test::temp_dir("cavity-region"));
    write_holed_box(*dir_, 4.1, false);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path* dir_;
};

fs::path* CavityRegion::dir_ = nullptr;

}  // namespace

// Reference: the hole's exact volume (planar faces: the divergence theorem is exact), to 1e-12,
// by tag and by name, in msh 4.1 ASCII and 2.2 binary; the STL of the same triangles agrees.
TEST_F(CavityRegion, VolumeIsExactByTagAndByName) {
  for (const char* cavity : {"surfaceRegion: 10", "surfaceRegion: cavity", "surface: cavity.stl"}) {
    SCOPED_TRACE(cavity);
    const auto m = build_model(load_scene(write_scene(*dir_, "v.yaml", cavity, 1)));
    EXPECT_NEAR(m->constraints.actuators[0].rest_measure, kCavityVolume, 1e-12 * kCavityVolume);
  }
  const fs::path other = test::temp_dir("cavity-region-22");
  write_holed_box(other, 2.2, true);
  const auto m = build_model(load_scene(write_scene(other, "v.yaml", "surfaceRegion: 10", 1)));
  EXPECT_NEAR(m->constraints.actuators[0].rest_measure, kCavityVolume, 1e-12 * kCavityVolume);
  // the fast path: every vertex is a mesh node, mapped with weight 1 on it
  for (const MappedPoint& p : m->constraints.actuators[0].vertices) {
    EXPECT_EQ(*std::max_element(p.w.begin(), p.w.end()), 1.0);
    EXPECT_EQ(p.min_weight, 0.0);
  }
  fs::remove_all(other);
}

// Reference: central finite differences of V (h = 1e-6, 1e-6 relative) at a random deformed
// state; and H from the tag equals H from the STL (the same triangles mapped barycentrically)
// to 1e-12 relative.
TEST_F(CavityRegion, GradientMatchesFiniteDifferencesAndTheStl) {
  const auto region = build_model(load_scene(write_scene(*dir_, "r.yaml", "surfaceRegion: 10", 1)));
  const auto stl = build_model(load_scene(write_scene(*dir_, "s.yaml", "surface: cavity.stl", 1)));
  ASSERT_EQ(region->n_free, stl->n_free);
  const int32_t nf = region->n_free;
  std::vector<double> u(3 * std::size_t(region->n_nodes), 0.0);
  for (int32_t i = 0; i < nf; ++i) u[region->free_dofs[i]] = 0.02 * std::sin(1.7 * i);
  double d, meas;
  std::vector<double> h(nf), h_stl(nf), scratch(nf);
  evaluate_constraints(*region, u.data(), &d, &meas, h.data());
  double d_stl, meas_stl;
  evaluate_constraints(*stl, u.data(), &d_stl, &meas_stl, h_stl.data());
  EXPECT_NEAR(meas, meas_stl, 1e-12 * meas);
  double diff = 0, ref = 0;
  for (int32_t i = 0; i < nf; ++i) diff = std::max(diff, std::abs(h[i] - h_stl[i])), ref = std::max(ref, std::abs(h[i]));
  EXPECT_LT(diff, 1e-12 * ref);
  const double step = 1e-6;
  double max_err = 0, max_ref = 0;
  for (int32_t i = 0; i < nf; i += 3) {
    std::vector<double> up = u, um = u;
    up[region->free_dofs[i]] += step;
    um[region->free_dofs[i]] -= step;
    double dp, dm;
    evaluate_constraints(*region, up.data(), &dp, &meas, scratch.data());
    evaluate_constraints(*region, um.data(), &dm, &meas, scratch.data());
    const double fd = (dp - dm) / (2 * step);
    max_err = std::max(max_err, std::abs(fd - h[i]));
    max_ref = std::max(max_ref, std::abs(fd));
  }
  EXPECT_GT(max_ref, 0);
  EXPECT_LT(max_err, 1e-6 * max_ref);
}

// Second method: the equilibrium under a pressure that grows the cavity by several percent is
// the same from the tag and from the STL: displacements to 1e-9 of the largest, volume growth
// to 1e-9 relative (both runs converge to a relative residual of 1e-12).
TEST_F(CavityRegion, EquilibriumUnderPressureMatchesTheStl) {
  std::vector<std::vector<double>> u;
  std::vector<double> growth;
  for (const char* cavity : {"surfaceRegion: cavity", "surface: cavity.stl"}) {
    const SceneDef sd = load_scene(write_scene(*dir_, "p.yaml", cavity, 3.0));
    const auto m = build_model(sd);
    State st = m->make_state();
    const ConstrainedResult r = solve_constrained(*m, st, sd.task_spec());
    ASSERT_TRUE(r.converged) << cavity << ": " << r.status;
    u.push_back(st.u);
    growth.push_back(r.samples.back().delta[0]);
  }
  EXPECT_GT(growth[0], 0.02 * kCavityVolume);  // pressure inflates
  double diff = 0, ref = 0;
  for (std::size_t i = 0; i < u[0].size(); ++i)
    diff = std::max(diff, std::abs(u[0][i] - u[1][i])), ref = std::max(ref, std::abs(u[0][i]));
  EXPECT_LT(diff, 1e-9 * ref);
  EXPECT_NEAR(growth[0], growth[1], 1e-9 * growth[0]);
}

// Orientation: taken from the sign of the volume unless flipNormal is given; of the two explicit
// orientations exactly one encloses a positive volume, the other is rejected naming the field.
TEST_F(CavityRegion, FlipNormalOverridesTheOrientation) {
  int accepted = 0;
  for (const char* flip : {"true", "false"}) {
    const std::string cavity = std::string("surfaceRegion: 10\n    flipNormal: ") + flip;
    const std::string msg = input_error([&] {
      const auto m = build_model(load_scene(write_scene(*dir_, "f.yaml", cavity, 1)));
      EXPECT_NEAR(m->constraints.actuators[0].rest_measure, kCavityVolume, 1e-12 * kCavityVolume);
    });
    if (msg.empty()) {
      ++accepted;
    } else {
      EXPECT_NE(msg.find("encloses no volume with this orientation"), std::string::npos) << msg;
      EXPECT_NE(msg.find("actuators[0].surfaceRegion"), std::string::npos) << msg;
    }
  }
  EXPECT_EQ(accepted, 1);
}

// Bad input, each an InputError naming file:line:field: a tag the mesh lacks, a name it lacks,
// a group without triangles, an open surface, a mesh without groups, both keys at once.
TEST_F(CavityRegion, BadRegionsAreClearErrors) {
  const fs::path& dir = *dir_;
  std::string msg = input_error([&] { build_model(load_scene(write_scene(dir, "b.yaml", "surfaceRegion: 99", 1))); });
  EXPECT_EQ(msg.rfind((dir / "b.yaml").string() + ":8: actuators[0].surfaceRegion", 0), 0u) << msg;
  EXPECT_NE(msg.find("has no physical surface group 99"), std::string::npos) << msg;
  EXPECT_NE(msg.find("10 'cavity'"), std::string::npos) << msg;  // lists what there is
  msg = input_error([&] { build_model(load_scene(write_scene(dir, "b.yaml", "surfaceRegion: hole", 1))); });
  EXPECT_NE(msg.find("actuators[0].surfaceRegion"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no physical surface group named 'hole'"), std::string::npos) << msg;
  msg = input_error([&] {
    load_scene(write_scene(dir, "b.yaml", "surfaceRegion: 10\n    surface: cavity.stl", 1));
  });
  EXPECT_NE(msg.find(":6: actuators[0]: give exactly one of surface"), std::string::npos) << msg;

  // in-memory meshes: a group without triangles, an open surface, no groups at all
  const SceneDef scene = load_scene(write_scene(dir, "b.yaml", "surfaceRegion: 10", 1));
  TetMesh mesh = read_tet_mesh((dir / "mesh.msh").string());
  SceneDef empty = scene;
  empty.actuators[0].surface_region = "77";
  TetMesh with_empty = mesh;
  with_empty.surface_groups.push_back({77, "spare"});
  msg = input_error([&] { build_model(empty, with_empty); });
  EXPECT_NE(msg.find("actuators[0].surfaceRegion"), std::string::npos) << msg;
  EXPECT_NE(msg.find("physical group 77 'spare'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("has no 3-node triangles"), std::string::npos) << msg;
  TetMesh open = mesh;
  for (std::size_t t = 0; t < open.n_triangles(); ++t)
    if (open.triangle_region[t] == kCavityTag) {
      open.triangles.erase(open.triangles.begin() + 3 * t, open.triangles.begin() + 3 * t + 3);
      open.triangle_region.erase(open.triangle_region.begin() + t);
      break;
    }
  msg = input_error([&] { build_model(scene, open); });
  EXPECT_NE(msg.find("actuators[0].surfaceRegion"), std::string::npos) << msg;
  EXPECT_NE(msg.find("the surface is not closed"), std::string::npos) << msg;
  TetMesh bare = mesh;
  bare.triangles.clear();
  bare.triangle_region.clear();
  bare.surface_groups.clear();
  msg = input_error([&] { build_model(scene, bare); });
  EXPECT_NE(msg.find("the mesh has no physical surface groups"), std::string::npos) << msg;
}
