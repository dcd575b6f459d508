#pragma once
// `mesh: {generator: NAME, <parameter>: value, ...}` in a scene file (docs/scene-format.md).
#include <yaml-cpp/yaml.h>

#include <string>

#include "engine/scene/scene_def.hpp"

namespace tendril {

/// Parses and validates a generator mapping; InputError naming "file:line: mesh.<parameter>".
MeshGeneratorDef parse_mesh_generator(const YAML::Node& node, const std::string& file, const std::string& field);

}  // namespace tendril
