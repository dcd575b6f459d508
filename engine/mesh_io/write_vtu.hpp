#pragma once
// ParaView output: VTK XML UnstructuredGrid (.vtu) and .pvd series.
#include <string>
#include <utility>
#include <vector>

namespace tendril {

/// One data array attached to points or cells.
struct VtuField {
  std::string name;
  int components = 1;           ///< 1, 3, 6 (symmetric tensor, VTK order xx yy zz xy yz xz) or 9
  bool on_cells = false;        ///< false: one tuple per point; true: one per cell
  std::vector<double> values;   ///< n x components
};

/// Writes a tetrahedral mesh with fields as .vtu (binary base64 inline, so any reader opens it).
/// nodes: n_nodes x 3, tets: n_tets x 4. Throws InputError when the file cannot be written.
void write_vtu(const std::string& path, const std::vector<double>& nodes,
               const std::vector<int32_t>& tets, const std::vector<VtuField>& fields);

/// Writes a ParaView collection: (time, file relative to the .pvd) per step.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& steps);

}  // namespace tendril
