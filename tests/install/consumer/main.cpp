// Builds a cantilever from an in-memory box mesh, solves it, and checks it sagged.
#include <cstdio>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/tasks/static_task.hpp"

int main() {
  tendril::SceneDef s;
  s.material.young = 1000;
  s.material.poisson = 0.3;
  s.material.mass_density = 1;
  s.gravity = {0, 0, -1};
  tendril::FixedDef clamp;
  clamp.select.kind = tendril::Selector::Kind::Box;
  clamp.select.box = {-1, -1, -1, 1e-9, 2, 2};
  s.fixed.push_back(clamp);
  auto model = tendril::build_model(s, tendril::box_mesh({4, 1, 1}, {8, 2, 2}));
  tendril::State state = model->make_state();
  const tendril::StaticResult r = tendril::solve_static(*model, state, s.mode);
  std::printf("converged %d, tip uz %g\n", int(r.converged), state.displacement(model->n_nodes - 1, 2));
  return r.converged && state.displacement(model->n_nodes - 1, 2) < 0 ? 0 : 1;
}
