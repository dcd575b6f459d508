#include "engine/batch/chain_predictor.hpp"

#include <algorithm>
#include <cmath>

namespace tendril {

void ChainPredictor::push(const std::vector<double>& in, const std::vector<double>& u,
                          const std::vector<double>& lambda) {
  std::rotate(p_.rbegin(), p_.rbegin() + 1, p_.rend());  // the oldest slot becomes the newest
  p_[0].in = in, p_[0].u = u, p_[0].lambda = lambda;
  n_ = std::min(n_ + 1, 3);
}

int ChainPredictor::predict(const std::vector<double>& in, std::vector<double>& u, std::vector<double>& lambda) const {
  if (n_ < 2 || in.size() != p_[0].in.size() || in.size() != p_[1].in.size()) return 0;
  const std::vector<double>&in1 = p_[0].in, &in2 = p_[1].in;
  double dd = 0;
  for (std::size_t k = 0; k < in.size(); ++k) dd += (in1[k] - in2[k]) * (in1[k] - in2[k]);
  if (!(dd > 0)) return 0;
  auto tau = [&](const std::vector<double>& x) {
    double t = 0;
    for (std::size_t k = 0; k < in.size(); ++k) t += (x[k] - in1[k]) * (in1[k] - in2[k]);
    return t / dd;
  };
  auto off_line = [&](const std::vector<double>& x, double t) {  // squared distance from the line / dd
    double o = 0;
    for (std::size_t k = 0; k < in.size(); ++k) o += std::pow(x[k] - in1[k] - t * (in1[k] - in2[k]), 2);
    return o / dd;
  };
  constexpr double kOnLine = 1e-6;  // squared, relative to the last step
  const double t_in = tau(in), t = std::clamp(t_in, 0.0, 2.0);
  // Lagrange weights at t of the nodes 0 (in1), -1 (in2) and t3 (in3)
  double w1 = 1 + t, w2 = -t, w3 = 0;
  if (n_ == 3 && p_[2].in.size() == in.size()) {
    const double t3 = tau(p_[2].in);
    if (t3 < -1.25 && t3 > -4 && off_line(p_[2].in, t3) < kOnLine && off_line(in, t_in) < kOnLine) {
      w1 = (t + 1) * (t - t3) / (-t3);
      w2 = t * (t - t3) / (1 + t3);
      w3 = t * (t + 1) / (t3 * (t3 + 1));
    }
  }
  auto mix = [&](std::vector<double>& out, std::vector<double> Past::*field) {
    const std::vector<double>&a = p_[0].*field, &b = p_[1].*field, &c = p_[2].*field;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = w1 * a[i] + w2 * b[i] + (w3 != 0 ? w3 * c[i] : 0.0);
  };
  mix(u, &Past::u);
  mix(lambda, &Past::lambda);
  return w3 != 0 ? 2 : 1;
}

}  // namespace tendril
