#include "engine/control/constant_curvature.hpp"

#include <cmath>
#include <stdexcept>

namespace tendril {

Eigen::Matrix4d cc_section_transform(const std::array<double, 3>& l, const CcSection& s) {
  if (!(s.d > 0)) throw std::invalid_argument("cc_section_transform: the lines' distance d must be positive");
  double a = 0, b = 0;
  for (int i = 0; i < 3; ++i) {
    a += l[i] * std::cos(s.sigma[i]);
    b += l[i] * std::sin(s.sigma[i]);
  }
  const double ell = (l[0] + l[1] + l[2]) / 3;
  const double theta = 2 * std::sqrt(a * a + b * b) / (3 * s.d);
  const double phi = theta > 0 ? std::atan2(-b, -a) : 0.0;
  const double c = std::cos(phi), sn = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
  // r (1 - cos theta) and r sin theta with r = ell / theta, by series near theta = 0
  const double one_minus_cos_over = theta > 1e-4 ? (1 - ct) / theta : theta / 2 - theta * theta * theta / 24;
  const double sin_over = theta > 1e-4 ? st / theta : 1 - theta * theta / 6;
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t(0, 0) = c * c * ct + sn * sn;
  t(0, 1) = c * sn * (ct - 1);
  t(0, 2) = c * st;
  t(1, 0) = c * sn * (ct - 1);
  t(1, 1) = sn * sn * ct + c * c;
  t(1, 2) = sn * st;
  t(2, 0) = -c * st;
  t(2, 1) = -sn * st;
  t(2, 2) = ct;
  t(0, 3) = ell * c * one_minus_cos_over;
  t(1, 3) = ell * sn * one_minus_cos_over;
  t(2, 3) = ell * sin_over;
  return t;
}

std::array<double, 3> cc_tip(const std::vector<std::array<double, 3>>& lengths, const std::vector<CcSection>& sections,
                             const std::array<double, 3>& base) {
  if (lengths.size() != sections.size()) throw std::invalid_argument("cc_tip: three lengths per section");
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  for (int k = 0; k < 3; ++k) t(k, 3) = base[k];
  for (std::size_t i = 0; i < sections.size(); ++i) t = t * cc_section_transform(lengths[i], sections[i]);
  return {t(0, 3), t(1, 3), t(2, 3)};
}

}  // namespace tendril
