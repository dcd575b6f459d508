#include "engine/model.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <atomic>
#include <algorithm>
#include <functional>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <numeric>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "engine/constraints/cable.hpp"
#include "engine/constraints/cavity.hpp"
#include "engine/constraints/contact.hpp"
#include "engine/error.hpp"
#include "engine/mesh_gen/generate.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/select.hpp"
#include "engine/state.hpp"
#include "kernels/tet_element.hpp"

namespace tendril {

namespace {

std::atomic<long> g_symbolic_analyses{0};

constexpr double kPi = 3.14159265358979323846;

void place_points(const TransformDef& t, double* nodes, std::size_t n_points) {
  const Eigen::Matrix3d rot =
      (Eigen::AngleAxisd(t.rotation_deg[2] * kPi / 180, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(t.rotation_deg[1] * kPi / 180, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(t.rotation_deg[0] * kPi / 180, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Vector3d tr(t.translation[0], t.translation[1], t.translation[2]);
  for (std::size_t n = 0; n < n_points; ++n) {
    Eigen::Map<Eigen::Vector3d> p(nodes + 3 * n);
    p = rot * (t.scale * p) + tr;
  }
}

// Sorts the elements along a Morton curve of their centroids (stable, deterministic).
void sort_elements_spatially(Model& m) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (int32_t n = 0; n < m.n_nodes; ++n) {
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * n]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d scale = ((hi - lo).array().max(1e-300)).inverse().matrix() * double((1 << 21) - 1);
  auto spread = [](uint64_t v) {  // 21 bits -> every third of 63 bits
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  std::vector<std::pair<uint64_t, int32_t>> key(m.n_tets);
  for (int32_t e = 0; e < m.n_tets; ++e) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) c += 0.25 * Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * m.tets[4 * e + k]]);
    const Eigen::Vector3d q = (c - lo).cwiseProduct(scale);
    key[e] = {spread(uint64_t(q.x())) | spread(uint64_t(q.y())) << 1 | spread(uint64_t(q.z())) << 2, e};
  }
  std::sort(key.begin(), key.end());
  std::vector<int32_t> tets(m.tets.size()), region(m.n_tets);
  m.element_file_id.resize(m.n_tets);
  for (int32_t e = 0; e < m.n_tets; ++e) {
    const int32_t f = key[e].second;
    m.element_file_id[e] = f;
    std::copy_n(&m.tets[4 * f], 4, &tets[4 * e]);
    region[e] = m.region[f];
  }
  m.tets = std::move(tets);
  m.region = std::move(region);
}

void compute_element_data(Model& m) {
  m.inv_dm.resize(9 * std::size_t(m.n_tets));
  m.volume.resize(m.n_tets);
  m.rest_frame_t.resize(9 * std::size_t(m.n_tets));
  for (int32_t e = 0; e < m.n_tets; ++e) {
    Eigen::Matrix<double, 3, 4> p;
    for (int k = 0; k < 4; ++k) p.col(k) = Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * m.tets[4 * e + k]]);
    Eigen::Matrix3d inv;
    double vol;
    kernels::tet_rest_data(p.col(0), p.col(1), p.col(2), p.col(3), inv, vol);
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&m.inv_dm[9 * e]) = inv;
    m.volume[e] = vol;
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&m.rest_frame_t[9 * e]) =
        kernels::edge_frame(p).transpose();
  }
}

bool same_law(const kernels::HyperLaw& a, const kernels::HyperLaw& b) {
  if (a.c10 != b.c10 || a.c20 != b.c20 || a.c30 != b.c30 || a.c01 != b.c01 || a.n_ogden != b.n_ogden ||
      a.sofa_mu != b.sofa_mu || a.sofa_lambda != b.sofa_lambda || a.fitted_max_stretch != b.fitted_max_stretch)
    return false;
  for (int i = 0; i < 3; ++i)
    if (a.inv_d[i] != b.inv_d[i]) return false;
  for (int p = 0; p < a.n_ogden; ++p)
    if (a.ogden_mu[p] != b.ogden_mu[p] || a.ogden_alpha[p] != b.ogden_alpha[p]) return false;
  return true;
}

