// SPDX-License-Identifier: MIT
// friction_study: the friction bumpiness tables (docs/verification.md). Runs the tilt and drag
// tests for every rod model, mu = 0.3 and 0.5, in 2D and 3D, next to the force-balance prediction,
// and the multiple-contact stiffness of two parallel rods; writes
//   OUT/friction_bumpiness.csv, OUT/parallel_contact_stiffness.csv,
//   OUT/friction_prediction_curve.csv (the prediction on a fine alpha grid, for the plot) and
//   OUT/friction_headline.md (key figures and the study's targets).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "friction_study.hpp"
#include "rodem/io/output.hpp"

namespace {

using namespace rodem::friction;

struct Row {
    int dim = 2;
    std::string test;  // "tilt" or "drag"
    RodModelCase model;
    double mu = 0.0;
    double theta_c = NAN, theta_pred = NAN, theta_cone = NAN;  // [rad], tilt only
    double mu_eff = NAN, mu_eff_pred = NAN;
    double friction_error = NAN, friction_error_pred = NAN;
    double creep = 0.0, seconds = 0.0;
    long steps = 0;
};

template <int Dim>
void run_row(Row& row, const Config& cfg) {
    const Setup st = make_setup<Dim>(row.model, row.mu, cfg);
    const Geometry g = st.geom;
    if (row.test == "tilt") {
        const TiltResult r = run_tilt<Dim>(st, cfg);
        row.theta_c = r.theta_c;
        row.mu_eff = std::tan(r.theta_c);
        row.theta_pred = predicted_theta_c(g, row.mu);
        row.theta_cone = cone_bound_theta_c(g, row.mu);
        row.mu_eff_pred = std::tan(row.theta_pred);
        row.creep = r.creep;
        row.steps = r.steps;
    } else {
        const DragResult r = run_drag<Dim>(st, cfg);
        row.mu_eff = r.mu_eff;
        row.mu_eff_pred = predicted_drag_mu_eff(g, row.mu);
        row.steps = r.steps;
    }
}

std::string fmt_or_empty(double x, const char* spec) {
    return std::isnan(x) ? std::string() : fmt::format(fmt::runtime(spec), x);
}

/// What the command line chose.
struct Study {
    std::string out = "results";
    int jobs = 2;
    std::vector<int> dims{2, 3};
    std::vector<std::string> tests{"tilt", "drag"};
    std::vector<double> mus{0.3, 0.5};
    std::vector<double> alphas;  ///< only these models (empty: all)
    bool skip_stiffness = false;
    Config cfg;
    bool has_test(const std::string& t) const { return std::find(tests.begin(), tests.end(), t) != tests.end(); }
};

/// Every case of the study: dim x test x mu x model.
std::vector<Row> make_rows(const Study& st) {
    std::vector<Row> rows;
    for (int dim : st.dims)
        for (const auto& test : st.tests)
            for (double mu : st.mus)
                for (const auto& m : study_models()) {
                    if (!st.alphas.empty() && std::find(st.alphas.begin(), st.alphas.end(), m.alpha) == st.alphas.end())
                        continue;
                    Row r;
                    r.dim = dim, r.test = test, r.model = m, r.mu = mu;
                    rows.push_back(r);
                }
    return rows;
}

void print_row(const Row& row) {
    if (row.test == "tilt")
        fmt::print("{}D tilt {:<22} mu={:.1f}  theta_c={:8.4f} deg  predicted {:8.4f} deg  diff {:+.4f} deg  "
                   "(cone bound {:.4f})  {:7d} steps {:5.1f} s\n",
                   row.dim, row.model.label(), row.mu, row.theta_c / deg, row.theta_pred / deg,
                   (row.theta_c - row.theta_pred) / deg, row.theta_cone / deg, row.steps, row.seconds);
    else
        fmt::print("{}D drag {:<22} mu={:.1f}  mu_eff={:8.5f}  predicted {:8.5f}  ratio-1 {:+.4f}  {:7d} steps "
                   "{:5.1f} s\n",
                   row.dim, row.model.label(), row.mu, row.mu_eff, row.mu_eff_pred, row.mu_eff / row.mu_eff_pred - 1.0,
                   row.steps, row.seconds);
    std::fflush(stdout);
}

/// Runs the cases on `jobs` worker threads, the longest first (3D, many spheres), so that the
/// workers finish together; then the friction errors, relative to the capsule of the same
/// dimension, test and mu.
void run_rows(std::vector<Row>& rows, const Config& cfg, int jobs) {
    std::vector<std::size_t> order(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        auto cost = [&](const Row& r) { return r.dim * 10.0 + (r.model.capsule() ? 0.0 : 1.0 / (1.05 - r.model.alpha)); };
        return cost(rows[a]) > cost(rows[b]);
    });
    std::atomic<std::size_t> next{0};
    std::mutex print_mutex;
    auto worker = [&] {
        for (;;) {
            const std::size_t k = next++;
            if (k >= order.size()) return;
            Row& row = rows[order[k]];
            const auto t0 = std::chrono::steady_clock::now();
            if (row.dim == 2)
                run_row<2>(row, cfg);
            else
                run_row<3>(row, cfg);
            row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::lock_guard lock(print_mutex);
            print_row(row);
        }
    };
    std::vector<std::thread> pool;
    for (int j = 0; j < std::max(1, jobs); ++j) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    for (auto& r : rows)
        for (const auto& c : rows)
            if (c.model.capsule() && c.dim == r.dim && c.test == r.test && c.mu == r.mu) {
                r.friction_error = r.mu_eff / c.mu_eff - 1.0;
                r.friction_error_pred = r.mu_eff_pred / c.mu_eff_pred - 1.0;
            }
}

