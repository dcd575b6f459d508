#pragma once
// The constant-curvature kinematic model of a trunk (thesis 3.7.1.1, eqs 3.29-3.36; Hannan and
// Walker's three transformations): each section is a circular arc, its shape given by three
// lengths measured along lines parallel to the backbone at distance d, at angles sigma_1..3
// about it (equally spaced). With A = sum l_i cos sigma_i, B = sum l_i sin sigma_i:
//   backbone length  ell = (l1 + l2 + l3) / 3,
//   bending angle    theta = 2 sqrt(A^2 + B^2) / (3 d)    (= D / (3 d), 3.34 and 3.36),
//   bending plane    phi = atan2(-B, -A)  (towards the shortest line),
//   radius           r = ell / theta  (3.35),
// and the section's transform (3.29) is the rotation Rz(phi) Ry(theta) Rz(-phi) with the end at
// r (cos phi (1 - cos theta), sin phi (1 - cos theta), sin theta) (3.30-3.32; the thesis's 3.32
// prints sin phi for sin theta). Exact for lines on a true arc: l_i = ell - theta d cos(phi -
// sigma_i). The baseline beside the FEM (docs/control.md): cheap, and wrong where the trunk does
// not bend uniformly (a payload, a side load).
#include <Eigen/Core>

#include <array>
#include <vector>

namespace tendril {

struct CcSection {
  double d = 0;                     ///< distance of the three measured lines from the backbone
  std::array<double, 3> sigma{};    ///< their angles about the backbone (rad, from the section frame's x)
};

/// The section's homogeneous transform from its three lengths.
Eigen::Matrix4d cc_section_transform(const std::array<double, 3>& lengths, const CcSection& section);

/// The tip of a chain of sections (each in the frame the previous one ends in), the first
/// starting at `base` with its backbone along +z.
std::array<double, 3> cc_tip(const std::vector<std::array<double, 3>>& lengths, const std::vector<CcSection>& sections,
                             const std::array<double, 3>& base = {0, 0, 0});

}  // namespace tendril
