// SPDX-License-Identifier: MIT
// Checkpoints that verify themselves, and the restart contract: every byte of a real checkpoint
// flipped, and every truncation, is refused as bad input (SceneError), never a crash or a run
// that goes on; a payload changed and sealed again (a hand-made file) is refused or runs; the
// scene may change only what a restart allows; bodies.csv continues byte for byte.
#include <sys/wait.h>

#include <boost/test/unit_test.hpp>
#include <filesystem>
#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cerrno>
#include <system_error>

#include "helpers.hpp"
#include "rodem/io/checkpoint.hpp"
#include "rodem/io/output.hpp"
#include "rodem/run/run.hpp"

using namespace rodem;
using namespace rodem::test;
namespace fs = std::filesystem;

namespace {

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

/// Two frictional rods dropped on a floor, with every output on; a checkpoint at 2 ms of 4 ms.
std::string scene_text(double duration = 0.004, const std::string& extra_material = "friction = 0.5") {
    std::string t = simulation(3, duration, "gravity = [0.0, 0.0, -9.81]") +
                    "[output]\nevery = 20\ncheckpoint_every = 0.002\nvtk_every = 0.001\nstats_every = 0.001\n" +
                    material(extra_material);
    for (int k = 0; k < 2; ++k)
        t += "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 3\nspacing = 0.5e-3\nposition = " +
             vec(3, 0.3e-3 * k, 0.55e-3 + 1.2e-3 * k) + "\naxis = " + vec(3, 1.0, 0.2 * k) + "\n";
    return t + floor_wall(3);
}

fs::path fresh_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / name;
    fs::remove_all(d);
    return d;
}

/// The checkpoint of a complete run of scene_text() into `dir`.
fs::path first_checkpoint(const fs::path& dir, const std::string& text = scene_text()) {
    run(load_scene_from_string(text, "ck.toml"), {dir.string(), true, ""});
    std::vector<fs::path> cks;
    for (const auto& e : fs::directory_iterator(dir / "checkpoints")) cks.push_back(e.path());
    std::sort(cks.begin(), cks.end());
    BOOST_REQUIRE(!cks.empty());
    return cks.front();
}

/// What a restart from the file `ck` gives: 2 refused (SceneError), 1 stopped on a guard, 0 ran.
int restart_from(const std::string& bytes, const fs::path& dir, const Scene& scene) {
    const fs::path ck = dir / "checkpoints" / "probe.ckpt";  // (bodies.csv continues the one in dir)
    spit(ck, bytes);
    try {
        run(scene, {(dir / "out").string(), true, ck.string()});
    } catch (const SceneError&) {
        return 2;
    } catch (const SimulationError&) {
        return 1;
    }
    return 0;
}

}  // namespace

BOOST_AUTO_TEST_SUITE(checkpoint)

BOOST_AUTO_TEST_CASE(every_flipped_byte_and_truncation_is_refused) {
    const fs::path dir = fresh_dir("rodem_ck_flip");
    const std::string good = slurp(first_checkpoint(dir));
    const Scene scene = load_scene_from_string(scene_text(), "ck.toml");
    BOOST_TEST_REQUIRE(restart_from(good, dir, scene) == 0);
    long refused = 0, other = 0;
    for (std::size_t k = 0; k < good.size(); ++k) {
        std::string bad = good;
        bad[k] = static_cast<char>(bad[k] ^ 0x5a);
        (restart_from(bad, dir, scene) == 2 ? refused : other)++;
    }
    for (std::size_t n = 0; n < good.size(); n += 7) (restart_from(good.substr(0, n), dir, scene) == 2 ? refused : other)++;
    BOOST_TEST(other == 0);
    BOOST_TEST(refused > 0);
}

