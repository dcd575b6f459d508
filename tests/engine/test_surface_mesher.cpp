// The STL mesher (engine/mesh_gen/surface_mesher.*, surface_check.*, surface_mesh_cache.*).
// References: volumes by the divergence theorem over the input triangles computed here, the
// analytic volumes of the box and sphere they approximate, an independent numpy read of the
// bundled STLs (volumes and the Springy surface's intersecting pair), and invariants (positive
// elements, determinism).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "engine/error.hpp"
#include "engine/mesh_gen/primitive_surfaces.hpp"
#include "engine/mesh_gen/surface_check.hpp"
#include "engine/mesh_gen/surface_mesh_cache.hpp"
#include "engine/mesh_gen/surface_mesher.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/batch/sweep.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "support/stl_shapes.hpp"
#include "support/test_support.hpp"

namespace tendril {
namespace {

namespace fs = std::filesystem;

// the library's primitives, named as the tests' files
TriSurface box_surface(std::array<double, 3> lo, std::array<double, 3> hi) {
  TriSurface s = tendril::box_surface(lo, hi);
  s.source = "box.stl";
  return s;
}

TriSurface sphere_surface(std::array<double, 3> c, double r, int levels) {
  TriSurface s = tendril::sphere_surface(c, r, levels);
  s.source = "sphere.stl";
  return s;
}

void write_stl(const fs::path& path, const TriSurface& s) { test::write_stl_binary(path, s); }

double surface_volume(const TriSurface& s) {
  std::vector<int32_t> all(s.n_triangles());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int32_t>(i);
  return enclosed_volume(s.vertices, s.triangles, all);
}

double region_volume(const TetMesh& m, int region) {
  double v = 0;
  for (std::size_t e = 0; e < m.n_tets(); ++e) {
    if (region >= 0 && m.region[e] != region) continue;
    double a[3][3];
    const double* x0 = &m.nodes[3 * static_cast<std::size_t>(m.tets[4 * e])];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) a[k][d] = m.nodes[3 * static_cast<std::size_t>(m.tets[4 * e + k + 1]) + d] - x0[d];
    v += (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
          a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])) / 6;
  }
  return v;
}

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

SurfaceMeshOptions sized(double h) {
  SurfaceMeshOptions o;
  o.size = h;
  return o;
}

// A sphere (radius 10, 2,048 facets of about 1.1): at element size 1.5 the tetrahedra fill what
// the facets enclose to 1% (the remeshed surface's chords cut the facets: 1.45% at size 2), none
// is inverted or flat, and the same input gives the same mesh bit for bit.
TEST(SurfaceMesher, SphereVolumeQualityAndDeterminism) {
  const TriSurface s = sphere_surface({0, 0, 0}, 10, 4);
  const double enclosed = surface_volume(s);
  EXPECT_NEAR(enclosed, 4.0 / 3 * M_PI * 1000, 0.01 * 4.0 / 3 * M_PI * 1000);  // the facets approximate the sphere
  const SurfaceMesh m = mesh_surfaces({s}, sized(1.5), "sphere");
  EXPECT_GT(m.mesh.n_tets(), 500u);
  EXPECT_NEAR(region_volume(m.mesh, -1), enclosed, 0.01 * enclosed);
  EXPECT_NEAR(m.report.mesh_volume, region_volume(m.mesh, -1), 1e-9 * enclosed);
  EXPECT_NEAR(m.report.surface_volume, enclosed, 1e-9 * enclosed);
  EXPECT_EQ(m.report.quality.n_nonpositive, 0u);
  EXPECT_GT(m.report.quality.min_dihedral_deg, 5.0);
  EXPECT_GT(m.report.quality.min_radius_ratio, 0.1);
  EXPECT_GT(m.report.quality.mean_radius_ratio, 0.6);
  std::size_t counted = 0;
  for (std::size_t c : m.report.quality.radius_ratio_histogram) counted += c;
  EXPECT_EQ(counted, m.mesh.n_tets());
  for (int32_t r : m.mesh.region) EXPECT_EQ(r, 1);
  const SurfaceMesh again = mesh_surfaces({s}, sized(1.5), "sphere");
  EXPECT_EQ(again.mesh.nodes, m.mesh.nodes);
  EXPECT_EQ(again.mesh.tets, m.mesh.tets);
  // a finer size gives more elements
  EXPECT_GT(mesh_surfaces({s}, sized(1.0), "sphere").mesh.n_tets(), 2 * m.mesh.n_tets());
}

