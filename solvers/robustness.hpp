#pragma once
// The robustness bound of the sensor-space PI loop (thesis 4.19-4.40).
//
// Per sensor channel, with e the sensor error, h its integral, v = -kp e - ki h the control and
// w the inversion error (4.19: w = (I - J Jhat^+) v), the closed loop (4.21) is
//   X+ = C X + D w,   z = F X,   X = [e; h],
//   C = [[1 - kp, -ki], [1, 1]],  D = [1; 0],  F = [kp, ki]          (gains per control period)
// and the inversion error is bounded by |w| <= gamma |F X| (4.27: sigma_max(I - J Jhat^+) <=
// gamma). Every block of the m-sensor loop is a multiple of I_m, so its transfer matrix is
// g(z) I_m and its margins are the scalar channel's for any m. The loop is certified stable for
// every inversion error of norm <= gamma (unstructured, time-varying) when gamma < 1/||g||_inf
// (small gain), equivalently when P > 0, alpha > 0 exist with
//   Q = [[C^T P C - P + alpha gamma^2 F^T F, C^T P D], [D^T P C, D^T P D - alpha]] < 0   (4.38).
// Not covered: anything that is not an inversion error of that form (actuator lag, dead zone,
// saturation, sensor quantization and noise); see docs/control.md.
#include <Eigen/Core>

#include <complex>
#include <optional>
#include <string>

namespace tendril::solvers {

/// The scalar channel's matrices.
struct PiLoop {
  Eigen::Matrix2d C;
  Eigen::Vector2d D;
  Eigen::RowVector2d F;
};
PiLoop pi_loop(double kp, double ki);

/// A certificate (P, alpha) for gamma, checked by eigenvalues: P > 0 and Q < 0. The margin is
/// coordinate-free: the largest eigenvalue of Q scaled to a unit diagonal, S Q S with S =
/// diag(|Q_ii|^-1/2) (a congruence, so the sign is Q's; its entries are of order 1 whatever the
/// scales of e and h).
struct Certificate {
  double gamma = 0;
  Eigen::Matrix2d P = Eigen::Matrix2d::Zero();
  double alpha = 0;
  Eigen::Vector2d p_eigenvalues = Eigen::Vector2d::Zero();  ///< ascending
  Eigen::Vector3d q_eigenvalues = Eigen::Vector3d::Zero();  ///< of Q itself, ascending
  double normalized_max = 0;  ///< largest eigenvalue of the unit-diagonal S Q S (< 0 for a certificate)
  bool valid = false;         ///< P > 0 and normalized_max <= -required margin
};

/// The default margin a certificate must keep: normalized_max <= -1e-6.
constexpr double kCertificateMargin = 1e-6;

/// Checks (P, alpha) for gamma on the loop (kp, ki), independently of how they were found.
Certificate check_certificate(double kp, double ki, double gamma, const Eigen::Matrix2d& p, double alpha,
                              double margin = kCertificateMargin);

/// A certificate for gamma, or none: the stabilizing solution of the Riccati equation that makes
/// Q's Schur complement -eps I (in coordinates [e; ki h], where both states have one scale),
/// then its margin maximized (Nelder-Mead on P, alpha = 1). Checked by check_certificate.
std::optional<Certificate> find_certificate(double kp, double ki, double gamma, double margin = kCertificateMargin);

/// |g(e^{i theta})| of the scalar channel.
double loop_gain(double kp, double ki, double theta);

struct RobustnessResult {
  double kp = 0, ki = 0;
  std::complex<double> poles[2];  ///< of C, the nominal loop (w = 0)
  double spectral_radius = 0;
  bool nominal_stable = false;  ///< spectral radius < 1
  std::string nominal;          ///< "stable", or what is wrong, in words
  double hinf_norm = NAN;       ///< ||g||_inf by a frequency sweep refined by golden sections
  double hinf_theta = NAN;      ///< where (rad per control period)
  double hinf_norm_exact = NAN; ///< by the stationary points of |g|^2 in cos(theta) (closed form)
  double max_gamma = 0;         ///< 1 / ||g||_inf (0 when the nominal loop is not stable)
  double max_gamma_certified = 0;  ///< the largest gamma with a certificate of the required margin (bisection)
  std::optional<Certificate> certificate;  ///< at max_gamma_certified
};

/// The bound for the gains (per control period, kp > 0, ki > 0 checked by the caller).
RobustnessResult robustness_bound(double kp, double ki, double margin = kCertificateMargin);

}  // namespace tendril::solvers