// Per element: the linear part (lambda, mu) and the hyperelastic part (a law, or none). A
// replacing entry sets both (the other part to zero); `add: true` adds to both. The distinct laws
// are kept once each in Model::hyper_laws.
void assign_materials(Model& m, const SceneDef& s) {
  std::vector<kernels::HyperLaw> law(m.n_tets);
  std::vector<char> has_law(m.n_tets, 0);
  auto linear_of = [](const std::optional<kernels::HyperLaw>& h, double young, double poisson) {
    return h ? Eigen::Vector2d(0, 0) : kernels::lame(young, poisson);
  };
  const Eigen::Vector2d base = linear_of(s.material.hyper, s.material.young, s.material.poisson);
  m.lambda.assign(m.n_tets, base[0]);
  m.mu.assign(m.n_tets, base[1]);
  if (s.material.hyper) {
    std::fill(law.begin(), law.end(), *s.material.hyper);
    std::fill(has_law.begin(), has_law.end(), 1);
  }
  // a body's own material replaces the scene's on its elements (before the `materials` entries)
  for (std::size_t b = 0; b < s.bodies.size() && !m.node_body.empty(); ++b) {
    if (!s.bodies[b].material) continue;
    const MaterialDef& d = *s.bodies[b].material;
    const Eigen::Vector2d l = linear_of(d.hyper, d.young, d.poisson);
    for (int32_t e = 0; e < m.n_tets; ++e) {
      if (m.node_body[m.tets[4 * e]] != int32_t(b)) continue;
      m.lambda[e] = l[0];
      m.mu[e] = l[1];
      law[e] = d.hyper.value_or(kernels::HyperLaw{});
      has_law[e] = d.hyper.has_value();
    }
  }
  for (const MaterialRegionDef& r : s.materials) {
    const Eigen::Vector2d l = linear_of(r.hyper, r.young, r.poisson);
    for (int32_t e : select_elements(r.select, m.rest, m.tets, m.region)) {
      if (r.add) {
        m.lambda[e] += l[0];
        m.mu[e] += l[1];
        if (r.hyper) {
          if (!law[e].add(*r.hyper))
            throw InputError(r.where + ": stacking this material gives more than " +
                             std::to_string(kernels::HyperLaw::kMaxOgden) + " Ogden terms in one element");
          has_law[e] = 1;
        }
      } else {
        m.lambda[e] = l[0];
        m.mu[e] = l[1];
        law[e] = r.hyper.value_or(kernels::HyperLaw{});
        has_law[e] = r.hyper.has_value();
      }
    }
  }
  m.hyper_laws.clear();
  m.hyper_law.assign(m.n_tets, -1);
  m.young.assign(m.n_tets, 0.0);
  m.poisson.assign(m.n_tets, 0.0);
  for (int32_t e = 0; e < m.n_tets; ++e) {
    // the small-strain moduli of the element (linear part plus the law's limit), for output
    double mu0 = m.mu[e], k0 = m.lambda[e] + 2.0 / 3.0 * m.mu[e];
    if (has_law[e]) {
      std::size_t i = 0;
      while (i < m.hyper_laws.size() && !same_law(m.hyper_laws[i], law[e])) ++i;
      if (i == m.hyper_laws.size()) m.hyper_laws.push_back(law[e]);
      m.hyper_law[e] = int32_t(i);
      mu0 += law[e].shear_modulus();
      k0 += law[e].bulk_modulus();
    }
    m.young[e] = 9 * k0 * mu0 / (3 * k0 + mu0);
    m.poisson[e] = (3 * k0 - 2 * mu0) / (2 * (3 * k0 + mu0));
  }
  if (m.hyper_laws.empty()) m.hyper_law.clear();
  double young_max = 0;
  for (double y : m.young) young_max = std::max(young_max, std::isfinite(y) ? y : 0.0);
  m.force_scale = young_max * m.length_scale * m.length_scale;
  // Drucker stability of each material met in the mesh: warned at load, checked against the
  // stretches reached after a run (hyperelastic_report)
  m.hyper_stable.clear();
  const char* paths[3] = {"uniaxial", "equibiaxial", "pure shear"};
  for (const kernels::HyperLaw& law : m.hyper_laws) {
    const kernels::StableRange r = kernels::drucker_stable_range(law);
    m.hyper_stable.push_back(r);
    std::string ranges;
    for (int k = 0; k < 3; ++k)
      if (r.lo[k] > 0.1 || r.hi[k] < 10)
        ranges += fmt::format("{}{} [{:.3g}, {:.3g}]", ranges.empty() ? "" : ", ", paths[k], r.lo[k], r.hi[k]);
    if (!ranges.empty())
      spdlog::warn("{}: a hyperelastic material (small-strain shear modulus {:.4g}) is Drucker-stable only within "
                   "stretches {} (scanned 0.1 to 10): results past them are not physical",
                   s.path, law.shear_modulus(), ranges);
  }
}