std::string bumpiness_csv(const std::vector<Row>& rows) {
    std::string f = "dim,test,model,alpha,mu,theta_c_deg,mu_eff,mu_eff_predicted,friction_error\n";
    for (const auto& r : rows)
        f += fmt::format("{},{},{},{},{},{},{:.6f},{:.6f},{:.6f}\n", r.dim, r.test, r.model.model, r.model.alpha, r.mu,
                         fmt_or_empty(r.theta_c / deg, "{:.4f}"), r.mu_eff, r.mu_eff_pred, r.friction_error);
    return f;
}

/// The prediction on a fine alpha grid (capsule = alpha 1), for the plot.
std::string prediction_curve_csv(const Study& st) {
    std::string f = "dim,test,mu,alpha,mu_eff_predicted,friction_error_predicted\n";
    for (int dim : {2, 3})
        for (const char* test : {"tilt", "drag"})
            for (double mu : st.mus) {
                auto pred = [&](double alpha) {
                    const RodModelCase m{alpha < 1.0 ? "superposed" : "capsule", alpha};
                    const Geometry g = geometry(dim, m, st.cfg);
                    return std::string(test) == "tilt" ? std::tan(predicted_theta_c(g, mu)) : predicted_drag_mu_eff(g, mu);
                };
                const double ref = pred(1.0);
                for (int k = 0; k <= 100; ++k) {
                    const double alpha = k / 100.0, v = pred(alpha);
                    f += fmt::format("{},{},{},{:.2f},{:.6f},{:.6f}\n", dim, test, mu, alpha, v, v / ref - 1.0);
                }
            }
    return f;
}

/// Multiple-contact stiffness of two parallel rods.
struct SRow {
    int dim;
    RodModelCase m;
    bool staggered;
    double overlap;
    StiffnessResult r;
};

std::vector<SRow> run_stiffness(const Study& st) {
    std::vector<SRow> srows;
    for (int dim : st.dims)
        for (const auto& m : study_models())
            for (bool staggered : {false, true}) {
                if (m.capsule() && staggered) continue;
                for (double ov : {1e-3, 1e-2, 5e-2}) {
                    SRow s{dim, m, staggered, ov, {}};
                    s.r = dim == 2 ? run_parallel<2>(m, staggered, ov * st.cfg.d, st.cfg)
                                   : run_parallel<3>(m, staggered, ov * st.cfg.d, st.cfg);
                    srows.push_back(s);
                }
            }
    return srows;
}

