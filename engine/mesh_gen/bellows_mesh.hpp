#pragma once
// Parametric extensor bellows (the FeTCh actuator's principle, thesis 5.2): a closed chamber
// whose side wall is folded like an accordion, so that pressure extends it by unfolding the
// walls rather than by stretching the material. Axisymmetric about z, base face on z = 0.
//
// Profile in (r, z), built by revolving one closed polygon with gmsh's OpenCASCADE kernel:
//   base cap  z in [0, c]              solid disc of radius R - d
//   folds     z in [c, c + n p]        outer wall r_o(z): R - d at each fold's ends, R at its
//                                      middle (straight flanks); inner wall r_o(z) - h, where
//                                      h = t sqrt(d^2 + (p/2)^2) / (p/2) keeps the flanks t thick
//   top cap   z in [c + n p, 2c + n p] solid disc of radius R - d
// with R = outerRadius, t = wallThickness, n = folds, d = foldDepth, p = foldPitch,
// c = capThickness. The chamber is the region inside the inner wall between the caps.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/mesh_io/mesh.hpp"

namespace tendril {

struct BellowsParams {
  double outer_radius = 10;   ///< outerRadius: outer radius at the fold crests
  double wall_thickness = 1.5;///< wallThickness: normal thickness of the folded wall
  int folds = 4;              ///< folds: number of convolutions
  double fold_depth = 4;      ///< foldDepth: crest minus valley outer radius (0: a straight tube)
  double fold_pitch = 6;      ///< foldPitch: axial length of one fold
  double cap_thickness = 2;   ///< capThickness: thickness of each end cap
  double mesh_size = 1.5;     ///< meshSize: target tetrahedron edge length

  double length() const { return 2 * cap_thickness + folds * fold_pitch; }  ///< rest length
  double wall_offset() const;  ///< h, the radial distance between the outer and inner wall
};

/// The generated actuator: the tetrahedra plus the chamber's closed surface (as a physical
/// surface group named "cavity", tag 1, in mesh.triangles / mesh.triangle_region, oriented
/// with normals into the chamber) and the node groups of the two end faces.
struct BellowsMesh {
  TetMesh mesh;
  TriSurface cavity;                ///< the same chamber surface, compact (its own vertices)
  std::vector<int32_t> base_nodes;  ///< nodes on z = 0 (to be fixed)
  std::vector<int32_t> tip_nodes;   ///< nodes on z = length (the moving end)
  double length = 0;
};

/// The parameter names (camelCase, as in the scene file) and their valid ranges in words.
const std::vector<std::pair<std::string, std::string>>& bellows_parameters();

/// Sets parameter `name` (camelCase); returns an error ("unknown parameter ...") or "".
std::string set_bellows_parameter(BellowsParams& p, const std::string& name, double value);

/// Checks every range and the combinations (the chamber must stay open: R - d - h >= t).
/// Returns "" or "<parameter>: what is wrong" naming the parameter at fault.
std::string check_bellows(const BellowsParams& p);

/// Meshes the bellows with gmsh (serialized: gmsh has global state). InputError when the
/// parameters are invalid (message prefixed by `where`), SolveError when gmsh fails.
BellowsMesh bellows_mesh(const BellowsParams& p, const std::string& where = "bellows");

}  // namespace tendril
