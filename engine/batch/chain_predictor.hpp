#pragma once
// The starting point of a chain's next sample, extrapolated from the equilibria before it.
#include <array>
#include <vector>

namespace tendril {

/// Extrapolates a sample's displacement and multipliers from up to three previous equilibria
/// of its chain, as functions of the parameter tau along the last input step d = in1 - in2
/// (tau(in1) = 0, tau(in2) = -1; the new input's tau is clamped to [0, 2]): quadratic through
/// the three when the third lies on the same line further back (tau3 in (-4, -1.25)) and the new
/// input on it too, linear (the secant) through the last two otherwise, nothing with fewer.
/// A quadratic prediction leaves an error of O(h^3) where the secant leaves O(h^2) (h the step).
class ChainPredictor {
 public:
  /// Forgets the past equilibria (a chain restarts, or a sample failed).
  void clear() { n_ = 0; }
  /// Records an equilibrium at inputs `in`.
  void push(const std::vector<double>& in, const std::vector<double>& u, const std::vector<double>& lambda);
  /// Overwrites u and lambda with the prediction at inputs `in`; leaves them when fewer than two
  /// equilibria are known or the last two share their inputs. Returns the polynomial degree
  /// used (0: nothing predicted, 1: secant, 2: quadratic).
  int predict(const std::vector<double>& in, std::vector<double>& u, std::vector<double>& lambda) const;

 private:
  struct Past {
    std::vector<double> in, u, lambda;
  };
  std::array<Past, 3> p_;  ///< newest first
  int n_ = 0;
};

}  // namespace tendril
