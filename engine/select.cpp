#include "engine/select.hpp"

#include <algorithm>
#include <string>

#include "engine/error.hpp"

namespace tendril {

namespace {

bool contains(const Selector& sel, const double* p) {
  switch (sel.kind) {
    case Selector::Kind::Box:
      return p[0] >= sel.box[0] && p[1] >= sel.box[1] && p[2] >= sel.box[2] && p[0] <= sel.box[3] &&
             p[1] <= sel.box[4] && p[2] <= sel.box[5];
    case Selector::Kind::Sphere: {
      const double dx = p[0] - sel.center[0], dy = p[1] - sel.center[1], dz = p[2] - sel.center[2];
      return dx * dx + dy * dy + dz * dz <= sel.radius * sel.radius;
    }
    case Selector::Kind::All:
      return true;
    default:
      return false;
  }
}

}  // namespace

std::vector<int32_t> select_nodes(const Selector& sel, const std::vector<double>& rest,
                                  const std::vector<int32_t>& tets, const std::vector<int32_t>& region) {
  const int32_t n_nodes = int32_t(rest.size() / 3);
  std::vector<int32_t> out;
  switch (sel.kind) {
    case Selector::Kind::Nodes:
      for (int id : sel.nodes) {
        if (id < 0 || id >= n_nodes)
          throw InputError(sel.where + ": node " + std::to_string(id) + " does not exist (the mesh has " +
                           std::to_string(n_nodes) + " nodes, 0-based)");
        out.push_back(id);
      }
      break;
    case Selector::Kind::Region:
      for (std::size_t e = 0; e < region.size(); ++e)
        if (region[e] == sel.region) out.insert(out.end(), tets.begin() + 4 * e, tets.begin() + 4 * e + 4);
      break;
    default:
      for (int32_t n = 0; n < n_nodes; ++n)
        if (contains(sel, rest.data() + 3 * n)) out.push_back(n);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (out.empty()) throw InputError(sel.where + ": selects no node");
  return out;
}

std::vector<int32_t> select_elements(const Selector& sel, const std::vector<double>& rest,
                                     const std::vector<int32_t>& tets, const std::vector<int32_t>& region) {
  std::vector<int32_t> out;
  const std::size_t n_tets = tets.size() / 4;
  for (std::size_t e = 0; e < n_tets; ++e) {
    if (sel.kind == Selector::Kind::Region) {
      if (region[e] == sel.region) out.push_back(int32_t(e));
      continue;
    }
    double c[3] = {0, 0, 0};
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) c[a] += 0.25 * rest[3 * tets[4 * e + k] + a];
    if (contains(sel, c)) out.push_back(int32_t(e));
  }
  if (out.empty()) throw InputError(sel.where + ": selects no element");
  return out;
}

}  // namespace tendril