// The quasi-static problem is singular when some connected part of the mesh can still move
// rigidly: its fixed DOFs must remove all 6 rigid motions u = t + w x (x - c). Per component
// (tetrahedra sharing nodes), the fixed DOFs' rows of that 6-parameter map must have rank 6,
// judged by the eigenvalues of their normal matrix (coordinates centred and scaled by the body
// size, tolerance 1e-10 of the largest).
void check_rigid_modes(const Model& m, const SceneDef& s, const std::vector<char>& fixed, const std::vector<char>& used) {
  std::vector<int32_t> parent(m.n_nodes);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (int32_t e = 0; e < m.n_tets; ++e)
    for (int k = 1; k < 4; ++k) {
      const int32_t a = find(m.tets[4 * e]), b = find(m.tets[4 * e + k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::map<int32_t, std::vector<int32_t>> parts;
  for (int32_t n = 0; n < m.n_nodes; ++n)
    if (used[n]) parts[find(n)].push_back(n);
  const double scale = std::max(m.length_scale, 1e-300);
  int index = 0;
  for (const auto& [root, nodes] : parts) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int32_t n : nodes) c += Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * n]);
    c /= double(nodes.size());
    Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
    for (int32_t n : nodes) {
      const Eigen::Vector3d x = (Eigen::Map<const Eigen::Vector3d>(&m.rest[3 * n]) - c) / scale;
      const double rows[3][6] = {{1, 0, 0, 0, x[2], -x[1]}, {0, 1, 0, -x[2], 0, x[0]}, {0, 0, 1, x[1], -x[0], 0}};
      for (int a = 0; a < 3; ++a) {
        if (!fixed[3 * n + a]) continue;
        Eigen::Map<const Eigen::Matrix<double, 6, 1>> r(rows[a]);
        ata += r * r.transpose();
      }
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(ata);
    const double top = std::max(eig.eigenvalues().maxCoeff(), 0.0);
    int free_modes = 0;
    for (int k = 0; k < 6; ++k) free_modes += !(eig.eigenvalues()[k] > 1e-10 * top) || top == 0;
    if (free_modes > 0) {
      char where[160];
      std::snprintf(where, sizeof where, "%zu nodes around (%.4g, %.4g, %.4g)", nodes.size(), c[0], c[1], c[2]);
      throw InputError(s.path + ": fixed: " + (parts.size() > 1 ? "part " + std::to_string(index) + " of the mesh (" : "the body (") +
                       where + ") can still move rigidly: its fixed nodes and axes leave " + std::to_string(free_modes) +
                       " of its 6 rigid motions free, so the static problem is singular; fix more nodes or axes "
                       "(at least three non-collinear nodes in all axes, or equivalent)");
    }
    ++index;
  }
}

void build_dofs(Model& m, const SceneDef& s) {
  std::vector<char> fixed(3 * std::size_t(m.n_nodes), 0);
  for (const FixedDef& f : s.fixed) {
    PrescribedGroup g;
    g.nodes = select_nodes(f.select, m.rest, m.tets, m.region);
    g.axes = f.axes;
    g.displacement = f.displacement;
    g.has_rotation = f.has_rotation;
    g.center = f.rotation_center;
    const Eigen::Vector3d axis = Eigen::Vector3d(f.rotation_axis[0], f.rotation_axis[1], f.rotation_axis[2]).normalized();
    g.axis = {axis[0], axis[1], axis[2]};
    g.angle_rad = f.rotation_angle_deg * kPi / 180;
    for (int32_t n : g.nodes)
      for (int a = 0; a < 3; ++a)
        if (g.axes[a]) fixed[3 * n + a] = 1;
    if (g.has_rotation || g.displacement != std::array<double, 3>{}) m.has_nonzero_prescribed = true;
    m.prescribed.push_back(std::move(g));
  }
  // a dynamic step's matrix holds the mass (K + M / dt^2 + damping): a free body is fine there (a
  // block sliding on a floor); every other task needs a support (a scene without mass is refused
  // for task: dynamic elsewhere)
  if (s.task != TaskKind::Dynamic && std::none_of(fixed.begin(), fixed.end(), [](char c) { return c != 0; }))
    throw InputError(s.path + ": fixed: no node is fixed, so the body is free to move and the static "
                     "problem is singular (an unfixed body); add a `fixed:` entry (task: dynamic alone "
                     "may leave a body free: its mass holds the step's matrix)");
  // nodes that no tetrahedron uses (meshers leave them) carry no stiffness: held at rest, with a note
  std::vector<char> used(m.n_nodes, 0);
  for (int32_t t : m.tets) used[t] = 1;
  const int unused = int(std::count(used.begin(), used.end(), 0));
  if (unused > 0) {
    for (int32_t n = 0; n < m.n_nodes; ++n)
      if (!used[n]) fixed[3 * n] = fixed[3 * n + 1] = fixed[3 * n + 2] = 1;
    spdlog::warn("{}: {} mesh node(s) are used by no tetrahedron: ignored (held at rest, no mass)", s.path, unused);
  }
  if (s.task != TaskKind::Dynamic) check_rigid_modes(m, s, fixed, used);
  m.support_unchecked = s.task == TaskKind::Dynamic;
  m.free_index.assign(fixed.size(), -1);
  for (std::size_t d = 0; d < fixed.size(); ++d)
    if (!fixed[d]) {
      m.free_index[d] = int32_t(m.free_dofs.size());
      m.free_dofs.push_back(int32_t(d));
    }
  m.n_free = int32_t(m.free_dofs.size());
  if (m.n_free == 0) throw InputError(s.path + ": fixed: every node is fixed; nothing to solve");
}

// The load-stiffness blocks of each type (cable.hpp, cavity.hpp): none for the other type.
int n_segments(const ActuatorModel& a) {
  switch (a.type) {
    case ActuatorType::Cable: return cable::n_blocks(a);
    case ActuatorType::Cavity: return 0;
  }
  return 0;
}
int n_cavity_edges(const ActuatorModel& a) {
  switch (a.type) {
    case ActuatorType::Cable: return 0;
    case ActuatorType::Cavity: return cavity::n_blocks(a);
  }
  return 0;
}

