// SPDX-License-Identifier: MIT
// Hopper machinery: sources never insert overlapping rods and are deterministic; the
// sink removes and counts mass exactly; a run restarted from a checkpoint equals the uninterrupted
// one bit for bit (final state and time series); the ParaView files parse; bad [[source]] keys
// are `file:line: key: problem` errors (exit code 2 from the command line, nothing written).
#include <sys/wait.h>

#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "helpers.hpp"
#include "rodem/run/insert.hpp"
#include "rodem/io/vtk.hpp"
#include "rodem/run/run.hpp"
#include "rodem/solver.hpp"
#include "vtk_reader.hpp"

using namespace rodem;
using namespace rodem::test;
namespace fs = std::filesystem;

namespace {

/// Rods poured into a small funnel whose outlet opens at `open`; a sink 1 cm below it.
template <int D>
std::string funnel(double duration, double open, const std::string& output = "") {
    std::string t = simulation(D, duration, "gravity = " + vec(D, 0, -9.81) + "\nsink = -0.01\nsteps_per_contact = 15") +
                    "[output]\nstats_every = 0.005\noutlet_height = -0.002\n" + output + "\n" +
                    material("friction = 0.5", 0.3);
    const std::string lo = D == 3 ? "[-0.006, -0.006, 0.012]" : "[-0.006, 0.012]";
    const std::string hi = D == 3 ? "[0.006, 0.006, 0.02]" : "[0.006, 0.02]";
    t += "[[source]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 4\nspacing = 0.6e-3\nrate = 1500.0\nstop = 0.04\n"
         "seed = 7\nregion_min = " + lo + "\nregion_max = " + hi + "\nvelocity = " + vec(D, 0, -0.3) + "\n";
    auto seg = [&](double x0, double y0, double x1, double y1) {
        if (D == 2)
            return "[[wall]]\ntype = \"segment\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", " +
                   std::to_string(y0) + "], [" + std::to_string(x1) + ", " + std::to_string(y1) + "]]\n";
        // 3D: the 2D profile extruded along y between two side plates (a wedge hopper)
        return "[[wall]]\ntype = \"polygon\"\nmaterial = \"m\"\nvertices = [[" + std::to_string(x0) + ", -0.008, " +
               std::to_string(y0) + "], [" + std::to_string(x1) + ", -0.008, " + std::to_string(y1) + "], [" +
               std::to_string(x1) + ", 0.008, " + std::to_string(y1) + "], [" + std::to_string(x0) + ", 0.008, " +
               std::to_string(y0) + "]]\n";
    };
    t += seg(-0.004, 0.0, -0.009, 0.01) + seg(0.004, 0.0, 0.009, 0.01) + seg(-0.009, 0.01, -0.009, 0.025) +
         seg(0.009, 0.01, 0.009, 0.025);
    t += seg(-0.006, -0.0005, 0.006, -0.0005) + "remove_at = " + std::to_string(open) + "\n";
    if (D == 3)
        for (double y : {-0.008, 0.008})
            t += "[[wall]]\ntype = \"polygon\"\nmaterial = \"m\"\nvertices = [[-0.009, " + std::to_string(y) +
                 ", -0.001], [0.009, " + std::to_string(y) + ", -0.001], [0.009, " + std::to_string(y) +
                 ", 0.025], [-0.009, " + std::to_string(y) + ", 0.025]]\n";
    return t;
}

int cli(const std::string& args, std::string& err) {
    const fs::path log = fs::temp_directory_path() / "rodem_hopper_test.err";
    const int status = std::system((std::string(RODEM_EXE) + " " + args + " 2> " + log.string() + " > /dev/null").c_str());
    err = slurp(log);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(hopper)

BOOST_AUTO_TEST_CASE_TEMPLATE(insertion_never_overlaps, T, Dims) {
    constexpr int D = T::value;
    const Scene scene = load_scene_from_string(funnel<D>(0.05, 1.0), "f.toml");
    Solver<D> s(scene);
    SourceState st{Rng(scene.sources[0].seed)};
    long checked = 0;
    while (s.time() < 0.05) {
        s.step();
        const int before = s.bodies().n_bodies();
        pour(s, scene.sources[0], st);
        const auto& b = s.bodies();
        for (int i = before; i < b.n_bodies(); ++i)
            for (int k = b.first_sphere[i]; k < b.first_sphere[i + 1]; ++k) {
                for (int m = 0; m < b.first_sphere[i]; ++m)
                    BOOST_TEST((b.sphere_x[k] - b.sphere_x[m]).norm() >= b.sphere_r[k] + b.sphere_r[m]);
                for (const auto& w : s.walls()) {
                    typename Space<D>::Vec n;
                    if (w.active(s.time())) BOOST_TEST(w.overlap(b.sphere_x[k], b.sphere_r[k], n) <= 0.0);
                }
                ++checked;
            }
    }
    BOOST_TEST(st.inserted + st.dropped == scene.sources[0].total());
    BOOST_TEST(st.inserted > 30);
    BOOST_TEST(checked == 4 * st.inserted);
    // The same seed pours the same rods.
    Solver<D> s2(scene);
    SourceState st2{Rng(scene.sources[0].seed)};
    while (s2.time() < 0.05) s2.step(), pour(s2, scene.sources[0], st2);
    BOOST_REQUIRE(s2.bodies().n_bodies() == s.bodies().n_bodies());
    for (int i = 0; i < s.bodies().n_bodies(); ++i) BOOST_TEST((s2.bodies().x[i] - s.bodies().x[i]).norm() == 0.0);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(capsules_pour_without_overlaps, T, Dims) {
    constexpr int D = T::value;
    // The funnel's source pouring spherocylinders (core 2.4 mm, diameter 1 mm). A capsule is
    // one sphere of the body list with a core: the insertion test must take both cores' lengths,
    // so that no new capsule's core comes within a diameter of another's, and no new surface
    // reaches a wall. Then the bed they form keeps shallow overlaps.
    std::string text = funnel<D>(0.08, 1.0);
    const std::string rod = "spheres = 4\nspacing = 0.6e-3\n";
    text.replace(text.find(rod), rod.size(), "model = \"spherocylinder\"\nlength = 2.4e-3\n");
    const Scene scene = load_scene_from_string(text, "f.toml");
    Solver<D> s(scene);
    using Vec = typename Space<D>::Vec;
    SourceState st{Rng(scene.sources[0].seed)};
    auto core = [&](int k, Vec& p0, Vec& u) {
        const auto& b = s.bodies();
        const double h = b.sphere_half_length[k];
        p0 = b.sphere_x[k] - h * b.a[b.sphere_body[k]], u = 2.0 * h * b.a[b.sphere_body[k]];
    };
    double closest = 1e300, deepest = 0.0;
    long overlapping = 0, in_walls = 0;  // new capsules that overlap a body, or a wall
    while (s.time() < 0.08) {
        s.step();
        const int before = s.bodies().n_bodies();
        pour(s, scene.sources[0], st);
        const auto& b = s.bodies();
        for (int k = before; k < b.n_bodies(); ++k) {
            BOOST_TEST_REQUIRE(b.sphere_half_length[k] == 1.2e-3);
            Vec p0, u, q0, v;
            core(k, p0, u);
            for (int m = 0; m < k; ++m) {
                core(m, q0, v);
                const double gap = std::sqrt(geometry::segment_distance2(p0, u, q0, v)) - b.sphere_r[k] - b.sphere_r[m];
                closest = std::min(closest, gap);
                overlapping += gap < 0.0;
            }
            for (const auto& w : s.walls()) in_walls += w.active(s.time()) && w.core_overlap(p0, u, b.sphere_r[k]) > 0.0;
        }
        if (s.steps() % 20 != 0) continue;  // (the bed's overlaps change slowly: a sample suffices)
        for (const auto& p : s.neighbors().pairs) {
            Vec p0, u, q0, v;
            core(p.i, p0, u), core(p.j, q0, v);
            deepest = std::max(deepest, 1e-3 - std::sqrt(geometry::segment_distance2(p0, u, q0, v)));
        }
    }
    BOOST_TEST(st.inserted + st.dropped == scene.sources[0].total());
    BOOST_TEST(st.inserted > 30);
    BOOST_TEST(overlapping == 0);
    BOOST_TEST(in_walls == 0);
    BOOST_TEST(closest < 0.5e-3);  // the pour is dense enough to test the lengths
    BOOST_TEST(deepest < 0.05e-3);  // 5 % of the diameter
}

BOOST_AUTO_TEST_CASE_TEMPLATE(pouring_lists_new_rods_without_rebuilds, T, Dims) {
    constexpr int D = T::value;
    // The funnel's pour, once with each new rod's contacts listed on their own and once with a
    // full rebuild after every insertion: the lists stay current through an insertion, and the
    // motion is the same (the two differ in the order forces are summed, so by round-off grown
    // over the run, not by a missed contact).
    const Scene scene = load_scene_from_string(funnel<D>(0.05, 1.0), "f.toml");
    Solver<D> a(scene), b(scene);
    b.incremental_insertion = false;
    SourceState sa{Rng(scene.sources[0].seed)}, sb{Rng(scene.sources[0].seed)};
    const long builds0 = a.neighbors().n_builds;
    int kept = 0, pours = 0;
    while (a.time() < 0.05) {
        a.step(), b.step();
        const bool listed = !a.neighbors().stale(a.bodies());
        if (pour(a, scene.sources[0], sa) > 0) {
            ++pours;
            kept += listed && !a.neighbors().stale(a.bodies());
        }
        if (pour(b, scene.sources[0], sb) > 0) BOOST_TEST(b.neighbors().stale(b.bodies()));
    }
    BOOST_TEST_REQUIRE(sa.inserted == sb.inserted);
    BOOST_TEST(sa.inserted > 30);
    BOOST_TEST(kept == pours);  // every pour into current lists left them current
    BOOST_TEST(a.neighbors().n_builds < b.neighbors().n_builds);
    BOOST_TEST(b.neighbors().n_builds - builds0 >= sb.inserted);
    double dx = 0.0, v_max = 0.0;
    for (int i = 0; i < a.bodies().n_bodies(); ++i) {
        dx = std::max(dx, (a.bodies().x[i] - b.bodies().x[i]).norm());
        v_max = std::max(v_max, b.bodies().v[i].norm());
    }
    BOOST_TEST(v_max > 0.1);
    BOOST_TEST(dx < 1e-9);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(insertion_test_agrees_with_a_full_scan, T, Dims) {
    constexpr int D = T::value;
    // overlaps_anything answers from the last build's cell grid: for points all over the funnel
    // it must say what testing every sphere and wall says.
    const Scene scene = load_scene_from_string(funnel<D>(0.03, 1.0), "f.toml");
    Solver<D> s(scene);
    SourceState st{Rng(scene.sources[0].seed)};
    while (s.time() < 0.03) s.step(), pour(s, scene.sources[0], st);
    BOOST_TEST_REQUIRE(st.inserted > 20);
    Rng rng(11);
    int hits = 0;
    const double r = 0.5e-3, gap = 0.1e-3;
    for (int q = 0; q < 3000; ++q) {
        typename Space<D>::Vec x;
        for (int a = 0; a < D; ++a) x[a] = a == D - 1 ? rng.uniform(-0.001, 0.02) : rng.uniform(-0.009, 0.009);
        bool brute = false;
        const auto& b = s.bodies();
        for (int k = 0; k < b.n_spheres() && !brute; ++k)
            brute = (b.sphere_x[k] - x).norm() < r + gap + b.sphere_r[k];
        for (const auto& w : s.walls()) {
            typename Space<D>::Vec n;
            brute = brute || (w.active(s.time()) && w.overlap(x, r, n) > -gap);
        }
        const bool fast = s.overlaps_anything(x, r, gap);
        BOOST_TEST(fast == brute);
        hits += fast;
    }
    BOOST_TEST(hits > 300);
    BOOST_TEST(hits < 2700);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(bulk_pour_drops_only_the_rods_that_fail, T, Dims) {
    constexpr int D = T::value;
    // 200 spheres of 1 mm due at once (the first pour is the source's last chance), one try
    // each, in a box of 4 mm a side: random sequential addition places the first few, then
    // fails more and more often. Every rod gets its try: a failure drops that rod only (the
    // first failure comes after a handful of rods, so the count below tells them apart).
    const std::string box_lo = D == 3 ? "[0.0, 0.0, 0.0]" : "[0.0, 0.0]";
    const std::string box_hi = D == 3 ? "[0.004, 0.004, 0.004]" : "[0.004, 0.004]";
    const std::string text = simulation(D, 2e-6, "time_step = 1e-6") + material() +
                             "[[source]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nrate = 2.0e8\nstop = 1e-6\n"
                             "seed = 3\nmax_tries = 1\nregion_min = " + box_lo + "\nregion_max = " + box_hi + "\n";
    const Scene scene = load_scene_from_string(text, "bulk.toml");
    Solver<D> s(scene);
    SourceState st{Rng(scene.sources[0].seed)};
    pour(s, scene.sources[0], st);
    BOOST_TEST(st.inserted + st.dropped == 200);
    BOOST_TEST(st.dropped > 0);
    BOOST_TEST(st.inserted >= (D == 3 ? 20 : 8));
    const auto& b = s.bodies();
    for (int i = 0; i < b.n_spheres(); ++i)
        for (int k = i + 1; k < b.n_spheres(); ++k) BOOST_TEST((b.sphere_x[i] - b.sphere_x[k]).norm() >= 1e-3);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(sink_counts_mass, T, Dims) {
    constexpr int D = T::value;
    const Scene scene = load_scene_from_string(funnel<D>(0.12, 0.045), "f.toml");
    const fs::path out = fs::temp_directory_path() / ("rodem_hopper_sink_" + std::to_string(D));
    fs::remove_all(out);
    const RunReport rep = run(scene, {out.string(), true, ""});
    const auto& r = scene.sources[0].rod;
    const double m_rod = rod_mass_properties<D>(r.shape(), 2500.0, r.diameter,
                                                MassModel::union_)
                             .mass;
    BOOST_TEST(rep.discharged_count >= 5);
    // Every inserted rod is either still in the system or counted as discharged.
    BOOST_TEST(rep.discharged_count + rep.n_bodies == rep.inserted);
    BOOST_TEST(rep.discharged_mass == rep.discharged_count * m_rod, boost::test_tools::tolerance(1e-12));
    // discharge.csv: its columns, and its last row agrees with the report.
    std::ifstream in(out / "discharge.csv");
    std::string line, last;
    std::getline(in, line);
    BOOST_TEST(line == "t,discharged_mass,discharged_count,in_hopper_count,flow_rate");
    while (std::getline(in, line)) last = line;
    BOOST_TEST(last.find("," + std::to_string(rep.discharged_count) + ",") != std::string::npos);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(restart_equals_uninterrupted, T, Dims) {
    constexpr int D = T::value;
    const Scene scene = load_scene_from_string(
        funnel<D>(0.1, 0.045, "checkpoint_every = 0.02\nvtk_every = 0.02\nsnapshots = [0.02, 0.07]"), "f.toml");
    const fs::path a = fs::temp_directory_path() / ("rodem_hopper_a_" + std::to_string(D));
    const fs::path b = fs::temp_directory_path() / ("rodem_hopper_b_" + std::to_string(D));
    fs::remove_all(a), fs::remove_all(b);
    run(scene, {a.string(), true, ""});
    std::vector<fs::path> cks;
    for (const auto& e : fs::directory_iterator(a / "checkpoints")) cks.push_back(e.path());
    std::sort(cks.begin(), cks.end());
    BOOST_REQUIRE(cks.size() >= 4u);  // t = 0.02, 0.04, ...: names sort by time
    BOOST_TEST(cks[0].filename().string() < cks[1].filename().string());
    // Resume at 0.02, while the source pours (bodies added since the last neighbour build are
    // in no block yet) and before the outlet opens.
    const RunReport rep = run(scene, {b.string(), true, cks[0].string()});
    BOOST_TEST(rep.discharged_count > 0);
    for (const char* f : {"final_state.csv", "discharge.csv", "orientation.csv", "rods.pvd"})
        BOOST_TEST(slurp(a / f) == slurp(b / f), f);
    BOOST_TEST(slurp(a / "vtk/frame_000003.vtp") == slurp(b / "vtk/frame_000003.vtp"));
    BOOST_TEST(slurp(a / "snapshots/rods_t0.070.csv") == slurp(b / "snapshots/rods_t0.070.csv"));
    // No duplicated or lost rows: times strictly increase in steps of stats_every.
    std::ifstream in(b / "discharge.csv");
    std::string line;
    std::getline(in, line);
    int rows = 0, rows_a = 0;
    {
        std::ifstream ina(a / "discharge.csv");
        for (std::string l; std::getline(ina, l);) ++rows_a;
    }
    double prev = -1.0;
    while (std::getline(in, line)) {
        const double t = std::stod(line);
        BOOST_TEST(t > prev);
        prev = t, ++rows;
    }
    BOOST_TEST(rows == rows_a - 1);  // the header
    BOOST_TEST(rows >= 16);          // t = 0, 0.005, ..., about 0.08
}

BOOST_AUTO_TEST_CASE_TEMPLATE(vtk_files_parse, T, Dims) {
    constexpr int D = T::value;
    const Scene scene = load_scene_from_string(funnel<D>(0.03, 1.0, "vtk_every = 0.01"), "f.toml");
    const fs::path out = fs::temp_directory_path() / ("rodem_hopper_vtk_" + std::to_string(D));
    fs::remove_all(out);
    const RunReport rep = run(scene, {out.string(), true, ""});
    // The .pvd names every frame, and each exists.
    const std::string pvd = slurp(out / "rods.pvd");
    const std::regex ds("<DataSet timestep=\"([^\"]+)\"[^>]*file=\"([^\"]+)\"");
    int frames = 0;
    for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), ds); it != std::sregex_iterator(); ++it, ++frames)
        BOOST_TEST(fs::exists(out / (*it)[2].str()));
    BOOST_TEST(frames == 8);  // t = 0, 0.01, 0.02 and the end (0.03), each rods and walls
    BOOST_TEST(pvd.find("part=\"1\" file=\"vtk/walls_000003.vtp\"") != std::string::npos);
    // The last frame: the declared counts match the decoded arrays.
    const VtpFile vtp{slurp(out / "vtk/frame_000003.vtp")};
    const long n_points = vtp.count("NumberOfPoints"), n_lines = vtp.count("NumberOfLines");
    BOOST_TEST(n_points == 4 * n_lines);  // rods of 4 spheres
    BOOST_TEST(n_lines <= rep.n_bodies);   // the frame is at most a few steps before the end
    BOOST_TEST(n_lines >= rep.n_bodies - 3);
    const auto radius = vtp.array("radius");
    BOOST_TEST(radius.size() == static_cast<std::size_t>(n_points));
    for (double r : radius) BOOST_TEST(r == 0.5e-3f);
    BOOST_TEST(vtp.array("body_id").size() == static_cast<std::size_t>(n_points));
    BOOST_TEST(vtp.array("body_id", "<CellData").size() == static_cast<std::size_t>(n_points + n_lines));
    for (const char* v : {"axis", "velocity", "angular_velocity", "Points"})
        BOOST_TEST(vtp.array(v).size() == static_cast<std::size_t>(3 * n_points));
    const auto axis = vtp.array("axis");
    for (std::size_t k = 0; k < axis.size(); k += 3)
        BOOST_TEST(std::hypot(axis[k], axis[k + 1], axis[k + 2]) == 1.0, boost::test_tools::tolerance(1e-6));
    BOOST_TEST(vtp.array("connectivity", "<Lines").size() == static_cast<std::size_t>(2 * n_lines));
    BOOST_TEST(vtp.text.find("</VTKFile>") != std::string::npos);
}

BOOST_AUTO_TEST_CASE_TEMPLATE(walls_frames_hold_the_acting_walls, T, Dims) {
    constexpr int D = T::value;
    const Scene scene = load_scene_from_string(funnel<D>(0.03, 1.0, "vtk_every = 0.01"), "f.toml");
    Solver<D> solver(scene);
    const auto& walls = solver.walls();
    const VtpFile all{walls_vtp_text(walls, 0.0, 0.1)};
    const long cells = all.count("NumberOfLines") + all.count("NumberOfPolys");
    BOOST_TEST(cells == static_cast<long>(walls.size()));
    BOOST_TEST(all.array("wall_id").size() == walls.size());
    // Past every wall's removal time only the walls that stay are drawn.
    long staying = 0;
    for (const auto& w : walls) staying += w.active(1e9);
    const VtpFile late{walls_vtp_text(walls, 1e9, 0.1)};
    BOOST_TEST(late.count("NumberOfLines") + late.count("NumberOfPolys") == staying);
    BOOST_TEST(walls_frame_name("vtk/frame_000003.vtp") == "vtk/walls_000003.vtp");
}

BOOST_AUTO_TEST_CASE(bad_source_keys) {
    const std::string good = funnel<2>(0.05, 1.0);
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"rate = 1500.0", "rate = -3.0"}, {"stop = 0.04", "stop = 0.0"}, {"seed = 7", "seed = 7\ncolour = 3"},
        {"region_max = [0.006, 0.02]", "region_max = [0.006, 0.002]"}, {"region_max = [0.006, 0.02]", "region_max = [0.006]"},
        {"spacing = 0.6e-3", "spacing = 2e-3"}};
    const std::vector<std::string> expect = {
        "source[0].rate: must be > 0", "source[0].stop: must be > 0", "source[0].colour: unknown key",
        "source[0].region_max: component 1 is below", "source[0].region_max: expected 2 components",
        "source[0].spacing: s = 0.002 > d = 0.001"};
    for (std::size_t k = 0; k < cases.size(); ++k) {
        std::string text = good;
        text.replace(text.find(cases[k].first), cases[k].first.size(), cases[k].second);
        try {
            load_scene_from_string(text, "bad.toml");
            BOOST_ERROR("accepted: " + cases[k].second);
        } catch (const SceneError& e) {
            const std::string msg = e.what();
            BOOST_TEST(std::regex_search(msg, std::regex("^bad\\.toml:\\d+: ")), msg);
            BOOST_TEST(msg.find(expect[k]) != std::string::npos, msg);
        }
    }
    // The command line: exit code 2, one line, nothing written.
    const fs::path out = fs::temp_directory_path() / "rodem_hopper_bad";
    fs::remove_all(out);
    std::string err;
    BOOST_TEST(cli("run " RODEM_SOURCE_DIR "/data/hopper_2d.toml --out " + out.string() + " --set source.0.max_angle=120", err) == 2);
    // (A key given by --set has no line in the file: the override is named instead.)
    BOOST_TEST(err.find("--set source.0.max_angle=120: source[0].max_angle: must be in [0, 90]") == 0u, err);
    BOOST_TEST(std::count(err.begin(), err.end(), '\n') == 1);
    BOOST_TEST(!fs::exists(out));
    BOOST_TEST(cli("run " RODEM_SOURCE_DIR "/data/hopper_2d.toml --out " + out.string() + " --restart /nonexistent.ckpt", err) == 2);
    BOOST_TEST(!fs::exists(out));
}

BOOST_AUTO_TEST_SUITE_END()
