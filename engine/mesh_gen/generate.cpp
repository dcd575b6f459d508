#include "engine/mesh_gen/generate.hpp"

#include "engine/error.hpp"
#include "engine/mesh_gen/bellows_mesh.hpp"

namespace tendril {

namespace {

std::string bellows_from(const MeshGeneratorDef& g, const std::vector<std::pair<std::string, double>>& overrides,
                         BellowsParams& p) {
  for (const auto& [k, v] : g.params)
    if (std::string e = set_bellows_parameter(p, k, v); !e.empty()) return e;
  for (const auto& [k, v] : overrides)
    if (std::string e = set_bellows_parameter(p, k, v); !e.empty()) return e;
  return check_bellows(p);
}

}  // namespace

std::string check_generator(const MeshGeneratorDef& g, const std::vector<std::pair<std::string, double>>& overrides) {
  if (g.kind != "bellows") return "generator: unknown generator '" + g.kind + "' (one of: bellows)";
  BellowsParams p;
  return bellows_from(g, overrides, p);
}

GeneratedMesh generate_mesh(const MeshGeneratorDef& g, const std::vector<std::pair<std::string, double>>& overrides) {
  if (g.kind != "bellows") throw InputError(g.where + ": unknown generator '" + g.kind + "' (one of: bellows)");
  BellowsParams p;
  if (const std::string e = bellows_from(g, overrides, p); !e.empty()) throw InputError(g.where + "." + e);
  BellowsMesh b = bellows_mesh(p, g.where);
  GeneratedMesh out;
  out.mesh = std::move(b.mesh);
  out.base_nodes = std::move(b.base_nodes);
  out.tip_nodes = std::move(b.tip_nodes);
  out.length = b.length;
  return out;
}

}  // namespace tendril
