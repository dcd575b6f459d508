#pragma once
// Flat, read-only views of the per-element data that the hot loops consume. The arrays are
// owned by the Model (engine/model.hpp); kernels see only pointers and counts, so the same
// loops can later run over device memory.
#include <cstdint>
#include <vector>

#include "kernels/rotation.hpp"

namespace tendril::kernels {

struct ElementArrays {
  int32_t n_tets = 0;
  const int32_t* tets = nullptr;          ///< n_tets x 4 node indices
  const double* rest = nullptr;           ///< n_nodes x 3 rest positions X
  const double* inv_dm = nullptr;         ///< n_tets x 9, Dm^-1 row-major (rows g_1..g_3)
  const double* volume = nullptr;         ///< n_tets, rest volume (> 0)
  const double* lambda = nullptr;         ///< n_tets, first Lame parameter
  const double* mu = nullptr;             ///< n_tets, shear modulus
  const double* rest_frame_t = nullptr;   ///< n_tets x 9, edge frame of the rest shape, transposed (method large)
};

/// Elements grouped into colors such that no two elements of a color share a node:
/// a color's elements can scatter in parallel without races, and every matrix or vector
/// entry receives its contributions in the same (color) order whatever the thread count.
struct ElementColoring {
  std::vector<int32_t> offsets;  ///< n_colors + 1, into order
  std::vector<int32_t> order;    ///< n_tets, element ids grouped by color, ascending within a color
  int32_t n_colors() const { return offsets.empty() ? 0 : int32_t(offsets.size()) - 1; }
};

/// Greedy coloring of the elements in id order (deterministic).
ElementColoring color_elements(int32_t n_nodes, const int32_t* tets, int32_t n_tets);

}  // namespace tendril::kernels
