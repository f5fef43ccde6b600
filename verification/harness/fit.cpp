// SPDX-License-Identifier: MIT
#include "harness/fit.hpp"

#include <gsl/gsl_fit.h>

#include <cmath>

namespace rodem::verify {

PowerFit fit_power(const std::vector<double>& x, const std::vector<double>& err) {
    std::vector<double> lx, ly;
    for (std::size_t k = 0; k < x.size() && k < err.size(); ++k)
        if (err[k] > 0.0 && std::isfinite(err[k])) lx.push_back(std::log(x[k])), ly.push_back(std::log(err[k]));
    PowerFit f;
    f.n = static_cast<int>(lx.size());
    if (f.n < 2) return f;
    double c0, c1, cov00, cov01, cov11, sumsq;
    gsl_fit_linear(lx.data(), 1, ly.data(), 1, lx.size(), &c0, &c1, &cov00, &cov01, &cov11, &sumsq);
    f.slope = c1;
    f.intercept = c0;
    // gsl_fit_linear estimates the covariance from the scatter about the line.
    f.slope_sd = std::sqrt(cov11);
    return f;
}

}  // namespace rodem::verify