// The load-stiffness blocks of the tangent (cable segments, cavity triangles): for each actuator
// its blocks' node lists, visited in order.
template <int N, class Nodes>
void for_each_block(const Model& m, bool enabled, int (*count)(const ActuatorModel&), const Nodes& nodes,
                    const std::function<void(const std::array<int32_t, N>&)>& visit) {
  if (!enabled) return;
  for (const ActuatorModel& a : m.constraints.actuators)
    for (int j = 0; j < count(a); ++j) visit(nodes(m, a, j));
}

// Upper-triangle CSC pattern over the free DOFs and the element scatter map; with the cable
// curvature also the node pairs of consecutive cable points, with the pressure stiffness those of
// each cavity triangle's vertices, and their slots.
void build_pattern(Model& m) {
  std::vector<uint64_t> pairs;
  pairs.reserve(16 * std::size_t(m.n_tets));
  for (int32_t e = 0; e < m.n_tets; ++e)
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        pairs.push_back(uint64_t(m.tets[4 * e + i]) << 32 | uint32_t(m.tets[4 * e + j]));
  auto add_pairs = [&](const auto& n) {
    for (int32_t p : n)
      for (int32_t q : n)
        if (p >= 0 && q >= 0) pairs.push_back(uint64_t(p) << 32 | uint32_t(q));
  };
  for_each_block<8>(m, m.cable_stiffness, n_segments, cable::block_nodes, add_pairs);
  for_each_block<8>(m, m.pressure_stiffness, n_cavity_edges, cavity::block_nodes, add_pairs);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<int64_t> adj_ptr(m.n_nodes + 1, 0);  // pairs are (q, p) sorted by q then p
  for (uint64_t pq : pairs) ++adj_ptr[(pq >> 32) + 1];
  for (int32_t n = 0; n < m.n_nodes; ++n) adj_ptr[n + 1] += adj_ptr[n];

  solvers::CscPattern& pat = m.pattern;
  pat.n = m.n_free;
  pat.colptr.assign(m.n_free + 1, 0);
  pat.rowind.clear();
  for (int32_t c = 0; c < m.n_free; ++c) {
    const int32_t dof = m.free_dofs[c], q = dof / 3;
    for (int64_t k = adj_ptr[q]; k < adj_ptr[q + 1]; ++k) {
      const int32_t p = int32_t(pairs[k] & 0xffffffffu);
      for (int a = 0; a < 3; ++a) {
        const int32_t r = m.free_index[3 * p + a];
        if (r >= 0 && r <= c) pat.rowind.push_back(r);
      }
    }
    pat.colptr[c + 1] = int32_t(pat.rowind.size());
  }
  TENDRIL_CHECK(pat.rowind.size() < size_t(INT32_MAX), "tangent pattern exceeds 2^31 entries");

  m.scatter.resize(std::size_t(kernels::kTetEntries) * m.n_tets);
  auto slot_of = [&](int32_t r, int32_t c) -> int32_t {
    if (r < 0 || c < 0) return -1;
    if (r > c) std::swap(r, c);
    const auto b = pat.rowind.begin() + pat.colptr[c], e = pat.rowind.begin() + pat.colptr[c + 1];
    const auto it = std::lower_bound(b, e, r);
    TENDRIL_CHECK(it != e && *it == r, "scatter entry missing from the pattern");
    return int32_t(it - pat.rowind.begin());
  };
  for (int32_t e = 0; e < m.n_tets; ++e)
    for (int k = 0; k < kernels::kTetEntries; ++k) {
      const kernels::EntryIndex ix = kernels::tangent_entry_index(k);
      m.scatter[std::size_t(kernels::kTetEntries) * e + k] =
          slot_of(m.free_index[3 * m.tets[4 * e + ix.i] + ix.a], m.free_index[3 * m.tets[4 * e + ix.j] + ix.b]);
    }
  m.diag_slot.resize(m.n_free);
  for (int32_t c = 0; c < m.n_free; ++c) m.diag_slot[c] = slot_of(c, c);

  // a block's (3N x 3N, node-major) value slots: each unordered pair of free DOFs once (the block is
  // symmetric, its mirror entry adds the other half); -1 for fixed DOFs and the lower triangle
  auto block_slots = [&](const auto& n, std::vector<int32_t>& slots) {
    const int d = 3 * int(n.size());
    for (int r = 0; r < d; ++r)
      for (int c = 0; c < d; ++c) {
        int32_t slot = -1;
        if (n[r / 3] >= 0 && n[c / 3] >= 0) {
          const int32_t fr = m.free_index[3 * n[r / 3] + r % 3], fc = m.free_index[3 * n[c / 3] + c % 3];
          if (fr >= 0 && fc >= 0 && fr <= fc) slot = slot_of(fr, fc);
        }
        slots.push_back(slot);
      }
  };
  const std::vector<ActuatorModel>& acts = m.constraints.actuators;
  if (m.cable_stiffness) {
    m.cable_segment_begin.assign(acts.size() + 1, 0);
    for (std::size_t i = 0; i < acts.size(); ++i) m.cable_segment_begin[i + 1] = m.cable_segment_begin[i] + n_segments(acts[i]);
    m.cable_slots.reserve(std::size_t(24 * 24) * m.cable_segment_begin.back());
    for_each_block<8>(m, true, n_segments, cable::block_nodes, [&](const auto& n) { block_slots(n, m.cable_slots); });
  }
  if (m.pressure_stiffness) {
    m.cavity_edge_begin.assign(acts.size() + 1, 0);
    for (std::size_t i = 0; i < acts.size(); ++i) m.cavity_edge_begin[i + 1] = m.cavity_edge_begin[i] + n_cavity_edges(acts[i]);
    m.cavity_slots.reserve(std::size_t(144) * m.cavity_edge_begin.back());
    m.cavity_times.reserve(m.cavity_slots.capacity());
    for_each_block<8>(m, true, n_cavity_edges, cavity::block_nodes, [&](const auto& n) {
      for (int k = 0; k < 4; ++k)
        for (int l = 0; l < 4; ++l)
          for (int r = 0; r < 3; ++r)
            for (int s2 = 0; s2 < 3; ++s2) {
              const int32_t fr = n[k] >= 0 ? m.free_index[3 * n[k] + r] : -1;
              const int32_t fc = n[4 + l] >= 0 ? m.free_index[3 * n[4 + l] + s2] : -1;
              m.cavity_slots.push_back(fr >= 0 && fc >= 0 ? slot_of(fr, fc) : -1);
              m.cavity_times.push_back(fr == fc ? 2 : 1);
            }
    });
  }

}

