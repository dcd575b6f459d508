#pragma once
// `tendril sweep`: a workspace sweep (forward equilibria over actuator values), a reachability
// sweep (inverse solves over effector targets) or a design sweep (a grid of material and
// generator parameters, a warm-started load sweep per design; material variants share the
// symbolic factorization), written to DIR/results.csv (one row per sample, sorted by `sample`)
// and DIR/sweep.json (design: also DIR/designs.csv and SVG curves). Finished chains
// are appended as they complete, so a run killed at any moment and restarted with the same
// command recomputes nothing finished and loses nothing.
#include <functional>
#include <string>
#include <vector>

#include "engine/scene/scene_def.hpp"

namespace tendril {

/// Sample inputs (n_samples x n_inputs) of a workspace or reachability sweep: a grid (cartesian
/// product, serpentine order), random (uniform, seeded), a Latin hypercube (seeded) or Sobol'
/// points (optionally digitally shifted, seeded).
std::vector<std::vector<double>> sweep_samples(const SweepDef& sweep);

/// Chains of consecutive neighbouring samples (chain_length each), fixed by the definition:
/// grid samples in serpentine order, random, lhs and sobol ones along a Morton curve of the inputs.
std::vector<std::vector<int>> sweep_chains(const SweepDef& sweep, const std::vector<std::vector<double>>& samples);

struct SweepOutcome {
  int samples = 0, computed = 0, resumed = 0, converged = 0;
  double seconds = 0;
};

/// How a sweep is split across processes (MPI ranks): rank r runs the chains c with
/// c % size == r and appends to DIR/results.rank<r>.part; after `barrier` rank 0 merges every
/// row into DIR/results.csv, the same file a one-process run writes. The split is fixed by the
/// chain index, so it never changes the results.
struct SweepRanks {
  int rank = 0, size = 1;
  std::function<void()> barrier;  ///< all ranks wait here (MPI_Barrier); unused when size == 1
};

/// Runs the scene's sweep into out_dir (InputError when the scene has no sweep, or out_dir
/// holds a different sweep or foreign results). progress: print progress to stderr.
SweepOutcome run_sweep(const std::string& scene_path, const std::string& out_dir, bool progress = true,
                       const SweepRanks& ranks = {});

}  // namespace tendril