std::string stiffness_csv(const std::vector<SRow>& srows, const Config& cfg) {
    std::string f = "dim,model,alpha,phase,N,overlap_over_d,n_contacts,n_contacts_predicted,force_N,force_predicted_N,"
                    "k_eff_N_per_m,k_eff_predicted_N_per_m,k_eff_over_k_n\n";
    for (const auto& s : srows)
        f += fmt::format("{},{},{},{},{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.4f}\n", s.dim, s.m.model, s.m.alpha,
                         s.staggered ? "staggered" : "aligned", s.r.N, s.overlap, s.r.n_contacts, s.r.n_contacts_pred,
                         s.r.force, s.r.force_pred, s.r.k_eff, s.r.k_eff_pred, s.r.k_eff / cfg.k_n);
    return f;
}

const Row* find_row(const std::vector<Row>& rows, int dim, const std::string& test, const std::string& model,
                    double alpha, double mu) {
    for (const auto& r : rows)
        if (r.dim == dim && r.test == test && r.model.model == model && r.model.alpha == alpha && r.mu == mu) return &r;
    return nullptr;
}

/// The tilt test's targets: theta_c, the 2D capsule's mu_eff, the reference figures.
std::string tilt_targets(const std::vector<Row>& rows, const Study& st) {
    double worst_theta = 0.0;
    std::string worst_case;
    for (const auto& r : rows)
        if (r.test == "tilt") {
            const double e = std::abs(r.theta_c - r.theta_pred) / deg;
            if (!(e <= worst_theta)) worst_theta = e, worst_case = fmt::format("{}D {} mu={}", r.dim, r.model.label(), r.mu);
        }
    std::string f = fmt::format("- theta_c within 0.5 deg of the prediction, every model, mu, dim: largest |diff| = "
                                "{:.3f} deg ({}) -> {}\n",
                                worst_theta, worst_case, worst_theta <= 0.5 ? "met" : "MISSED");
    for (double mu : st.mus)
        if (const Row* c = find_row(rows, 2, "tilt", "capsule", 1.0, mu))
            f += fmt::format("- 2D capsule tilt, mu = {}: mu_eff = {:.4f}, {:+.2f} % from mu (target 1 %) -> {}\n", mu,
                             c->mu_eff, 100 * (c->mu_eff / mu - 1), std::abs(c->mu_eff / mu - 1) <= 0.01 ? "met" : "MISSED");
    struct Q {
        std::string model;
        double alpha, mu, reference;
    };
    for (const Q& q : {Q{"bumpy", 0.0, 0.5, 203}, Q{"superposed", 0.5, 0.5, 74}, Q{"superposed", 0.5, 0.3, NAN},
                       Q{"superposed", 0.9, 0.5, 13}, Q{"superposed", 0.9, 0.3, 18.5}})
        if (const Row* r = find_row(rows, 2, "tilt", q.model, q.alpha, q.mu))
            f += fmt::format("- 2D tilt {} mu = {}: friction error {:.1f} % measured, {:.1f} % predicted{} (target: "
                             "within 1 point) -> {}\n",
                             r->model.label(), q.mu, 100 * r->friction_error, 100 * r->friction_error_pred,
                             std::isnan(q.reference) ? std::string() : fmt::format(", reference figure ~{} %", q.reference),
                             std::abs(r->friction_error - r->friction_error_pred) <= 0.01 ? "met" : "MISSED");
    return f;
}

