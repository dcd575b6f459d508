#pragma once
// Dispatch from a scene's `mesh: {generator: NAME, ...}` to the parametric generators.
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh_io/mesh.hpp"
#include "engine/mesh_gen/generator_def.hpp"

namespace tendril {

/// A generated mesh with the node groups a generator knows about.
struct GeneratedMesh {
  TetMesh mesh;                     ///< tetrahedra (and named surface groups, e.g. "cavity")
  std::vector<int32_t> base_nodes;  ///< the end to be fixed
  std::vector<int32_t> tip_nodes;   ///< the moving end (design metrics average over it)
  double length = 0;                ///< rest length along the generator's axis (z)
};

/// The generator's parameters with `overrides` (name, value) applied on top. Returns "" or
/// "<parameter>: what is wrong".
std::string check_generator(const MeshGeneratorDef& g, const std::vector<std::pair<std::string, double>>& overrides = {});

/// Runs the generator (InputError naming g.where and the parameter at fault when invalid).
GeneratedMesh generate_mesh(const MeshGeneratorDef& g, const std::vector<std::pair<std::string, double>>& overrides = {});

}  // namespace tendril
