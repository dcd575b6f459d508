#pragma once
// The `mesh: {generator: NAME, ...}` entry of a scene as parsed (engine/scene/ fills it; the
// generators in this folder read it). Its own header so that the generators do not depend on
// the scene definition.
#include <string>
#include <utility>
#include <vector>

namespace tendril {

/// `mesh: {generator: NAME, ...}`: a parametric mesh generator (engine/mesh_gen/) instead of a
/// mesh file; its parameters as given (validated by the generator).
struct MeshGeneratorDef {
  std::string kind;                               ///< "" (a mesh file) or "bellows"
  std::vector<std::pair<std::string, double>> params;  ///< camelCase name, value
  std::vector<std::string> param_where;           ///< "scene.yaml:3: mesh.folds" per parameter
  std::string where;                              ///< "scene.yaml:3: mesh"
};

}  // namespace tendril
