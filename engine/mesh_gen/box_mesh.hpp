#pragma once
// Parametric generator: a structured tetrahedral box (each hexahedral cell split into six
// tetrahedra around its main diagonal, the Kuhn subdivision, conforming between cells).
#include <array>

#include "engine/mesh_io/mesh.hpp"

namespace tendril {

/// Box [origin, origin + size] with cells[0] x cells[1] x cells[2] cells, 6 tets per cell.
/// Nodes are numbered x fastest, then y, then z. InputError on non-positive sizes or counts.
TetMesh box_mesh(const std::array<double, 3>& size, const std::array<int, 3>& cells,
                 const std::array<double, 3>& origin = {0, 0, 0});

}  // namespace tendril