// Mesh quality of single known elements: the regular tetrahedron (dihedral acos(1/3), radius
// ratio 1) and a right-corner one (dihedral 90 and acos(1/sqrt 3) = 54.7356 deg, radius ratio
// 3 r_in / R with r_in = 1 / (3 + sqrt 3) and R = sqrt(3) / 2).
TEST(SurfaceMesher, QualityOfKnownElements) {
  TetMesh reg;
  reg.nodes = {1, 1, 1, -1, 1, -1, 1, -1, -1, -1, -1, 1};
  reg.tets = {0, 1, 2, 3};
  reg.region = {0};
  MeshQuality q = mesh_quality(reg);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / 3) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg, std::acos(1.0 / 3) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(q.min_radius_ratio, 1.0, 1e-12);
  TetMesh corner;
  corner.nodes = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  corner.tets = {0, 1, 2, 3};
  corner.region = {0};
  q = mesh_quality(corner);
  EXPECT_NEAR(q.max_dihedral_deg, 90, 1e-9);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1 / std::sqrt(3.0)) * 180 / M_PI, 1e-9);
  EXPECT_NEAR(q.min_radius_ratio, 3 * (1 / (3 + std::sqrt(3.0))) / (std::sqrt(3.0) / 2), 1e-12);
  corner.tets = {0, 2, 1, 3};  // inverted
  q = mesh_quality(corner);
  EXPECT_EQ(q.n_nonpositive, 1u);
}

// A box with a spherical hole: as a cavity (a named wall, the hole's volume missing) and as an
// inclusion (a second region that fills it); each volume to 1% of what the facets enclose. The
// box is meshed at size 4, the ball at 1 through a refinement ball around it.
TEST(SurfaceMesher, CavityAndInclusionRegions) {
  const TriSurface box = box_surface({-20, -20, -20}, {20, 20, 20});
  const TriSurface ball = sphere_surface({2, -1, 3}, 8, 3);
  const double vb = surface_volume(box), vs = surface_volume(ball);
  EXPECT_NEAR(vb, 64000, 1e-9);
  SurfaceMeshOptions o = sized(4);
  o.refine.push_back({MeshRefinement::Kind::Ball, {2, -1, 3, 10, 0, 0}, 1.0});
  const SurfaceMesh cav = mesh_surfaces({box, ball}, o, "holed");
  EXPECT_EQ(cav.report.n_bodies, 1);
  EXPECT_EQ(cav.report.n_cavities, 1);
  ASSERT_EQ(cav.mesh.surface_groups.size(), 1u);
  EXPECT_EQ(cav.mesh.surface_groups[0].name, "cavity");
  EXPECT_NEAR(region_volume(cav.mesh, 1), vb - vs, 0.01 * (vb - vs));
  // the wall's triangles enclose the hole, facing out of it
  std::vector<int32_t> wall(cav.mesh.n_triangles());
  for (std::size_t i = 0; i < wall.size(); ++i) wall[i] = static_cast<int32_t>(i);
  EXPECT_NEAR(enclosed_volume(cav.mesh.nodes, cav.mesh.triangles, wall), vs, 0.01 * vs);

  o.inner_as_inclusion = true;
  const SurfaceMesh inc = mesh_surfaces({box, ball}, o, "inclusion");
  EXPECT_EQ(inc.report.n_inclusions, 1);
  EXPECT_EQ(inc.mesh.surface_groups.at(0).name, "inclusion");
  EXPECT_NEAR(region_volume(inc.mesh, 2), vs, 0.01 * vs);
  EXPECT_NEAR(region_volume(inc.mesh, 1), vb - vs, 0.01 * (vb - vs));
  EXPECT_NEAR(region_volume(inc.mesh, -1), vb, 1e-6 * vb);
  // conforming: the regions share their nodes on the wall (no duplicated coordinates)
  std::map<std::array<double, 3>, int> seen;
  for (std::size_t n = 0; n < inc.mesh.n_nodes(); ++n)
    ++seen[{inc.mesh.nodes[3 * n], inc.mesh.nodes[3 * n + 1], inc.mesh.nodes[3 * n + 2]}];
  for (const auto& [p, count] : seen) EXPECT_EQ(count, 1);
}

