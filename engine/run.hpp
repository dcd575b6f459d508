#pragma once
// The whole job of `tendril run`: load a scene, build its Model, run its task, write the results.
#include <string>
#include <vector>

namespace tendril {

struct RunOutcome {
  bool converged = false;
  bool completed = false;  ///< false only when Newton failed in converged mode
  std::string status;
  int iterations = 0;
  double residual = 0;
  struct Actuation {
    std::string name;
    double lambda, delta;
  };
  std::vector<Actuation> actuation;  ///< forward/inverse tasks: the final actuation
};

/// Runs the scene's task and writes DIR/result.json, DIR/displacements.csv, DIR/deformed.vtu.
/// Throws InputError on bad input and SolveError on a singular tangent; a Newton run that does
/// not converge still writes its results and returns converged = false.
RunOutcome run_scene(const std::string& scene_path, const std::string& out_dir);

}  // namespace tendril