void build_loads(Model& m, const SceneDef& s) {
  m.node_mass.assign(m.n_nodes, 0.0);
  if (s.material.total_mass) {
    std::vector<char> used(m.n_nodes, 0);
    for (int32_t t : m.tets) used[t] = 1;
    const double n_used = double(std::count(used.begin(), used.end(), 1));
    for (int32_t n = 0; n < m.n_nodes; ++n) m.node_mass[n] = used[n] ? *s.material.total_mass / n_used : 0.0;
  } else if (s.material.mass_density) {
    for (int32_t e = 0; e < m.n_tets; ++e)
      for (int k = 0; k < 4; ++k) m.node_mass[m.tets[4 * e + k]] += 0.25 * *s.material.mass_density * m.volume[e];
  } else if (s.gravity != std::array<double, 3>{}) {
    spdlog::warn("{}: gravity is set but the material has neither massDensity nor totalMass: no weight", s.path);
  }
  m.total_mass = std::accumulate(m.node_mass.begin(), m.node_mass.end(), 0.0);
  m.f_ext.assign(3 * std::size_t(m.n_nodes), 0.0);
  for (int32_t n = 0; n < m.n_nodes; ++n)
    for (int a = 0; a < 3; ++a) m.f_ext[3 * n + a] = m.node_mass[n] * s.gravity[a];
  for (const LoadDef& l : s.loads) {
    const std::vector<int32_t> nodes = select_nodes(l.select, m.rest, m.tets, m.region);
    const double share = l.per_node ? 1.0 : 1.0 / double(nodes.size());
    for (int32_t n : nodes)
      for (int a = 0; a < 3; ++a) m.f_ext[3 * n + a] += share * l.force[a];
  }
}

// Finite but absurd parameters (a modulus of 1e300, gravity 1e308) overflow the solve's
// arithmetic (norms square the forces, the factorization multiplies stiffnesses) into NaN rows.
// Refused at load: the element force scale (lambda + 2 mu) V / L and the external forces must
// stay below 1e150, where their squares are still finite.
void check_arithmetic_range(const Model& m, const SceneDef& s) {
  constexpr double kLimit = 1e150;
  double k = 0;
  for (int32_t e = 0; e < m.n_tets; ++e)
    k = std::max(k, std::abs(kernels::pwave_modulus(m.lambda[e], m.mu[e]) +
                             (m.hyper_law.empty() || m.hyper_law[e] < 0 ? 0.0
                                                                        : m.hyper_laws[m.hyper_law[e]].pwave_modulus())) *
                        m.volume[e] / std::max(m.length_scale, 1e-300));
  if (!(k < kLimit))
    throw InputError(s.path + ": material.youngModulus (or a materials entry): the stiffness is too large for double "
                     "arithmetic (element force scale " + std::to_string(k) + " > 1e150): check the value and the units");
  double f = 0;
  for (double v : m.f_ext) f = std::max(f, std::abs(v));
  if (!(f < kLimit))
    throw InputError(s.path + ": gravity or loads: the external forces are too large for double arithmetic (" +
                     std::to_string(f) + " > 1e150 per node): check the values and the units");
}

ModelOptions compile_options(const SceneDef& s) {
  ModelOptions o;
  o.formulation = s.formulation;
  o.method = s.method;
  o.solver = s.solver;
  o.dynamic = s.dynamic;
  o.units = s.units;
  o.epsilon = s.epsilon;
  o.epsilon_trace_scaling = s.epsilon_trace_scaling;
  o.lambda_tolerance = s.lambda_tolerance;
  o.effector_tolerance = s.effector_tolerance;
  o.goal_tolerance = s.goal_tolerance;
  o.goal_tolerance_relative = s.goal_tolerance_relative;
  o.steps = s.steps;
  o.steps_per_goal = s.steps_per_goal;
  o.free_motion_keeps_actuation = s.free_motion_keeps_actuation;
  o.transform = s.transform;
  o.source = s.path;
  o.mesh_source = s.mesh_path;
  o.units_name = s.units_name;
  return o;
}

}  // namespace

