// The PI loop's robustness bound (solvers/robustness.hpp, thesis 4.19-4.40) against the thesis's
// figures and against independent checks: two ways to the H-infinity norm, the bound's tightness
// shown by the eigenvalues of a two-channel loop under a destabilizing inversion error, and
// certificates checked by eigenvalues.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "solvers/robustness.hpp"

namespace tendril::solvers {
namespace {

constexpr double kKp = 0.14, kKi = 0.0003;  // thesis 4.39-4.40

// The spectral radius of the m = 2 loop X+ = (C (x) I2 + (D (x) I2) Delta (F (x) I2)) X with a
// constant inversion error Delta = gamma R(phi), a rotation by phi scaled by gamma: on the
// complex combination of the two channels it acts as the complex gain gamma e^{i phi}.
double radius_under_rotation(double kp, double ki, double gamma, double phi) {
  const PiLoop l = pi_loop(kp, ki);
  const Eigen::Matrix2d i2 = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d delta;
  delta << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  delta *= gamma;
  Eigen::Matrix4d c = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 2> d = Eigen::Matrix<double, 4, 2>::Zero();
  Eigen::Matrix<double, 2, 4> f = Eigen::Matrix<double, 2, 4>::Zero();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) c.block<2, 2>(2 * i, 2 * j) = l.C(i, j) * i2;
  d.topRows<2>() = l.D[0] * i2;
  f.leftCols<2>() = l.F[0] * i2;
  f.rightCols<2>() = l.F[1] * i2;
  const Eigen::Matrix4d closed = c + d * delta * f;
  return Eigen::EigenSolver<Eigen::Matrix4d>(closed, false).eigenvalues().cwiseAbs().maxCoeff();
}

TEST(Robustness, ThesisGainsGiveTheThesisBound) {
  const RobustnessResult r = robustness_bound(kKp, kKi);
  ASSERT_TRUE(r.nominal_stable) << r.nominal;
  // thesis 4.40: max gamma = 0.98685 (found by bisection on an SDP solver's feasibility; the
  // exact 1 / ||g||_inf is 0.9868726)
  EXPECT_NEAR(r.max_gamma, 0.98685, 1e-3);
  EXPECT_NEAR(r.max_gamma, 0.98685, 1e-4);
  // nominal poles: roots of z^2 - 1.86 z + 0.8603
  EXPECT_NEAR(std::abs(r.poles[0]), 0.997823, 1e-6);
  EXPECT_NEAR(std::abs(r.poles[1]), 0.862177, 1e-6);
}

TEST(Robustness, FrequencySweepAndStationaryPointsAgree) {
  for (const auto& [kp, ki] : {std::pair{0.14, 0.0003}, {0.5, 0.01}, {0.05, 0.001}, {1.2, 0.2}, {0.3, 0.05}}) {
    const RobustnessResult r = robustness_bound(kp, ki);
    ASSERT_TRUE(r.nominal_stable) << kp << " " << ki << ": " << r.nominal;
    EXPECT_NEAR(r.hinf_norm, r.hinf_norm_exact, 1e-10 * r.hinf_norm_exact) << kp << " " << ki;
    EXPECT_NEAR(loop_gain(kp, ki, r.hinf_theta), r.hinf_norm_exact, 1e-10) << kp << " " << ki;
    // the integral action makes the gain at DC exactly 1: the bound never exceeds 1
    EXPECT_NEAR(loop_gain(kp, ki, 0.0), 1.0, 1e-12);
    EXPECT_LE(r.max_gamma, 1.0 + 1e-12);
  }
}

// The bound is tight: an inversion error of norm just above it, with the worst phase at the
// peak frequency, puts a pole of the two-channel loop outside the unit circle; every phase just
// below it keeps the loop stable.
TEST(Robustness, BoundIsTightForAnInversionErrorOfThatNorm) {
  const RobustnessResult r = robustness_bound(kKp, kKi);
  const std::complex<double> z = std::polar(1.0, r.hinf_theta);
  const std::complex<double> g = (kKp * (z - 1.0) + kKi) / ((z - 1.0) * (z - 1.0 + kKp) + kKi);
  // 1 - delta g = 0 (the loop's return difference for w = delta z) at delta = 1 / g
  const double worst_phase = -std::arg(g);
  EXPECT_GT(radius_under_rotation(kKp, kKi, 1.001 * r.max_gamma, worst_phase), 1.0);
  EXPECT_NEAR(radius_under_rotation(kKp, kKi, r.max_gamma, worst_phase), 1.0, 1e-6);
  for (int k = 0; k < 72; ++k)
    EXPECT_LT(radius_under_rotation(kKp, kKi, 0.999 * r.max_gamma, 2 * M_PI * k / 72), 1.0) << k;
}

TEST(Robustness, CertificatesCheckByEigenvalues) {
  // the thesis's printed certificate for gamma = 0.98 (4.39): valid, with a thin margin
  Eigen::Matrix2d p;
  p << 646.4512, 1.2983, 1.2983, 0.0087;
  const Certificate thesis = check_certificate(kKp, kKi, 0.98, p, 4655);
  EXPECT_TRUE(thesis.valid);
  EXPECT_LT(thesis.q_eigenvalues[2], 0);
  EXPECT_GT(thesis.q_eigenvalues[2], -1e-4);  // -1.3e-5 against ||Q|| ~ 4e3
  EXPECT_NEAR(thesis.normalized_max, -4.64e-3, 0.05e-3);
  // and it does not certify gamma = 0.99 (above the bound)
  EXPECT_FALSE(check_certificate(kKp, kKi, 0.99, p, 4655).valid);

  // ours for 0.98: valid, with a normalized margin like the thesis's
  const std::optional<Certificate> c = find_certificate(kKp, kKi, 0.98);
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->valid);
  EXPECT_LT(c->normalized_max, -1e-3);
  EXPECT_GT(c->p_eigenvalues[0], 0);
  // independent re-check of the returned P
  EXPECT_TRUE(check_certificate(kKp, kKi, 0.98, c->P, c->alpha).valid);
  // none above the bound
  EXPECT_FALSE(find_certificate(kKp, kKi, 0.99));
}

