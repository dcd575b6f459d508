#pragma once
// Output of a forward or inverse task: the constraint part of result.json and the per-goal
// (or per-step) trajectory CSV.
#include <cstdio>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace tendril {

struct Model;
struct State;
struct ConstrainedResult;
struct ConstraintSample;

/// actuators [{name, lambda, delta, length|volume}], effectors [{name, position, goal, error}],
/// sensors [{name, length}], the W blocks and the kinematic Jacobian, into j.
void add_constrained_json(nlohmann::json& j, const Model& m, const State& st, const ConstrainedResult& r);

/// trajectory.csv: one row per goal (converged mode) or step (steps mode, task dynamic).
void write_trajectory_csv(const std::string& path, const Model& m, const ConstrainedResult& r);

/// trajectory.csv as the run goes: the header and the first finished goal's or step's row once it
/// is there, then each next row appended and flushed (solve_constrained's or solve_dynamic's SampleObserver), so an interrupted
/// run keeps every finished row; the run then replaces the file atomically with
/// write_trajectory_csv (the same rows).
class TrajectoryAppender {
 public:
  TrajectoryAppender(const std::string& path, const Model& m, bool dynamic);
  ~TrajectoryAppender();
  TrajectoryAppender(const TrajectoryAppender&) = delete;
  TrajectoryAppender& operator=(const TrajectoryAppender&) = delete;
  void append(const ConstraintSample& s);

 private:
  const Model& m_;
  bool dynamic_;
  std::string path_;
  std::FILE* file_ = nullptr;
  bool failed_ = false;  ///< could not write: the rows are left to the final write
};

}  // namespace tendril
