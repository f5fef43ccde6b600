// SPDX-License-Identifier: MIT
// Beverloo fit (SPEC §5): reads rows `D W` (outlet width [m], steady flow rate [kg/s]) from a
// file and fits W = C (D - k d)^n by nonlinear least squares (GSL gsl_multifit_nlinear,
// trust-region Levenberg-Marquardt); prints n, C, k with their standard errors, one per line.
//   rodem_beverloo_fit TABLE d [n0]
#include <gsl/gsl_blas.h>
#include <gsl/gsl_multifit_nlinear.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace {
struct Data {
    std::vector<double> D, W;
    double d;
};

// Parameters p = (log C, k, n): log C keeps C > 0.
int residuals(const gsl_vector* p, void* data, gsl_vector* f) {
    const auto* s = static_cast<const Data*>(data);
    const double c = std::exp(gsl_vector_get(p, 0)), k = gsl_vector_get(p, 1), n = gsl_vector_get(p, 2);
    for (std::size_t i = 0; i < s->D.size(); ++i) {
        const double x = std::max(s->D[i] - k * s->d, 1e-12);
        gsl_vector_set(f, i, (c * std::pow(x, n) - s->W[i]) / s->W[i]);  // relative residuals
    }
    return GSL_SUCCESS;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: rodem_beverloo_fit TABLE d [n0]\n");
        return 2;
    }
    Data s;
    s.d = std::stod(argv[2]);
    const double n0 = argc > 3 ? std::stod(argv[3]) : 1.5;
    std::ifstream in(argv[1]);
    for (double D, W; in >> D >> W;)
        if (W > 0) s.D.push_back(D), s.W.push_back(W);
    const std::size_t n = s.D.size();
    if (n < 4) {
        std::fprintf(stderr, "%s: need at least 4 widths with a positive flow rate (got %zu)\n", argv[1], n);
        return 1;
    }
    // Start: k = 1, C from the widest outlet.
    const double k0 = 1.0;
    const double c0 = s.W.back() / std::pow(s.D.back() - k0 * s.d, n0);
    double x0[3] = {std::log(c0), k0, n0};
    gsl_vector_view x = gsl_vector_view_array(x0, 3);
    gsl_multifit_nlinear_fdf fdf;
    fdf.f = residuals;
    fdf.df = nullptr;  // finite-difference Jacobian
    fdf.fvv = nullptr;
    fdf.n = n;
    fdf.p = 3;
    fdf.params = &s;
    gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, 3);
    gsl_multifit_nlinear_init(&x.vector, &fdf, w);
    int info = 0;
    const int status = gsl_multifit_nlinear_driver(500, 1e-10, 1e-10, 1e-10, nullptr, nullptr, &info, w);
    gsl_matrix* J = gsl_multifit_nlinear_jac(w);
    gsl_matrix* covar = gsl_matrix_alloc(3, 3);
    gsl_multifit_nlinear_covar(J, 0.0, covar);
    gsl_vector* f = gsl_multifit_nlinear_residual(w);
    double chisq = 0.0;
    gsl_blas_ddot(f, f, &chisq);
    const double dof = n > 3 ? static_cast<double>(n - 3) : 1.0;
    const double scale = std::sqrt(std::max(chisq / dof, 1e-300));
    const gsl_vector* p = w->x;
    const double c = std::exp(gsl_vector_get(p, 0));
    std::printf("n %.4f %.4f\n", gsl_vector_get(p, 2), scale * std::sqrt(gsl_matrix_get(covar, 2, 2)));
    std::printf("C %.6g %.3g\n", c, c * scale * std::sqrt(gsl_matrix_get(covar, 0, 0)));
    std::printf("k %.4f %.4f\n", gsl_vector_get(p, 1), scale * std::sqrt(gsl_matrix_get(covar, 1, 1)));
    std::printf("rms_relative_residual %.4g\nstatus %s\n", std::sqrt(chisq / static_cast<double>(n)),
                gsl_strerror(status));
    gsl_matrix_free(covar);
    gsl_multifit_nlinear_free(w);
    return status == GSL_SUCCESS ? 0 : 1;
}
