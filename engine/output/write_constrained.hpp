#pragma once
// Output of a forward or inverse task: the constraint part of result.json and the per-goal
// (or per-step) trajectory CSV.
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace tendril {

struct Model;
struct State;
struct ConstrainedResult;

/// actuators [{name, lambda, delta, length|volume}], effectors [{name, position, goal, error}],
/// sensors [{name, length}], the W blocks and the kinematic Jacobian, into j.
void add_constrained_json(nlohmann::json& j, const Model& m, const State& st, const ConstrainedResult& r);

/// trajectory.csv: one row per goal (converged mode) or step (steps mode).
void write_trajectory_csv(const std::string& path, const Model& m, const ConstrainedResult& r);

}  // namespace tendril
