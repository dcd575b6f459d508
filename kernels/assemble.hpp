#pragma once
// Per-step element loops: rotations, internal forces and the tangent scattered into the
// preassigned slots of the sparse matrix (pattern and scatter map built once per Model).
#include <cstdint>

#include "kernels/element_arrays.hpp"

namespace tendril::kernels {

/// While alive, the element loops of this thread run serially: batch workers already fill the
/// cores with one instance each, and nested parallel loops would only add synchronization.
class SerialKernelsScope {
 public:
  SerialKernelsScope();
  ~SerialKernelsScope();
  SerialKernelsScope(const SerialKernelsScope&) = delete;
  SerialKernelsScope& operator=(const SerialKernelsScope&) = delete;

 private:
  bool previous_;
};

/// Which element tangent the loops build. Elastic: R K0 R^T with the element's rotation (SOFA's
/// tangent). Consistent: the exact Hessian of the polar-corotational energy (the elastic blocks
/// with the polar rotation plus rotational_stiffness, kernels/tet_element.hpp), each element's
/// projected to positive semi-definite unless `project` is false. For method large the forces keep
/// SOFA's edge-frame rotation and the consistent tangent is that of the polar energy (the large
/// forces have no energy and no symmetric Jacobian): a close quasi-Newton matrix.
struct TangentSpec {
  bool consistent = false;
  bool project = true;
  RotationMethod method = RotationMethod::Polar;
};

/// Stage `rotations`: R per element (n_tets x 9, row-major) from displacements u (n_nodes x 3).
/// Corotational off (linear formulation) is R = I and needs no call.
void compute_rotations(const ElementArrays& el, RotationMethod method, const double* u, double* rot);

/// Where the element tangent goes: slot[e * 78 + k] is the index into the matrix values of
/// entry k of tangent_entries (kernels/tet_element.hpp), or -1 where a fixed DOF is involved.
struct ScatterMap {
  const int32_t* slot = nullptr;  ///< n_tets x 78
};

/// The largest rotation angle (radians) between rot and rot_ref (n_tets x 9 each, row-major)
/// over the elements: the angle of R_ref^T R, from its trace (max drift of the corotational
/// frames since rot_ref was taken).
double max_rotation_drift(const double* rot, const double* rot_ref, int64_t n_tets);

/// Stage `internal_forces`: force = F(X + u) (n_nodes x 3, all nodes, overwritten; null: the
/// tangent only) and, when values is not null, the tangent values (nnz, overwritten). rot may be null (R = I).
/// Parallel over the elements of each color; the result is independent of the thread count.
void assemble_forces_tangent(const ElementArrays& el, const ElementColoring& colors,
                             const ScatterMap& scatter, const double* u, const double* rot,
                             int32_t n_nodes, double* force, double* values, int64_t nnz,
                             const TangentSpec& spec = {});

/// Per DOF the sum of the magnitudes of the element forces that meet there, sum_e |f_e| (n_nodes x 3,
/// overwritten): the scale of the cancellation in the assembled F(x), hence of its round-off.
void force_magnitudes(const ElementArrays& el, const double* u, const double* rot, int32_t n_nodes, double* absf);

/// The number of elements with a hyperelastic part that are inverted or flat (det F <= 0) at u:
/// their energy is undefined and the loops above give them NaN forces.
int64_t count_inverted(const ElementArrays& el, const double* u);

/// Elastic energy at displacement u (deterministic order): sum_e V_e/2 sigma:eps of the linear
/// part plus V_e Psi(F) of the hyperelastic part (+inf when an element with one is inverted).
double elastic_energy(const ElementArrays& el, const double* u, const double* rot);

/// Matrix-free tangent product y = K v over the full DOF vector (n_nodes x 3): the same
/// element blocks as the assembled tangent, never stored. Entries of v at fixed DOFs must be
/// zero; y is overwritten on all DOFs (the caller reads the free ones). A consistent `spec` needs
/// the displacement u the tangent belongs to.
void tangent_multiply(const ElementArrays& el, const ElementColoring& colors, const double* rot,
                      int32_t n_nodes, const double* v, double* y, const double* u = nullptr,
                      const TangentSpec& spec = {});

/// The element defects of method large: defects[e * 144 ..] = J_e - K_e (12 x 12, column-major,
/// node-major xyz), the exact Jacobian of SOFA's large forces (large_force_jacobian) less the
/// linear block that `spec` assembles (the polar Hessian with the rotations rot), 0 for an element
/// without a linear part (a hyperelastic part has the same exact Hessian in both and cancels).
/// Added to the assembled tangent's product, their product (element_matrices_multiply) gives the
/// exact Jacobian's of method large, whose own matrix is not symmetric and is never assembled.
/// One pass per linearization, a dozen frame derivatives per element.
void large_jacobian_defects(const ElementArrays& el, const double* rot, const double* u, const TangentSpec& spec,
                            double* defects);

/// y = sum_e M_e v_e over the full DOF vector (n_nodes x 3, overwritten) for per-element 12 x 12
/// matrices (column-major, node-major xyz).
void element_matrices_multiply(const ElementArrays& el, const ElementColoring& colors, int32_t n_nodes,
                               const double* mats, const double* v, double* y);

/// Diagonal of the tangent over the full DOF vector (n_nodes x 3, overwritten).
void tangent_diagonal(const ElementArrays& el, const ElementColoring& colors, const double* rot,
                      int32_t n_nodes, double* diag, const double* u = nullptr, const TangentSpec& spec = {});

}  // namespace tendril::kernels
