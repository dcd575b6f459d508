#pragma once
// What a public Scene holds: the validated scene and, for a mesh given as arrays, the mesh.
#include <memory>

#include "engine/mesh_io/mesh.hpp"
#include "engine/scene/scene_def.hpp"
#include "tendril/scene.hpp"

namespace tendril::api {

struct Scene::Impl {
  SceneDef def;
  std::shared_ptr<const TetMesh> mesh;  ///< null: the scene's mesh file or generator
};

namespace detail {
TaskKind engine_task(Task t);
Task api_task(TaskKind t);
}  // namespace detail

}  // namespace tendril::api