kernels::ElementArrays Model::elements() const {
  kernels::ElementArrays a;
  a.n_tets = n_tets;
  a.tets = tets.data();
  a.rest = rest.data();
  a.inv_dm = inv_dm.data();
  a.volume = volume.data();
  a.lambda = lambda.data();
  a.mu = mu.data();
  a.rest_frame_t = rest_frame_t.data();
  a.law = hyper_law.empty() ? nullptr : hyper_law.data();
  a.laws = hyper_laws.data();
  return a;
}

std::vector<std::array<double, 3>> place(const TransformDef& t, const std::vector<std::array<double, 3>>& points) {
  std::vector<std::array<double, 3>> out = points;
  if (!out.empty()) place_points(t, out.front().data(), out.size());
  return out;
}

std::vector<std::array<double, 3>> Model::place(const std::vector<std::array<double, 3>>& points) const {
  return tendril::place(options.transform, points);
}

bool Model::uses_cholesky() const {
  return options.solver.linear == LinearSolverKind::Cholmod ||
         options.solver.preconditioner == PcgPreconditionerKind::StaleCholesky;
}

// The bodies of a scene with several, each read and placed by its own transform, in one mesh:
// node and element indices of body b follow those of the bodies before it; region tags and
// physical surface groups are kept (a tag names the same group in every body).
static TetMesh merge_bodies(const SceneDef& scene) {
  TetMesh all;
  all.source = scene.path;
  for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
    const BodyDef& d = scene.bodies[b];
    TetMesh mesh = read_tet_mesh(d.mesh_path);
    place_points(d.transform, mesh.nodes.data(), mesh.n_nodes());
    const int32_t offset = int32_t(all.n_nodes());
    all.nodes.insert(all.nodes.end(), mesh.nodes.begin(), mesh.nodes.end());
    for (int32_t v : mesh.tets) all.tets.push_back(v + offset);
    if (mesh.region.empty()) mesh.region.assign(mesh.n_tets(), 0);
    all.region.insert(all.region.end(), mesh.region.begin(), mesh.region.end());
    all.body.insert(all.body.end(), mesh.n_tets(), int32_t(b));
    for (int32_t v : mesh.triangles) all.triangles.push_back(v + offset);
    all.triangle_region.insert(all.triangle_region.end(), mesh.triangle_region.begin(), mesh.triangle_region.end());
    for (const SurfaceGroup& g : mesh.surface_groups) {
      bool known = false;
      for (const SurfaceGroup& h : all.surface_groups) {
        if (h.tag != g.tag) continue;
        known = true;
        if (h.name != g.name)
          throw InputError(d.where + ": its mesh names physical surface " + std::to_string(g.tag) + " '" + g.name +
                           "', another body's names it '" + h.name + "': a tag must name one group in every body");
      }
      if (!known) all.surface_groups.push_back(g);
    }
  }
  return all;
}

std::shared_ptr<const Model> build_model(const SceneDef& scene) {
  if (!scene.bodies.empty()) return build_model(scene, merge_bodies(scene));
  if (!scene.generator.kind.empty()) return build_model(scene, generate_mesh(scene.generator).mesh);
  if (scene.surface_mesh.present()) {
    // meshed from the surfaces (or read back from the cache); the Model names the cached file
    SceneDef placed = scene;
    placed.mesh_path = cached_surface_mesh(scene.surface_mesh);
    return build_model(placed, read_tet_mesh(placed.mesh_path));
  }
  return build_model(scene, read_tet_mesh(scene.mesh_path));
}

// solver.exactJacobian takes effect where the large frame's Jacobian differs from the factored
// tangent: method large, the consistent tangent, a direct solver, and some element with a linear
// part (a hyperelastic-only body's consistent tangent is already its exact Jacobian).
static bool exact_jacobian_applies(const Model& m, const SceneDef& scene) {
  if (!scene.solver.exact_jacobian || scene.solver.linear != LinearSolverKind::Cholmod || !m.tangent.consistent ||
      scene.method != kernels::RotationMethod::Large)
    return false;
  for (int32_t e = 0; e < m.n_tets; ++e)
    if (m.lambda[e] != 0 || m.mu[e] != 0) return true;
  return false;
}

