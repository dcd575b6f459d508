#pragma once
// What the public API tracks about one State beside the engine's data: whether a call is using it
// (a State serves one thread at a time; a second call meanwhile is a Usage error, not a data race:
// Python releases the GIL in solves), whether its last compliance belongs to its current
// configuration (kinematic_jacobian), and where the public stages stand (tendril/stages.hpp).
#include <atomic>

#include "engine/api/guard.hpp"
#include "engine/options.hpp"
#include "tendril/model.hpp"

namespace tendril::api {

struct State::Tracking {
  enum class Stage { NotBegun, Ready, Evaluated, Factorized, FreeMotion, Rows, Compliance, Qp };
  TaskSpec task;
  Stage stage = Stage::NotBegun;
  bool compliance_valid = false;  ///< a constrained solve (or the compliance stage) ran since the last reset
  std::atomic<bool> busy{false};
};

namespace detail {

/// Marks a State in use for the scope of one API call; a second call meanwhile is refused.
class InUse {
 public:
  explicit InUse(State& s) : t_(s.tracking()) {
    if (t_.busy.exchange(true))
      usage("this State is in use by another call (a State serves one thread at a time: give each thread its own)");
  }
  ~InUse() { t_.busy.store(false); }
  InUse(const InUse&) = delete;
  InUse& operator=(const InUse&) = delete;

 private:
  State::Tracking& t_;
};

/// The checks of the per-call inputs (Error naming the input) and their setting, apart: a call
/// checks all its inputs before it changes any (engine/api/model.cpp).
void check_index(int i, int n, const char* what);
void check_actuation(const Model& model, int actuator, double value);
void check_goal(const Model& model, int effector, const Point& goal);
void check_sensor_length(const Model& model, int sensor, double length);
void put_actuation(State& s, int actuator, double value);
void put_goal(State& s, int effector, const Point& goal);
void put_sensor_length(State& s, int sensor, double length);

}  // namespace detail

}  // namespace tendril::api
