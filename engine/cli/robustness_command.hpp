#pragma once
#include <optional>

namespace tendril::cli {

/// `tendril robustness`: the PI loop's robustness bound (thesis 4.19-4.40) for the gains, as
/// text or as JSON; with `gamma`, also the certificate for that gamma. Gains are checked here
/// (positive, finite: InputError naming the flag). Returns the exit code.
int robustness_command(double kp, double ki, std::optional<double> gamma, double margin, bool json);

}  // namespace tendril::cli