TEST(Robustness, CertifiedBoundApproachesTheSmallGainBound) {
  const RobustnessResult r = robustness_bound(kKp, kKi);
  ASSERT_TRUE(r.certificate);
  EXPECT_LE(r.max_gamma_certified, r.max_gamma);
  EXPECT_GT(r.max_gamma_certified, r.max_gamma - 1e-4);
  EXPECT_TRUE(r.certificate->valid);
  EXPECT_DOUBLE_EQ(r.certificate->gamma, r.max_gamma_certified);
  // a tighter required margin certifies a smaller gamma
  const RobustnessResult strict = robustness_bound(kKp, kKi, 1e-3);
  EXPECT_LT(strict.max_gamma_certified, r.max_gamma_certified);
  EXPECT_LE(strict.certificate->normalized_max, -1e-3);
}

TEST(Robustness, DestabilizingGainsAreReportedWithThePoles) {
  // kp > 2 + ki flips the error's sign every period: a pole beyond -1
  const RobustnessResult r = robustness_bound(2.5, 0.01);
  EXPECT_FALSE(r.nominal_stable);
  EXPECT_GT(r.spectral_radius, 1.0);
  EXPECT_NE(r.nominal.find("unstable"), std::string::npos) << r.nominal;
  EXPECT_EQ(r.max_gamma, 0.0);
  EXPECT_FALSE(r.certificate);
  // the product of the poles is det C = 1 - kp + ki
  EXPECT_NEAR(std::abs(r.poles[0] * r.poles[1]), std::abs(1 - 2.5 + 0.01), 1e-12);
  // ki = 0: the integral is never corrected, a pole stays at 1
  const RobustnessResult m = robustness_bound(0.14, 0.0);
  EXPECT_FALSE(m.nominal_stable);
  EXPECT_NE(m.nominal.find("marginally"), std::string::npos) << m.nominal;
}

}  // namespace
}  // namespace tendril::solvers