// A ball refinement puts smaller elements near its centre than the same mesh without it.
TEST(SurfaceMesher, RefinementShrinksElementsLocally) {
  const TriSurface box = box_surface({0, 0, 0}, {30, 10, 10});
  SurfaceMeshOptions o = sized(3);
  const SurfaceMesh plain = mesh_surfaces({box}, o, "plain");
  o.refine.push_back({MeshRefinement::Kind::Ball, {5, 5, 5, 4, 0, 0}, 0.8});
  const SurfaceMesh fine = mesh_surfaces({box}, o, "refined");
  auto near_volume = [](const TetMesh& m) {  // mean element volume with a centroid within 3 of (5,5,5)
    double v = 0;
    int n = 0;
    for (std::size_t e = 0; e < m.n_tets(); ++e) {
      double c[3] = {0, 0, 0};
      for (int k = 0; k < 4; ++k)
        for (int d = 0; d < 3; ++d) c[d] += 0.25 * m.nodes[3 * static_cast<std::size_t>(m.tets[4 * e + k]) + d];
      if ((c[0] - 5) * (c[0] - 5) + (c[1] - 5) * (c[1] - 5) + (c[2] - 5) * (c[2] - 5) < 9) {
        TetMesh one;
        one.nodes = m.nodes;
        one.tets.assign(m.tets.begin() + 4 * e, m.tets.begin() + 4 * e + 4);
        one.region = {0};
        v += region_volume(one, -1), ++n;
      }
    }
    return v / n;
  };
  EXPECT_LT(near_volume(fine.mesh), 0.2 * near_volume(plain.mesh));
  EXPECT_NEAR(region_volume(fine.mesh, -1), 3000, 1e-6 * 3000);
}

