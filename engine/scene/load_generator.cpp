#include "engine/scene/load_generator.hpp"

#include "engine/error.hpp"
#include "engine/mesh_gen/generate.hpp"

namespace tendril {

namespace {

std::string where(const std::string& file, const YAML::Node& n, const std::string& field) {
  const int line = n.Mark().line;
  std::string w = file;
  if (line >= 0) (w += ':') += std::to_string(line + 1);
  return w + ": " + field;
}

}  // namespace

MeshGeneratorDef parse_mesh_generator(const YAML::Node& node, const std::string& file, const std::string& field) {
  MeshGeneratorDef g;
  g.where = where(file, node, field);
  if (!node.IsMap()) throw InputError(g.where + ": expected a mesh file or a mapping {generator: NAME, ...}");
  if (!node["generator"] || !node["generator"].IsScalar())
    throw InputError(g.where + ": generator (the mesh generator's name: bellows) is required");
  g.kind = node["generator"].Scalar();
  if (g.kind != "bellows")
    throw InputError(where(file, node["generator"], field + ".generator") + ": '" + g.kind + "' is not one of: bellows");
  for (const auto& kv : node) {
    if (!kv.first.IsScalar() && !kv.first.IsNull())
      throw InputError(where(file, kv.first, field) + ": a key must be a name, not a list or a mapping");
    const std::string key = kv.first.as<std::string>();
    if (key == "generator") continue;
    const std::string w = where(file, kv.first, field + "." + key);
    double v = 0;
    try {
      if (!kv.second.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(w + ": expected a number");
    }
    if (!std::isfinite(v)) throw InputError(w + ": must be a finite number");
    g.params.emplace_back(key, v);
    g.param_where.push_back(w);
  }
  if (const std::string e = check_generator(g); !e.empty()) {
    // name the line of the parameter at fault when it was given
    const std::string name = e.substr(0, e.find(':'));
    for (std::size_t i = 0; i < g.params.size(); ++i)
      if (g.params[i].first == name) throw InputError(g.param_where[i] + e.substr(name.size()));
    throw InputError(g.where + "." + e);
  }
  return g;
}

}  // namespace tendril