BOOST_AUTO_TEST_CASE(resealed_changes_are_refused_or_run) {
    // A payload changed and sealed again passes the checksums: the bounds checks must then
    // refuse it, or the run go on without fault (sanitizers watch the builds that have them).
    const fs::path dir = fresh_dir("rodem_ck_reseal");
    const std::string good = slurp(first_checkpoint(dir));
    const std::string payload = unseal_checkpoint(good, 3, "ck");
    const Scene scene = load_scene_from_string(scene_text(0.0025), "ck.toml");
    long runs = 0, refused = 0;
    for (std::size_t k = 0; k < payload.size(); k += 3) {
        std::string p = payload;
        p[k] = static_cast<char>(p[k] ^ 0xff);
        const int rc = restart_from(seal_checkpoint(3, p), dir, scene);
        (rc == 2 ? refused : runs)++;
    }
    BOOST_TEST(refused > 0);
    BOOST_TEST_MESSAGE(runs << " changed states ran, " << refused << " refused");
}

BOOST_AUTO_TEST_CASE(other_formats_and_files_are_refused) {
    const fs::path dir = fresh_dir("rodem_ck_formats");
    fs::create_directories(dir);
    const Scene scene = load_scene_from_string(scene_text(), "ck.toml");
    auto message = [&](const std::string& bytes) {
        spit(dir / "x.ckpt", bytes);
        try {
            run(scene, {(dir / "out").string(), true, (dir / "x.ckpt").string()});
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    BOOST_TEST(message("RODEMCK1" + std::string(100, '\0')).find("older format") != std::string::npos);
    BOOST_TEST(message("").find("not a rodem checkpoint") != std::string::npos);
    BOOST_TEST(message(seal_checkpoint(2, "x")).find("2D") != std::string::npos);
    BOOST_TEST(message(seal_checkpoint(3, "x")).find("corrupt") != std::string::npos);
    // A checkpoint of the previous format, sealed whole: refused by its version, before its content.
    std::string older = seal_checkpoint(3, "x");
    const std::uint32_t previous = checkpoint_format - 1;
    std::memcpy(older.data() + 8, &previous, 4);
    const std::uint32_t header_crc = crc32_of(std::string_view(older).substr(0, 28));
    std::memcpy(older.data() + 28, &header_crc, 4);
    BOOST_TEST(message(older).find(fmt::format("checkpoint format {} is not the format {}", previous, checkpoint_format)) !=
               std::string::npos);
    BOOST_TEST(message(seal_checkpoint(3, "x")).find((dir / "x.ckpt").string() + ": ") == 0u);
    try {
        run(scene, {(dir / "out").string(), true, dir.string()});
        BOOST_FAIL("a directory as checkpoint was accepted");
    } catch (const SceneError& e) {
        BOOST_TEST(std::string(e.what()).find("not a regular file") != std::string::npos);
    }
    BOOST_TEST(!fs::exists(dir / "out"));
}

BOOST_AUTO_TEST_CASE(restart_refuses_a_changed_scene_and_a_past_checkpoint) {
    const fs::path dir = fresh_dir("rodem_ck_contract");
    const fs::path ck = first_checkpoint(dir);
    auto refusal = [&](const std::string& text) {
        try {
            run(load_scene_from_string(text, "ck.toml"), {(dir / "again").string(), true, ck.string()});
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string changed = refusal(scene_text(0.004, "friction = 0.3"));
    BOOST_TEST(changed.find("material[0].friction") != std::string::npos);
    BOOST_TEST(changed.find("rod[") == std::string::npos);
    std::string gravity = scene_text();
    gravity.replace(gravity.find("-9.81"), 5, "-5.0");
    BOOST_TEST(refusal(gravity).find("simulation.gravity") != std::string::npos);
    BOOST_TEST(refusal(scene_text(0.0015)).find("at or past the end") != std::string::npos);
    BOOST_TEST(!fs::exists(dir / "again"));
    // Output keys and the duration may change.
    std::string outputs = scene_text(0.005);
    outputs.replace(outputs.find("vtk_every = 0.001"), 17, "vtk_every = 0.0005");
    BOOST_TEST(refusal(outputs).empty());
}

BOOST_AUTO_TEST_CASE(restart_continues_every_series_byte_for_byte) {
    const fs::path a = fresh_dir("rodem_ck_series_a"), b = fresh_dir("rodem_ck_series_b");
    const fs::path ck = first_checkpoint(a);
    run(load_scene_from_string(scene_text(), "ck.toml"), {b.string(), true, ck.string()});
    for (const char* f : {"bodies.csv", "final_state.csv", "discharge.csv", "orientation.csv", "rods.pvd", "walls.csv",
                          "vtk/frame_000004.vtp", "checkpoints/t_0000.004000.ckpt"})
        BOOST_TEST(slurp(a / f) == slurp(b / f), f);
    BOOST_TEST(slurp(a / "bodies.csv").size() > 1000u);
    for (const auto& e : fs::recursive_directory_iterator(b)) BOOST_TEST(e.path().string().find(".tmp") == std::string::npos);
    BOOST_TEST(!fs::exists(b / "bodies.csv.partial"));
}

BOOST_AUTO_TEST_CASE(checkpoints_are_named_by_the_time_asked_for) {
    // dt = 3 us: the step nearest 0.01 s is 3333, at 0.009999 s.
    const fs::path dir = fresh_dir("rodem_ck_names");
    const std::string text = simulation(3, 0.021, "time_step = 3e-6\ngravity = [0.0, 0.0, -9.81]") +
                             "[output]\ncheckpoint_every = 0.01\n" +
                             "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 1e3\nrestitution = 0.5\n" +
                             "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = [0, 0, 0.6e-3]\n" + floor_wall(3);
    run(load_scene_from_string(text, "ck.toml"), {dir.string(), true, ""});
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir / "checkpoints")) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    BOOST_TEST(names == (std::vector<std::string>{"t_0000.010000.ckpt", "t_0000.020000.ckpt"}), fmt::format("{}", fmt::join(names, " ")));
}

BOOST_AUTO_TEST_CASE(a_failed_write_gives_the_reason_and_leaves_no_temporary) {
    const fs::path dir = fresh_dir("rodem_ck_failed_write");
    fs::create_directories(dir / "target");
    auto reason = [](const fs::path& target) {
        try {
            write_file_atomic(target, "text");
        } catch (const std::system_error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    const std::string onto_dir = reason(dir / "target");
    BOOST_TEST(onto_dir.find("cannot write " + (dir / "target").string() + ": ") == 0u, onto_dir);
    BOOST_TEST(onto_dir.find(std::strerror(EISDIR)) != std::string::npos, onto_dir);
    const std::string missing = reason(dir / "none" / "f.csv");
    BOOST_TEST(missing.find(std::strerror(ENOENT)) != std::string::npos, missing);
    for (const auto& e : fs::recursive_directory_iterator(dir)) BOOST_TEST(e.path().string().find(".tmp") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(output_directory_of_another_run) {
    const fs::path dir = fresh_dir("rodem_ck_outdir");
    const Scene scene = load_scene_from_string(scene_text(0.001), "ck.toml");
    run(scene, {dir.string(), true, ""});
    spit(dir / "bodies.csv.tmp.12345", "half a row");  // what a killed run leaves
    spit(dir / "notes.txt", "mine");
    BOOST_CHECK_THROW(run(scene, {dir.string(), true, ""}), SceneError);
    RunOptions o{dir.string(), true, ""};
    o.overwrite = true;
    run(scene, o);
    BOOST_TEST(!fs::exists(dir / "bodies.csv.tmp.12345"));
    BOOST_TEST(fs::exists(dir / "notes.txt"));  // not this program's: kept
    BOOST_TEST(fs::exists(dir / "bodies.csv"));
}

BOOST_AUTO_TEST_SUITE_END()
