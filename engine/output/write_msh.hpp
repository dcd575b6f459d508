#pragma once
#include <string>

#include "engine/mesh_io/mesh.hpp"

namespace tendril {

/// Writes a tetrahedral mesh as Gmsh MSH 2.2 ASCII: region tags as physical groups, and the
/// tagged triangles of surface groups with their $PhysicalNames (a cavity's `surfaceRegion`).
void write_msh22(const std::string& path, const TetMesh& mesh);

}  // namespace tendril
