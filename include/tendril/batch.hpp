#pragma once
// Batches: many robot instances over one Model, in parallel (TBB), warm-started along chains
// fixed by the caller, so results do not depend on the thread count. Sweeps: `tendril sweep`.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendril/tasks.hpp"

namespace tendril::api {

struct BatchSpec {
  Task task = Task::Forward;     ///< Forward (imposed values) or Inverse (goals)
  std::vector<int> actuators;    ///< the actuators whose values are imposed (columns of values)
  Eigen::MatrixXd values;        ///< n_samples x actuators.size()
  /// Inverse: goals per sample, n_samples x (3 n_effectors) (x, y, z of each effector in turn)
  Eigen::MatrixXd goals;
  /// Chains of sample indices, each run in order and warm-started; empty: consecutive chains of
  /// chain_length samples.
  std::vector<std::vector<int>> chains;
  int chain_length = 32;
  bool stop_chain_on_failure = false;  ///< record the rest of a failed chain as not run (NaN)
  int threads = 0;                     ///< 0: every core
};

/// One row per sample (NaN where a sample was not solved).
struct BatchResults {
  Eigen::Matrix<bool, Eigen::Dynamic, 1> converged, reached;
  Eigen::VectorXi iterations;
  Eigen::VectorXd residual, energy;
  Eigen::MatrixXd effector;  ///< n_samples x (3 n_effectors)
  Eigen::MatrixXd lambda, delta, measure;  ///< n_samples x n_actuators
  Eigen::MatrixXd sensor;    ///< n_samples x n_sensors
  int n_converged() const { return int(converged.count()); }
};

BatchResults run_batch(const Model& model, const BatchSpec& spec);

/// `tendril sweep SCENE --out DIR`: the scene's sweep, resumable, its outputs in out_dir.
struct SweepSummary {
  int samples = 0, computed = 0, resumed = 0, converged = 0;  ///< resumed: rows kept from an interrupted run
  double seconds = 0;
};
SweepSummary run_sweep(const std::string& scene_path, const std::string& out_dir, int threads = 0);

}  // namespace tendril::api