/// Key figures and the study's targets.
std::string headline_md(const std::vector<Row>& rows, const std::vector<SRow>& srows, const Study& st) {
    std::string f = "# Friction bumpiness: headline figures\n\n"
                    "Generated by `friction_study` (verification/friction/); every number below is from this run.\n"
                    "Friction error = mu_eff(model) / mu_eff(capsule, same dim, test, mu) - 1.\n\n"
                    "| dim | test | model | mu | theta_c [deg] | predicted [deg] | mu_eff | predicted | friction error | "
                    "predicted |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : rows)
        f += fmt::format("| {} | {} | {} | {} | {} | {} | {:.4f} | {:.4f} | {:+.1f} % | {:+.1f} % |\n", r.dim, r.test,
                         r.model.label(), r.mu, fmt_or_empty(r.theta_c / deg, "{:.3f}"),
                         fmt_or_empty(r.theta_pred / deg, "{:.3f}"), r.mu_eff, r.mu_eff_pred, 100 * r.friction_error,
                         100 * r.friction_error_pred);
    f += "\n### Targets\n\n";
    if (st.has_test("tilt")) f += tilt_targets(rows, st);
    // The 1-point target is stated for the 2D tilt test; the other tests are reported too.
    for (int dim : st.dims)
        for (const auto& test : st.tests) {
            double worst_fe = 0.0;
            std::string worst_fe_case;
            for (const auto& r : rows)
                if (!r.model.capsule() && r.dim == dim && r.test == test) {
                    const double e = 100 * std::abs(r.friction_error - r.friction_error_pred);
                    if (!(e <= worst_fe)) worst_fe = e, worst_fe_case = fmt::format("{} mu={}", r.model.label(), r.mu);
                }
            f += fmt::format("- {}D {} friction errors vs prediction: largest |diff| = {:.2f} points ({}) -> {}{}\n", dim,
                             test, worst_fe, worst_fe_case, worst_fe <= 1.0 ? "within 1 point" : "MORE than 1 point",
                             dim == 2 && test == "tilt" ? " (the target)" : "");
        }
    if (!srows.empty()) {
        f += "\n### Parallel rods pressed side by side (aligned, overlap 0.01 d)\n\n| dim | model | N | contacts | "
             "k_eff / k_n | predicted |\n|---|---|---|---|---|---|\n";
        for (const auto& s : srows)
            if (!s.staggered && s.overlap == 1e-2)
                f += fmt::format("| {} | {} | {} | {} | {:.2f} | {:.2f} |\n", s.dim, s.m.label(), s.r.N, s.r.n_contacts,
                                 s.r.k_eff / st.cfg.k_n, s.r.k_eff_pred / st.cfg.k_n);
    }
    return f;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Friction bumpiness study: tilt and drag tests, parallel-contact stiffness"};
    Study st;
    bool constant_normal = false;
    app.add_option("--out", st.out, "output directory");
    app.add_option("--jobs", st.jobs, "worker threads (cases run in parallel)");
    app.add_option("--dim", st.dims, "dimensions to run")->check(CLI::IsMember({2, 3}));
    app.add_option("--test", st.tests, "tests to run")->check(CLI::IsMember({"tilt", "drag"}));
    app.add_option("--mu", st.mus, "friction coefficients");
    app.add_option("--alpha", st.alphas, "run only these models (alpha: 0 bumpy, 1 capsule)");
    app.add_flag("--skip-stiffness", st.skip_stiffness, "do not run the parallel-contact stiffness table");
    app.add_flag("--constant-normal", constant_normal,
                 "diagnostic tilt variant: gravity g (tan theta, -1), constant normal load");
    app.add_option("--drag-speed", st.cfg.drag_speed, "drag anchor speed / sqrt(g d) per bump period s/d");
    app.add_option("--fine-rate", st.cfg.fine_rate, "tilt rate of the fine pass [rad/tau]");
    app.add_option("--steps-per-sqrt-contact", st.cfg.steps_per_sqrt_contact, "time step refinement");
    app.add_option("--steps-per-contact-each", st.cfg.steps_per_contact_each, "time step refinement");
    app.add_option("--restitution", st.cfg.e, "restitution e of the rods' material");
    app.add_option("--upper-length", st.cfg.upper_length, "upper rod length / d");
    CLI11_PARSE(app, argc, argv);
    st.cfg.tilt_constant_normal = constant_normal;

    const auto t_start = std::chrono::steady_clock::now();
    std::vector<Row> rows = make_rows(st);
    run_rows(rows, st.cfg, st.jobs);
    const std::vector<SRow> srows = st.skip_stiffness ? std::vector<SRow>{} : run_stiffness(st);
    // Each table written whole (a temporary file renamed over the old one).
    const std::filesystem::path out(st.out);
    std::filesystem::create_directories(out);
    rodem::write_file_atomic(out / "friction_bumpiness.csv", bumpiness_csv(rows));
    rodem::write_file_atomic(out / "friction_prediction_curve.csv", prediction_curve_csv(st));
    if (!st.skip_stiffness) rodem::write_file_atomic(out / "parallel_contact_stiffness.csv", stiffness_csv(srows, st.cfg));
    rodem::write_file_atomic(out / "friction_headline.md", headline_md(rows, srows, st));
    fmt::print("friction_study: {} cases in {:.1f} s; tables in {}/\n", rows.size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(), st.out);
    return 0;
}