std::shared_ptr<const Model> build_model(const SceneDef& scene, TetMesh mesh) {
  auto m = std::make_shared<Model>();
  m->options = compile_options(scene);
  place_points(scene.transform, mesh.nodes.data(), mesh.n_nodes());
  m->n_reoriented = int32_t(orient_tets(mesh).reoriented);
  if (m->n_reoriented > 0)
    spdlog::warn("{}: {} inverted tetrahedra were reoriented", mesh.source, m->n_reoriented);
  m->n_nodes = int32_t(mesh.n_nodes());
  m->n_tets = int32_t(mesh.n_tets());
  m->rest = std::move(mesh.nodes);
  m->tets = std::move(mesh.tets);
  m->region = mesh.region.empty() ? std::vector<int32_t>(m->n_tets, 0) : std::move(mesh.region);
  MeshSurfaceGroups surfaces{std::move(mesh.triangles), std::move(mesh.triangle_region),
                             std::move(mesh.surface_groups), mesh.source};
  const std::vector<int32_t> file_body = std::move(mesh.body);
  Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> p(m->rest.data(), 3, m->n_nodes);
  m->length_scale = (p.rowwise().maxCoeff() - p.rowwise().minCoeff()).norm();

  sort_elements_spatially(*m);
  if (!file_body.empty()) {
    for (const BodyDef& b : scene.bodies) m->body_names.push_back(b.name);
    m->node_body.assign(m->n_nodes, -1);
    for (int32_t e = 0; e < m->n_tets; ++e)
      for (int k = 0; k < 4; ++k) m->node_body[m->tets[4 * e + k]] = file_body[m->element_file_id[e]];
  }
  compute_element_data(*m);
  assign_materials(*m, scene);
  m->coloring = kernels::color_elements(m->n_nodes, m->tets.data(), m->n_tets);
  build_dofs(*m, scene);
  build_loads(*m, scene);
  check_arithmetic_range(*m, scene);
  const bool matrix_free = scene.solver.linear == LinearSolverKind::Pcg &&
                           scene.solver.preconditioner == PcgPreconditionerKind::Jacobi;
  // the constraints first: the cable curvature adds pattern entries between their points' nodes
  m->constraints = build_constraints(*m, scene, surfaces);
  // The default tangent (docs/nonlinear.md, "Which tangent by default"):
  // - a hyperelastic element's tangent is always its exact Hessian, so a scene with one takes the
  //   consistent load terms as well (cable curvature, pressure stiffness);
  // - the corotational polar element is hyperelastic too, and in the converged solves its exact
  //   Hessian needs fewer iterations and no more time on every bundled polar scene (beam, CBHA
  //   forward, inverse and control, bellows and its design sweep);
  // - SOFA's large frame has no energy: its "consistent" tangent is a quasi-Newton matrix that
  //   costs 1.5-2.6x the elastic one's time on the bundled large scenes, so large stays elastic;
  // - steps mode and task: dynamic keep SOFA's R K0 R^T, which their answers depend on (parity).
  const bool polar_converged = scene.formulation == Formulation::Corotational &&
                               scene.method == kernels::RotationMethod::Polar && scene.mode == StaticMode::Converged &&
                               scene.task != TaskKind::Dynamic;
  const bool consistent = scene.solver.consistent_tangent.value_or(m->has_hyperelastic() || polar_converged);
  m->tangent.consistent = consistent && scene.formulation == Formulation::Corotational;
  m->tangent.method = scene.method;
  // a direct solve tries the exact tangent first (factorize_tangent falls back on the projected
  // one where it is indefinite); PCG needs a definite operator: always projected
  m->tangent.project = scene.solver.linear != LinearSolverKind::Cholmod;
  m->cable_stiffness = !matrix_free && scene.solver.cable_stiffness.value_or(consistent);
  m->pressure_stiffness = !matrix_free && consistent &&
                          std::any_of(m->constraints.actuators.begin(), m->constraints.actuators.end(),
                                      [](const ActuatorModel& a) { return a.type == ActuatorType::Cavity; });
  m->exact_jacobian = exact_jacobian_applies(*m, scene) && !m->constraints.contact.any();
  if (scene.solver.exact_jacobian && !m->exact_jacobian)
    spdlog::warn("{}: solver.exactJacobian has no effect here: it needs method: large, solver.tangent: consistent, "
                 "the direct solver and some element with a linear (corotational) part", scene.path);
  if (!matrix_free) build_pattern(*m);
  if (scene.task == TaskKind::Inverse) {
    int used = 0, free_actuators = 0;
    for (const auto& e : scene.effectors) used += e.use[0] + e.use[1] + e.use[2];
    for (const auto& a : scene.actuators) free_actuators += a.value_type == ValueType::Free;
    if (used > free_actuators)
      spdlog::warn("{}: {} effector coordinates but {} free actuators: goals are met in the least-squares sense",
                   scene.path, used, free_actuators);
  }
  if (m->uses_cholesky()) {
    // CHOLMOD's OpenMP team and a multi-threaded BLAS would fight TBB's workers for the cores
    static std::once_flag once;
    std::call_once(once, [] {
      solvers::set_cholmod_openmp(false);
      solvers::set_blas_threads(1);
    });
  }
  if (m->uses_cholesky()) ++g_symbolic_analyses;
  if (m->uses_cholesky()) m->symbolic = solvers::analyze_cholesky(m->pattern, scene.solver.cholesky);
  return m;
}

std::shared_ptr<const Model> with_material(const Model& base, const SceneDef& scene, const MaterialDef& material) {
  auto m = std::make_shared<Model>(base);
  SceneDef s = scene;
  s.material = material;
  assign_materials(*m, s);
  build_loads(*m, s);
  m->exact_jacobian = exact_jacobian_applies(*m, s) && !m->constraints.contact.any();
  return m;
}

