#pragma once
// Shared by the benchmarks: the real robots (meshes of scenes/, fixed boxes and placement of
// /work/shared/scenes/*/SCENE.md) and clamped structured boxes, as in-code SceneDefs, plus a
// deterministic mildly deformed State whose tangent values are assembled by the engine.
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/model.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"

#ifndef TENDRIL_SOURCE_DIR
#define TENDRIL_SOURCE_DIR "."
#endif

namespace tendril::bench {

/// The calling thread's CPU time as a std::chrono clock: single-threaded kernels timed with it
/// are not inflated when the shared machine deschedules the benchmark.
struct ThreadCpuClock {
  using duration = std::chrono::nanoseconds;
  using rep = duration::rep;
  using period = duration::period;
  using time_point = std::chrono::time_point<ThreadCpuClock>;
  static constexpr bool is_steady = true;
  static time_point now() noexcept {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return time_point(duration(std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec));
  }
};

/// A mesh with its placement and fixed box, ready to become a Model.
struct RobotCase {
  std::string name;
  TetMesh mesh;
  TransformDef transform;
  std::array<double, 6> fixed_box{};  ///< xmin ymin zmin xmax ymax zmax, placed frame
};

/// "finger" | "finger-fine" | "trunk" | "diamond" (SoftRobots meshes and fixed boxes) or "box<nx>x<ny>x<nz>"
/// (unit cells, clamped at x = 0: nx (ny+1)(nz+1) free nodes).
inline RobotCase robot_case(const std::string& name) {
  RobotCase c;
  c.name = name;
  const std::string dir = std::string(TENDRIL_SOURCE_DIR) + "/scenes/";
  if (name == "finger") {  // SCENE.md: box x[-15,5] y[0,10] z[0,15], 22 nodes
    c.mesh = read_tet_mesh(dir + "finger/finger.vtk");
    c.fixed_box = {-15, 0, 0, 5, 10, 15};
  } else if (name == "finger-fine") {  // the Finger remeshed from its STL (scenes/finger/finger-fine.geo)
    c.mesh = read_tet_mesh(dir + "finger/finger-fine.msh");
    c.fixed_box = {-15, 0, 0, 5, 10, 15};
  } else if (name == "trunk") {  // SCENE.md: box x[-20,20] y[-20,20] z[0,20], 86 nodes
    c.mesh = read_tet_mesh(dir + "trunk/trunk.vtk");
    c.fixed_box = {-20, -20, 0, 20, 20, 20};
  } else if (name == "diamond") {  // SCENE.md: rotation [90,0,0], translation [0,0,35]; box
    c.mesh = read_tet_mesh(dir + "diamond/diamond.vtk");  // x[-15,15] y[-15,15] z[-40,10], 58 nodes
    c.transform.rotation_deg = {90, 0, 0};
    c.transform.translation = {0, 0, 35};
    c.fixed_box = {-15, -15, -40, 15, 15, 10};
  } else if (name.rfind("box", 0) == 0) {
    int nx = 0, ny = 0, nz = 0;
    if (std::sscanf(name.c_str() + 3, "%dx%dx%d", &nx, &ny, &nz) != 3) throw std::invalid_argument("bad box " + name);
    c.mesh = box_mesh({double(nx), double(ny), double(nz)}, {nx, ny, nz});
    c.fixed_box = {-1e-9, -1, -1, 1e-9, ny + 1.0, nz + 1.0};
  } else {
    throw std::invalid_argument("unknown robot " + name);
  }
  return c;
}

/// The scene of a case: E = 1e4, nu = 0.45, corotational (polar), no gravity, direct CHOLMOD
/// solve with the given factor kind ("auto" | "supernodal" | "simplicial") and ordering.
inline SceneDef robot_scene(const RobotCase& c, const std::string& factor, const std::string& ordering) {
  SceneDef s;
  s.path = "bench:" + c.name;
  s.transform = c.transform;
  s.material.young = 1e4;
  s.material.poisson = 0.45;
  s.material.mass_density = 1.0;  // node masses give a gravity-like right-hand side
  FixedDef clamp;
  clamp.select.kind = Selector::Kind::Box;
  clamp.select.box = c.fixed_box;
  clamp.select.where = "fixed[0]";
  s.fixed.push_back(clamp);
  s.solver.linear = LinearSolverKind::Cholmod;
  s.solver.cholesky = {solvers::parse_factor_kind(factor), solvers::parse_ordering(ordering)};
  return s;
}

/// Models cached per (case, factor, ordering): the analysis of a 300k-DOF pattern takes seconds.
inline std::shared_ptr<const Model> cached_model(const std::string& name, const std::string& factor,
                                                 const std::string& ordering) {
  static std::map<std::string, std::shared_ptr<const Model>> models;
  auto& m = models[name + "/" + factor + "/" + ordering];
  if (!m) {
    RobotCase c = robot_case(name);
    m = build_model(robot_scene(c, factor, ordering), std::move(c.mesh));
  }
  return m;
}

/// Typical edge length: that of a regular tetrahedron of the mean volume.
inline double edge_length(const Model& m) {
  double v = 0;
  for (double x : m.volume) v += x;
  return std::cbrt(6 * std::sqrt(2.0) * v / m.n_tets);
}

/// Sets a uniform random displacement of amplitude `relative` x edge length on the free DOFs
/// (seeded), then runs stage rotations and stage internal_forces with the tangent.
inline void deform_and_assemble(const Model& m, State& st, double relative, unsigned seed) {
  std::mt19937 rng(seed);
  const double a = relative * edge_length(m);
  std::uniform_real_distribution<double> u(-a, a);
  std::fill(st.u.begin(), st.u.end(), 0.0);
  for (int32_t i = 0; i < m.n_free; ++i) st.u[m.free_dofs[i]] = u(rng);
  step::rotations(m, st);
  step::internal_forces(m, st, true, step::Balance::Static);
}

/// A gravity-like right-hand side on the free DOFs: -node mass along z (unit density).
inline std::vector<double> gravity_rhs(const Model& m) {
  std::vector<double> b(m.n_free, 0.0);
  for (int32_t i = 0; i < m.n_free; ++i)
    if (m.free_dofs[i] % 3 == 2) b[i] = -m.node_mass[m.free_dofs[i] / 3];
  return b;
}

}  // namespace tendril::bench