// Refusals name the file and say where: open, non-manifold, self-intersecting, inconsistently
// oriented, degenerate, nested too deep, and bad sizes. (Intersections are found where an edge
// passes strictly through a triangle, or coplanar triangles overlap; crossings exactly through
// edges or vertices, as in two overlapping cubes on a common grid, are not: documented.)
TEST(SurfaceMesher, BadSurfacesAreClearErrors) {
  TriSurface open = box_surface({0, 0, 0}, {1, 1, 1});
  open.triangles.resize(open.triangles.size() - 3);
  std::string msg = input_error([&] { mesh_surfaces({open}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("box.stl: triangle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("open: 3 edges"), std::string::npos) << msg;

  // two cubes sharing one edge: that edge has four triangles
  TriSurface two = box_surface({0, 0, 0}, {1, 1, 1});
  SurfaceSet pair = combine_surfaces({two, box_surface({1, 1, 0}, {2, 2, 1})});
  // weld the shared edge's vertices (x = y = 1) of the second cube onto the first's
  for (std::size_t v = 8; v < 16; ++v)
    if (pair.surface.vertices[3 * v] == 1 && pair.surface.vertices[3 * v + 1] == 1)
      for (int32_t& t : pair.surface.triangles)
        if (t == static_cast<int32_t>(v)) t = pair.surface.vertices[3 * v + 2] == 0 ? 3 : 7;
  TriSurface welded = pair.surface;
  welded.source = "welded.stl";
  msg = input_error([&] { mesh_surfaces({welded}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("non-manifold"), std::string::npos) << msg;
  EXPECT_NE(msg.find("4 triangles"), std::string::npos) << msg;

  TriSurface overlap = combine_surfaces({box_surface({0, 0, 0}, {2, 2, 2}), box_surface({1.1, 0.9, 1.3}, {3, 3, 3})}).surface;
  overlap.source = "overlap.stl";
  msg = input_error([&] { mesh_surfaces({overlap}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("intersect"), std::string::npos) << msg;

  // an inner surface that coincides with a face of the outer one (coplanar overlap)
  msg = input_error([&] { mesh_surfaces({box_surface({0, 0, 0}, {2, 2, 2}), box_surface({0, 0.5, 0.5}, {1, 1.5, 1.5})}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("intersect"), std::string::npos) << msg;

  TriSurface flipped = box_surface({0, 0, 0}, {1, 1, 1});
  std::swap(flipped.triangles[1], flipped.triangles[2]);
  msg = input_error([&] { mesh_surfaces({flipped}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("inconsistently oriented"), std::string::npos) << msg;

  // a shell of two triangles lying on each other encloses nothing
  TriSurface sheet;
  sheet.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  sheet.triangles = {0, 1, 2, 0, 2, 1};
  sheet.source = "sheet.stl";
  msg = input_error([&] { mesh_surfaces({sheet}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("encloses no volume"), std::string::npos) << msg;

  // a cube with one corner pushed through the opposite faces: its edges cross them
  {
    TriSurface tent = box_surface({0, 0, 0}, {4, 4, 4});
    tent.vertices[3 * 7] = -2, tent.vertices[3 * 7 + 1] = 1, tent.vertices[3 * 7 + 2] = 1;
    tent.source = "tent.stl";
    msg = input_error([&] { mesh_surfaces({tent}, sized(0.5), "t"); });
    EXPECT_NE(msg.find("intersect"), std::string::npos) << msg;
  }

  TriSurface flat = box_surface({0, 0, 0}, {1, 1, 1});
  flat.triangles[1] = flat.triangles[0];
  msg = input_error([&] { mesh_surfaces({flat}, sized(0.5), "t"); });
  EXPECT_NE(msg.find("degenerate"), std::string::npos) << msg;

  msg = input_error([&] {
    mesh_surfaces({box_surface({0, 0, 0}, {9, 9, 9}), box_surface({1, 1, 1}, {8, 8, 8}), box_surface({2, 2, 2}, {7, 7, 7})},
                  sized(1), "t");
  });
  EXPECT_NE(msg.find("inside 2 others"), std::string::npos) << msg;

  const TriSurface good = box_surface({0, 0, 0}, {1, 1, 1});
  EXPECT_NE(input_error([&] { mesh_surfaces({good}, sized(0), "cube"); }).find("cube: the mesh size must be a positive"),
            std::string::npos);
  EXPECT_NE(input_error([&] { mesh_surfaces({good}, sized(-1), "cube"); }).find("positive"), std::string::npos);
  // a size that would ask for about 8.5e9 elements is refused before gmsh runs
  msg = input_error([&] { mesh_surfaces({box_surface({0, 0, 0}, {100, 100, 100})}, sized(0.001), "cube"); });
  EXPECT_NE(msg.find("would give about"), std::string::npos) << msg;
  SurfaceMeshOptions o = sized(0.5);
  o.refine.push_back({MeshRefinement::Kind::Ball, {0, 0, 0, -1, 0, 0}, 0.1});
  EXPECT_NE(input_error([&] { mesh_surfaces({good}, o, "cube"); }).find("radius"), std::string::npos);
}

// The bundled CAD surfaces: the Finger and the PneuNet (whose chamber is an inner shell of the
// same file) mesh to 1% of their enclosed volumes (18,508.66 and 51,162.50 mm^3 by numpy); the
// SoftRobots Springy surface is refused: its triangles 282 and 289 (which share a vertex) cross,
// as do 289 and 406 (numpy: an edge of one passes through the other at barycentric coordinates
// all > 0, (0.889, 0.009, 0.103) for 282's edge in 289).
TEST(SurfaceMesher, BundledSurfaces) {
  const SurfaceMesh finger = mesh_surfaces({read_stl(test::source_path("scenes/finger/finger.stl"))}, sized(3), "finger");
  EXPECT_NEAR(finger.report.surface_volume, 18508.66, 0.01);
  EXPECT_NEAR(finger.report.mesh_volume, 18508.66, 0.01 * 18508.66);
  EXPECT_EQ(finger.report.quality.n_nonpositive, 0u);
  const SurfaceMesh pn = mesh_surfaces({read_stl(test::source_path("scenes/pneunet/pneunetCut.stl"))}, sized(4), "pneunet");
  EXPECT_EQ(pn.report.n_cavities, 1);
  EXPECT_NEAR(pn.report.mesh_volume, 51162.50, 0.01 * 51162.50);
  const std::string msg =
      input_error([&] { mesh_surfaces({read_stl(test::source_path("scenes/accordion/Springy.stl"))}, sized(0.3), "springy"); });
  EXPECT_NE(msg.find("Springy.stl: triangle 282 and"), std::string::npos) << msg;
  EXPECT_NE(msg.find("triangle 289 intersect"), std::string::npos) << msg;
}

// `mesh: {surface: ..., size: ...}` in a scene: meshed once into the cache, read back after; a
// different size is another file; the cavity wall the mesher names gives the cavity volume of
// the STL it came from (the chamber of pneunetCut.stl: 8,887.5 mm^3, planar faces, so to 1e-9).
TEST(SurfaceMesher, SceneMeshIsCachedByContent) {
  const fs::path dir = test::temp_dir("surface-scene");
  const fs::path cache = dir / "cache";
  ::setenv("TENDRIL_MESH_CACHE", cache.string().c_str(), 1);
  fs::copy_file(test::source_path("scenes/pneunet/pneunetCut.stl"), dir / "body.stl");
  auto scene = [&](double size) {
    return test::write_text(dir / "s.yaml",
                            "units: mm-kg-s\nmesh: {surface: body.stl, size: " + std::to_string(size) +
                                "}\nmaterial: {youngModulus: 500, poissonRatio: 0.3}\nfixed: [{box: [-10, 0, -20, 0, 30, 20]}]\n"
                                "actuators:\n  - {name: c, type: cavity, surfaceRegion: cavity, valueType: pressure, value: 1}\n"
                                "effectors: [{name: tip, point: [-115, 25, 0]}]\ntask: forward\n");
  };
  auto cached = [&] {
    std::vector<fs::path> files;
    if (fs::exists(cache))
      for (const auto& e : fs::directory_iterator(cache)) files.push_back(e.path());
    return files;
  };
  const SceneDef a = load_scene(scene(5));
  EXPECT_TRUE(a.mesh_path.empty());  // loading parses; the Model's build meshes
  EXPECT_TRUE(cached().empty());
  const auto model = build_model(a);
  ASSERT_EQ(cached().size(), 1u);
  const fs::path file = cached().front();
  EXPECT_EQ(file.extension(), ".msh");
  const auto stamp = fs::last_write_time(file);
  build_model(load_scene(scene(5)));
  EXPECT_EQ(cached().size(), 1u);
  EXPECT_EQ(fs::last_write_time(file), stamp);  // read back, not meshed again
  build_model(load_scene(scene(6)));
  EXPECT_EQ(cached().size(), 2u);
  EXPECT_NEAR(model->constraints.actuators.at(0).rest_measure, 8887.5, 1e-9 * 8887.5);

  // scene errors name the field
  EXPECT_NE(input_error([&] { load_scene(scene(-1)); }).find("mesh.size: must be positive"), std::string::npos);
  test::write_text(dir / "t.yaml", "mesh: {surface: nowhere.stl, size: 1}\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\n");
  EXPECT_NE(input_error([&] { load_scene((dir / "t.yaml").string()); }).find("mesh.surface: surface file not found"),
            std::string::npos);
  test::write_text(dir / "u.yaml", "mesh: {surface: body.stl, size: 1, sizes: 2}\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\n");
  EXPECT_NE(input_error([&] { load_scene((dir / "u.yaml").string()); }).find("mesh.sizes: unknown key"), std::string::npos);
  TriSurface open = box_surface({0, 0, 0}, {1, 1, 1});
  open.triangles.resize(open.triangles.size() - 3);
  write_stl(dir / "open.stl", open);
  test::write_text(dir / "o.yaml", "mesh: {surface: open.stl, size: 1}\nmaterial: {youngModulus: 5, poissonRatio: 0.3}\n"
                                   "fixed: [{box: [-1, -1, -1, 2, 2, 0.1]}]\n");
  const std::string msg = input_error([&] { build_model(load_scene((dir / "o.yaml").string())); });
  EXPECT_EQ(msg.rfind((dir / "o.yaml").string() + ":1: mesh: ", 0), 0u) << msg;  // the scene field first
  EXPECT_NE(msg.find("open.stl: triangle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("the surface is open"), std::string::npos) << msg;
  ::unsetenv("TENDRIL_MESH_CACHE");
  fs::remove_all(dir);
}

// A design sweep over mesh.size meshes the surfaces again per design (two sizes, two cache
// files) and loads each mesh; a finer mesh of this bending chamber deflects more (linear
// tetrahedra are too stiff in bending, less so when finer). Other mesh parameters are refused.
TEST(SurfaceMesher, DesignSweepOverTheMeshSize) {
  const fs::path dir = test::temp_dir("surface-sweep");
  ::setenv("TENDRIL_MESH_CACHE", (dir / "cache").string().c_str(), 1);
  fs::copy_file(test::source_path("scenes/pneunet/pneunetCut.stl"), dir / "body.stl");
  const std::string base =
      "units: mm-kg-s\nmesh: {surface: body.stl, size: 8}\nmaterial: {youngModulus: 500, poissonRatio: 0.3}\n"
      "fixed: [{box: [-10, 0, -20, 0, 30, 20]}]\n"
      "actuators: [{name: c, type: cavity, surfaceRegion: cavity, valueType: pressure, value: 0}]\n"
      "effectors: [{name: tip, point: [-115, 25, 0]}]\ntask: forward\nmode: converged\n"
      "sweep:\n  kind: design\n  inputs:\n";
  test::write_text(dir / "s.yaml", base + "    - {parameter: mesh.size, values: [8, 6]}\n  load: {actuator: c, values: [0, 10]}\n");
  const SweepOutcome o = run_sweep((dir / "s.yaml").string(), (dir / "out").string(), false);
  EXPECT_EQ(o.samples, 4);
  EXPECT_EQ(o.converged, 4);
  int cached = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache")) cached += e.path().extension() == ".msh";
  EXPECT_EQ(cached, 2);  // the scene's own size 8 is one of them
  std::ifstream in(dir / "out" / "designs.csv");
  std::string header, d8, d6;
  std::getline(in, header), std::getline(in, d8), std::getline(in, d6);
  auto column = [&](const std::string& row, const std::string& name) {
    std::stringstream hs(header), rs(row);
    std::string h, v;
    while (std::getline(hs, h, ',') && std::getline(rs, v, ','))
      if (h == name) return std::stod(v);
    return std::nan("");
  };
  EXPECT_EQ(column(d8, "mesh.size"), 8);
  EXPECT_GT(column(d6, "tip_displacement_at_max_load"), column(d8, "tip_displacement_at_max_load"));
  test::write_text(dir / "b.yaml", base + "    - {parameter: mesh.featureAngle, values: [30, 40]}\n  load: {actuator: c, values: [0, 10]}\n");
  const std::string msg = input_error([&] { load_scene((dir / "b.yaml").string()); });
  EXPECT_NE(msg.find("takes mesh.size as a design parameter"), std::string::npos) << msg;
  ::unsetenv("TENDRIL_MESH_CACHE");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tendril
