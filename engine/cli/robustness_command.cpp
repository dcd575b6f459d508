#include "engine/cli/robustness_command.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "engine/error.hpp"
#include "solvers/robustness.hpp"

namespace tendril::cli {

namespace {

void require_positive(const char* flag, double v) {
  if (!std::isfinite(v) || !(v > 0))
    throw InputError(std::string(flag) + ": must be a positive number (a gain per control period), got " +
                     std::to_string(v));
}

nlohmann::json certificate_json(const solvers::Certificate& c, double margin) {
  nlohmann::json j;
  j["gamma"] = c.gamma;
  j["P"] = {{c.P(0, 0), c.P(0, 1)}, {c.P(1, 0), c.P(1, 1)}};
  j["alpha"] = c.alpha;
  j["P_eigenvalues"] = {c.p_eigenvalues[0], c.p_eigenvalues[1]};
  j["Q_eigenvalues"] = {c.q_eigenvalues[0], c.q_eigenvalues[1], c.q_eigenvalues[2]};
  j["normalized_max_eigenvalue"] = c.normalized_max;
  j["required_margin"] = margin;
  j["valid"] = c.valid;
  return j;
}

void print_certificate(const char* what, const solvers::Certificate& c) {
  std::printf("%s: gamma %.8g, alpha %.6g, P = [[%.9g, %.9g], [%.9g, %.9g]]\n", what, c.gamma, c.alpha, c.P(0, 0),
              c.P(0, 1), c.P(1, 0), c.P(1, 1));
  std::printf("  eig(P) = %.6g, %.6g; eig(Q) = %.6g, %.6g, %.6g; Q scaled to a unit diagonal: largest eigenvalue %.3g\n",
              c.p_eigenvalues[0], c.p_eigenvalues[1], c.q_eigenvalues[0], c.q_eigenvalues[1], c.q_eigenvalues[2],
              c.normalized_max);
}

}  // namespace

int robustness_command(double kp, double ki, std::optional<double> gamma, double margin, bool json) {
  require_positive("--kp", kp);
  require_positive("--ki", ki);
  if (!std::isfinite(margin) || !(margin > 0) || margin >= 1)
    throw InputError("--margin: must be in (0, 1), got " + std::to_string(margin));
  if (gamma && (!std::isfinite(*gamma) || !(*gamma >= 0)))
    throw InputError("--gamma: must be a number >= 0, got " + std::to_string(*gamma));
  const solvers::RobustnessResult r = solvers::robustness_bound(kp, ki, margin);
  std::optional<solvers::Certificate> at;
  if (gamma && r.nominal_stable) at = solvers::find_certificate(kp, ki, *gamma, margin);
  const char* method =
      "small gain: max gamma = 1 / ||g||_inf of the loop seen by the inversion error (4.21, 4.26-4.38); ||g||_inf "
      "by a frequency sweep refined by golden sections, checked against the closed-form stationary points of |g|^2; "
      "certificate (P, alpha) of 4.38 from a Riccati equation with its margin maximized (Nelder-Mead), checked by "
      "eigenvalues";
  if (json) {
    nlohmann::json j;
    j["kp"] = kp;
    j["ki"] = ki;
    j["nominal"] = {{"stable", r.nominal_stable},
                    {"status", r.nominal},
                    {"poles", {{r.poles[0].real(), r.poles[0].imag()}, {r.poles[1].real(), r.poles[1].imag()}}},
                    {"spectral_radius", r.spectral_radius}};
    j["method"] = method;
    j["max_gamma"] = r.max_gamma;
    if (r.nominal_stable) {
      j["hinf_norm"] = r.hinf_norm_exact;
      j["hinf_norm_sweep"] = r.hinf_norm;
      j["hinf_frequency_rad_per_period"] = r.hinf_theta;
      j["max_gamma_certified"] = r.max_gamma_certified;
    }
    if (r.certificate) {
      const nlohmann::json c = certificate_json(*r.certificate, margin);
      j["P"] = c["P"];
      j["alpha"] = c["alpha"];
      j["certificate"] = c;
    }
    if (gamma) j["certificate_at_gamma"] = at ? certificate_json(*at, margin) : nlohmann::json(nullptr);
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("PI loop in sensor space, kp %.6g, ki %.6g per control period (thesis 4.8-4.12, 4.21)\n", kp, ki);
  std::printf("nominal poles: %.9g%+.9gi, %.9g%+.9gi (spectral radius %.9g): %s\n", r.poles[0].real(),
              r.poles[0].imag(), r.poles[1].real(), r.poles[1].imag(), r.spectral_radius, r.nominal.c_str());
  if (!r.nominal_stable) {
    std::printf("max gamma = 0: no inversion error is tolerated, the nominal loop itself is not stable\n");
    return 0;
  }
  std::printf("||g||_inf = %.10g at %.6g rad per period (sweep %.10g)\n", r.hinf_norm_exact, r.hinf_theta,
              r.hinf_norm);
  std::printf("max gamma = %.8g: stable for every inversion error (4.19) with sigma_max(I - J Jhat^+) < gamma\n",
              r.max_gamma);
  if (r.certificate) {
    std::printf("certified up to gamma %.8g (certificate margin %.1e):\n", r.max_gamma_certified, margin);
    print_certificate("  certificate", *r.certificate);
  }
  if (gamma) {
    if (at)
      print_certificate("certificate at --gamma", *at);
    else
      std::printf("no certificate at gamma %.8g with margin %.1e%s\n", *gamma, margin,
                  *gamma >= r.max_gamma ? " (at or above the bound)" : "");
  }
  std::printf("covers: the inversion error of 4.19 only; not actuator lag, dead zone, saturation, quantization or "
              "noise (docs/control.md)\n");
  return 0;
}

}  // namespace tendril::cli
