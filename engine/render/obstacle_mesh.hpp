#pragma once
// Triangles of a rigid obstacle for pictures (engine/render): a plane as a square patch around a
// point of interest, a box's 12 triangles, a sphere and a cylinder as faceted surfaces, oriented
// outwards; a mesh obstacle as its own triangles.
#include <array>
#include <cstdint>
#include <vector>

#include "kernels/signed_distance.hpp"

namespace tendril {
class MeshObstacle;
}

namespace tendril::render {

/// Appends the obstacle's triangles to `vertices` (x, y, z) and `triangles` (indices). A plane
/// becomes a square of half size `extent` centred where `near` projects onto it.
void obstacle_mesh(const kernels::ObstacleGeometry& o, const std::array<double, 3>& near, double extent,
                   std::vector<float>& vertices, std::vector<uint32_t>& triangles);

/// Appends a mesh obstacle's triangles, translated (its trajectory's offset).
void obstacle_mesh(const MeshObstacle& mesh, const std::array<double, 3>& translation, std::vector<float>& vertices,
                   std::vector<uint32_t>& triangles);

}  // namespace tendril::render
