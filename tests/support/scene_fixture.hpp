#pragma once
// A scene from YAML text, as the tests build them: written to a temporary folder, loaded, its
// Model built and a State made.
#include <memory>
#include <string>

#include "engine/model.hpp"
#include "engine/run.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/tasks/constrained_task.hpp"
#include "support/test_support.hpp"

namespace tendril::test {

struct SceneFixture {
  SceneDef scene;
  std::shared_ptr<const Model> m;
  State st;
};

/// `tag` names the temporary folder; the scene file inside it is s.yaml.
inline SceneFixture load_fixture(const std::string& tag, const std::string& text) {
  SceneFixture f;
  f.scene = load_scene(write_text(temp_dir(tag) / "s.yaml", text));
  f.m = build_model(f.scene);
  f.st = f.m->make_state();
  return f;
}

/// A fixture solved: its Model, the State after the solve, and what `solve(fixture)` returned.
template <class Result>
struct Solved {
  std::shared_ptr<const Model> m;
  State st;
  Result r;
};

template <class Result, class Solve>
Solved<Result> solve_fixture(const std::string& tag, const std::string& text, Solve&& solve) {
  SceneFixture f = load_fixture(tag, text);
  Result r = solve(f);
  return Solved<Result>{f.m, std::move(f.st), std::move(r)};
}

/// A scene's constrained solve (its own task), as the contact tests run them.
inline Solved<ConstrainedResult> solve_constrained_text(const std::string& tag, const std::string& text) {
  return solve_fixture<ConstrainedResult>(tag, text,
                                          [](SceneFixture& f) { return solve_constrained(*f.m, f.st, f.scene.task_spec()); });
}

}  // namespace tendril::test