long symbolic_analysis_count() { return g_symbolic_analyses.load(); }

State Model::make_state() const {
  State s;
  s.model = this;
  s.u.assign(rest.size(), 0.0);
  s.rot.assign(9 * std::size_t(n_tets), 0.0);
  for (int32_t e = 0; e < n_tets; ++e) s.rot[9 * e] = s.rot[9 * e + 4] = s.rot[9 * e + 8] = 1.0;
  s.force.assign(3 * std::size_t(n_nodes), 0.0);
  s.values.assign(pattern.nnz(), 0.0);
  if (symbolic) s.factor = std::make_unique<solvers::CholeskyFactor>(symbolic);
  s.residual.assign(n_free, 0.0);
  s.dx.assign(n_free, 0.0);
  s.u_base.assign(3 * std::size_t(n_nodes), 0.0);
  s.full_a.assign(3 * std::size_t(n_nodes), 0.0);
  s.full_b.assign(3 * std::size_t(n_nodes), 0.0);
  s.diag.assign(n_free, 0.0);
  s.pcg.r.assign(n_free, 0.0);
  s.pcg.z.assign(n_free, 0.0);
  s.pcg.p.assign(n_free, 0.0);
  s.pcg.q.assign(n_free, 0.0);
  s.jacobi = std::make_unique<solvers::JacobiPreconditioner>();
  const std::size_t k = constraints.n_rows(), na = constraints.n_actuators(), nf = n_free;
  s.lambda.assign(na, 0.0);
  s.lambda_prev.assign(na, 0.0);
  s.lambda_trust.assign(na, INFINITY);
  s.lambda_base.assign(na, 0.0);
  s.active_limit.assign(na, 0);
  s.delta_prev.assign(na, 0.0);
  s.imposed.assign(na, 0.0);
  s.imposed_override.assign(na, NAN);
  s.delta.assign(k, 0.0);
  s.measure.assign(k, 0.0);
  s.delta_free.assign(k, 0.0);
  s.measure_free.assign(k, 0.0);
  s.ht.assign(nf * k, 0.0);
  s.ht_free.assign(nf * k, 0.0);
  s.y.assign(nf * k, 0.0);
  s.w.assign(k * k, 0.0);
  s.correction.assign(nf, 0.0);
  if (exact_jacobian) {
    s.exact.z.assign(nf * std::size_t(na), 0.0);
  }
  s.goals.assign(constraints.effectors.size(), {0, 0, 0});
  s.sensor_targets.assign(constraints.sensors.size(), NAN);
  s.sensor_override.assign(constraints.sensors.size(), NAN);
  if (!constraints.empty()) s.qp_solver = std::make_unique<solvers::QpSolver>();
  contact::size_state(*this, s);
  return s;
}

void State::reset() {
  std::fill(u.begin(), u.end(), 0.0);
  std::fill(rot.begin(), rot.end(), 0.0);
  for (std::size_t e = 0; 9 * e < rot.size(); ++e) rot[9 * e] = rot[9 * e + 4] = rot[9 * e + 8] = 1.0;
  std::fill(force.begin(), force.end(), 0.0);
  std::fill(values.begin(), values.end(), 0.0);
  load_scale = 1;
  residual_reference = 0;
  factor_valid = false;
  exact.lu_valid = false;  // (its pattern and slots depend on the Model only: kept)
  rot_factored.clear();
  refactor_due = true;
  factor_fresh = false;
  factor_contraction = INFINITY;
  last_pcg_iterations = 0;
  inertia.mass_coef = inertia.inertia_coef = 0;
  inertia.stiffness_scale = 1;
  for (std::vector<double>* v : {&residual, &dx, &u_base, &full_a, &full_b, &diag, &lambda, &lambda_prev, &lambda_base,
                                 &delta_prev, &imposed, &delta, &measure, &delta_free, &measure_free, &ht, &ht_free, &y,
                                 &w, &correction})
    std::fill(v->begin(), v->end(), 0.0);
  std::fill(imposed_override.begin(), imposed_override.end(), NAN);
  std::fill(lambda_trust.begin(), lambda_trust.end(), INFINITY);
  std::fill(sensor_targets.begin(), sensor_targets.end(), NAN);
  std::fill(sensor_override.begin(), sensor_override.end(), NAN);
  goal_override.clear();
  std::fill(goals.begin(), goals.end(), std::array<double, 3>{0, 0, 0});
  contact::size_state(*model, *this);
  std::fill(active_limit.begin(), active_limit.end(), int8_t(0));
  qp_warm = false;
}

double State::position(int node, int axis) const { return model->rest[3 * node + axis] + u[3 * node + axis]; }

std::vector<double> State::positions() const {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) x[i] = model->rest[i] + u[i];
  return x;
}

void State::check_compatible(const Model& m) const {
  TENDRIL_CHECK(model == &m && u.size() == m.rest.size() && values.size() == m.pattern.nnz(),
                "State was not made by this Model");
}

}  // namespace tendril
