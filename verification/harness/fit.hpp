// SPDX-License-Identifier: MIT
// Observed convergence order: GSL least-squares fit of log(error) against log(parameter).
#pragma once
#include <vector>

namespace rodem::verify {

struct PowerFit {
    double slope = 0.0;      ///< d log(err) / d log(x)
    double intercept = 0.0;  ///< log(err) at x = 1
    double slope_sd = 0.0;   ///< standard error of the slope
    int n = 0;               ///< points used (error > 0 and finite)
};

/// gsl_fit_linear of log(err) vs log(x); points with err <= 0 or NaN are skipped.
PowerFit fit_power(const std::vector<double>& x, const std::vector<double>& err);

}  // namespace rodem::verify
