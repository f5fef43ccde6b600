// SPDX-License-Identifier: MIT
// The command line end to end: a good scene writes its three files; a bad one exits with 2, one
// line on stderr, and writes nothing.
#include <sys/wait.h>

#include <boost/test/unit_test.hpp>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <algorithm>

#include "helpers.hpp"

namespace fs = std::filesystem;

namespace {
int run(const std::string& args, std::string& err) {
    const fs::path log = fs::temp_directory_path() / "rodem_cli_test.err";
    const int status = std::system((std::string(RODEM_EXE) + " " + args + " 2> " + log.string() + " > /dev/null").c_str());
    err = rodem::test::slurp(log);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

BOOST_AUTO_TEST_SUITE(cli)

BOOST_AUTO_TEST_CASE(good_scene_writes_outputs) {
    const fs::path out = fs::temp_directory_path() / "rodem_cli_good";
    fs::remove_all(out);
    std::string err;
    BOOST_TEST(run("run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string(), err) == 0);
    for (const char* f : {"final_state.csv", "bodies.csv", "summary.json"}) BOOST_TEST(fs::exists(out / f));
    std::ifstream in(out / "final_state.csv");
    std::string header;
    std::getline(in, header);
    BOOST_TEST(header == "id,x,y,z,vx,vy,vz,wx,wy,wz,ax,ay,az");
    for (const auto& e : fs::directory_iterator(out)) BOOST_TEST(e.path().string().find(".tmp") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(bad_scene_exits_2_and_writes_nothing) {
    const fs::path out = fs::temp_directory_path() / "rodem_cli_bad";
    fs::remove_all(out);
    std::string err;
    const int rc = run("run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string() +
                           " --set material.0.restitution=1.5",
                       err);
    BOOST_TEST(rc == 2);
    // (A key given by --set has no line in the file: the override is named instead.)
    BOOST_TEST(err.find("--set material.0.restitution=1.5: material[0].restitution: must be in (0, 1]") == 0u, err);
    BOOST_TEST(std::count(err.begin(), err.end(), '\n') == 1);
    BOOST_TEST(!fs::exists(out));
    BOOST_TEST(run("run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string() +
                       " --set simulation.time_step=1e-4",
                   err) == 2);
    BOOST_TEST(err.find("simulation.time_step") != std::string::npos);
    BOOST_TEST(!fs::exists(out));
    BOOST_TEST(run("run /nonexistent.toml", err) == 2);
}

BOOST_AUTO_TEST_CASE(guard_abort_reports_and_keeps_the_state) {
    // A time step far above the limit, forced: a guard (speed or overlap) stops the run, names the body,
    // time and step, and leaves the offending state as a checkpoint. (The rod starts half a
    // millimetre up, so it lands after step 1: what stops step 1 is refused as bad input.)
    const fs::path out = fs::temp_directory_path() / "rodem_cli_guard";
    fs::remove_all(out);
    std::string err;
    const int rc = run("run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string() +
                           " --allow-unstable --set simulation.time_step=1e-4 --set simulation.duration=1e-3"
                           " --set 'rod.0.position=[0, 0, 0.0045]'",
                       err);
    BOOST_TEST(rc == 1);
    BOOST_TEST(err.find("body 0 at t = ") != std::string::npos);
    BOOST_TEST(err.find("exceeds") != std::string::npos);  // speed or overlap bound
    bool found = false;
    if (fs::exists(out / "checkpoints"))
        for (const auto& e : fs::directory_iterator(out / "checkpoints"))
            found = found || e.path().filename().string().rfind("abort_t_", 0) == 0;
    BOOST_TEST(found);
}

BOOST_AUTO_TEST_CASE(command_line_values_and_paths) {
    const std::string scene = RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml";
    const fs::path out = fs::temp_directory_path() / "rodem_cli_paths";
    fs::remove_all(out);
    std::string err;
    auto one_line = [&](const char* starts) {
        BOOST_TEST(std::count(err.begin(), err.end(), '\n') == 1, err);
        BOOST_TEST(err.find(starts) == 0u, err);
    };
    BOOST_TEST(run("--version", err) == 0);
    BOOST_TEST(run("run " + scene + " --scale nan --out " + out.string(), err) == 2);
    one_line("--scale: ");
    BOOST_TEST(run("run " + scene + " --threads 0 --out " + out.string(), err) == 2);
    one_line("--threads: ");
    BOOST_TEST(run("run " + scene + " --out ''", err) == 2);
    one_line("--out: ");
    BOOST_TEST(run("run " + scene + " --set simulation.duration=-1 --out " + out.string(), err) == 2);
    one_line("--set simulation.duration=-1: simulation.duration: ");
    BOOST_TEST(run("run " + scene + " --set simulation.duration=abc --out " + out.string(), err) == 2);
    one_line("--set simulation.duration=abc: ");
    BOOST_TEST(run("run " RODEM_SOURCE_DIR "/data --out " + out.string(), err) == 2);
    one_line(RODEM_SOURCE_DIR "/data: not a regular file");
    BOOST_TEST(run("run /dev/zero --out " + out.string(), err) == 2);
    one_line("/dev/zero: ");
    BOOST_TEST(run("run " + scene + " --out " + scene, err) == 2);
    one_line((scene + ": not a directory").c_str());
    BOOST_TEST(run("run " + scene + " --restart " RODEM_SOURCE_DIR "/data --out " + out.string(), err) == 2);
    one_line(RODEM_SOURCE_DIR "/data: not a regular file");
    BOOST_TEST(!fs::exists(out));
    // steps_per_contact is reported at its own line.
    const fs::path spc = fs::temp_directory_path() / "rodem_cli_spc.toml";
    std::ofstream(spc) << "[simulation]\ndimension = 3\nduration = 0.01\n\nsteps_per_contact = 1\n"
                          "[[material]]\nname = \"m\"\ndensity = 2500.0\nstiffness = 1e3\nrestitution = 0.5\n"
                          "[[rod]]\nmaterial = \"m\"\ndiameter = 1e-3\nspheres = 1\nposition = [0, 0, 1e-3]\n"
                          "[[wall]]\ntype = \"plane\"\nmaterial = \"m\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n";
    BOOST_TEST(run("check " + spc.string(), err) == 2);
    one_line((spc.string() + ":5: simulation.steps_per_contact: ").c_str());
}

BOOST_AUTO_TEST_CASE(check_refuses_what_run_refuses) {
    std::string err;
    BOOST_TEST(run("check " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --set simulation.time_step=1e-4", err) == 2);
    BOOST_TEST(err.find("simulation.time_step") != std::string::npos, err);
    BOOST_TEST(run("check " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --set simulation.duration=1e6", err) == 2);
    BOOST_TEST(err.find("simulation.duration") != std::string::npos, err);
    BOOST_TEST(run("check " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --set simulation.duration=1e6 --force", err) == 0);
}

BOOST_AUTO_TEST_CASE(readme_quick_start_runs_as_written) {
    // The README's Quick start from an empty working directory: its scene with the four side walls
    // it describes, then the commands of its block, build/rodem being this build's.
    const std::string readme = rodem::test::slurp(RODEM_SOURCE_DIR "/README.md");
    const auto quick = readme.find("## Quick start");
    BOOST_REQUIRE(quick != std::string::npos);
    const auto toml_at = readme.find("```toml\n", quick) + 8;
    std::string scene = readme.substr(toml_at, readme.find("```", toml_at) - toml_at);
    BOOST_REQUIRE(readme.find("`point = [-0.005, 0, 0]`, `normal = [1, 0, 0]`", toml_at) != std::string::npos);
    for (const char* pn : {"[-0.005, 0, 0]\nnormal = [1, 0, 0]", "[0.005, 0, 0]\nnormal = [-1, 0, 0]",
                           "[0, -0.005, 0]\nnormal = [0, 1, 0]", "[0, 0.005, 0]\nnormal = [0, -1, 0]"})
        scene += std::string("\n[[wall]]\ntype = \"plane\"\nmaterial = \"glass\"\npoint = ") + pn + "\n";
    const fs::path dir = fs::temp_directory_path() / "rodem_cli_quick_start";
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "scene.toml") << scene;
    const auto sh_at = readme.find("```sh\n", toml_at) + 6;
    std::stringstream block(readme.substr(sh_at, readme.find("```", sh_at) - sh_at));
    int commands = 0;
    for (std::string line; std::getline(block, line);) {
        line = line.substr(0, line.find('#'));
        BOOST_REQUIRE(line.rfind("build/rodem ", 0) == 0u);
        const std::string cmd = "cd " + dir.string() + " && " + RODEM_EXE + line.substr(11) + " > log.txt 2>&1";
        const int status = std::system(cmd.c_str());
        BOOST_TEST((WIFEXITED(status) && WEXITSTATUS(status) == 0), line << ": " << rodem::test::slurp(dir / "log.txt"));
        ++commands;
    }
    BOOST_TEST(commands == 2);
    const std::string log = rodem::test::slurp(dir / "log.txt");
    BOOST_TEST(log.find("poured 100 rods (0 dropped)") != std::string::npos, log);
    for (const char* f : {"out/x/rods.pvd", "out/x/final_state.csv", "out/x/summary.json"}) BOOST_TEST(fs::exists(dir / f), f);
    // check counts what is poured by the end of the run: at 1000 rods/s, 51 by t = 0.05 s.
    std::system(("cd " + dir.string() + " && " + RODEM_EXE + " check scene.toml --set simulation.duration=0.05 > log.txt")
                    .c_str());
    BOOST_TEST(rodem::test::slurp(dir / "log.txt").find("1 sources pouring 51 rods") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(messages_name_their_origin) {
    const std::string scene = RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml";
    const fs::path out = fs::temp_directory_path() / "rodem_cli_origin";
    fs::remove_all(out);
    std::string err;
    auto refused = [&](const std::string& args, const std::string& starts) {
        BOOST_TEST(run(args + " --out " + out.string(), err) == 2, args);
        BOOST_TEST(std::count(err.begin(), err.end(), '\n') == 1, err);
        BOOST_TEST(err.find(starts) == 0u, err);
        BOOST_TEST(!fs::exists(out));
    };
    refused("run " + scene + " --set source.0.rate=10", "--set source.0.rate=10: the scene has no [[source]] tables");
    refused("run " + scene + " --set \"$(printf 'simulation.duration=0.002\\n[foo]')\"", "--set simulation.duration: the value must be on one line");
    refused("run " + scene + " --set 'wall.0.type=\"polygon\"' --set 'wall.0.vertices=[[0, 0, nan], [1, 0, 0], [1, 1, 0]]'",
            "--set wall.0.vertices=[[0, 0, nan], [1, 0, 0], [1, 1, 0]]: wall[0].vertices: components must be finite");
    refused("run " + scene + " --set material.0.density=1e-300", scene + ":15: material[0]: its contact with material[0] lasts");
    refused("run " + scene + " --set 'rod.0.velocity=[1e200, 0, 0]'", scene + ":24: rod[0]: the run would stop at step 0");
    refused("run " + scene + " --threads 1e9", "--threads: must be a whole number from 1 to 4096 (got 1e9)");
    refused("run " + scene + " --threads 2.5", "--threads: must be a whole number from 1 to 4096 (got 2.5)");
    refused("run " + scene + " --scale 1e400", "--scale: must be a finite number > 0 (got 1e400)");
    // Every numeric option reads any decimal notation.
    BOOST_TEST(run("run " + scene + " --quiet --threads 2e0 --out " + out.string(), err) == 0, err);
    // --out makes the missing parents, as mkdir -p does.
    BOOST_TEST(run("run " + scene + " --quiet --out " + (out / "a/b/c").string(), err) == 0, err);
    BOOST_TEST(fs::exists(out / "a/b/c/final_state.csv"));
    // A path's problem gives the reason.
    BOOST_TEST(run("check " + scene + "/x.toml", err) == 2);
    BOOST_TEST(err.find("Not a directory") != std::string::npos, err);
}

BOOST_AUTO_TEST_CASE(a_full_disk_gives_the_reason_and_leaves_no_temporary) {
    // A file size limit (SIGXFSZ ignored, so the write fails with EFBIG) stops the first checkpoint.
    const fs::path out = fs::temp_directory_path() / "rodem_cli_full";
    fs::remove_all(out);
    const fs::path log = fs::temp_directory_path() / "rodem_cli_full.err";
    const std::string cmd = "sh -c \"trap '' XFSZ; ulimit -f 4; exec " + std::string(RODEM_EXE) + " run " RODEM_SOURCE_DIR
                            "/data/drop_bounce_3d.toml --quiet --out " + out.string() +
                            " --set output.every=0 --set output.checkpoint_every=2e-5\" 2> " + log.string();
    const int status = std::system(cmd.c_str());
    const std::string err = rodem::test::slurp(log);
    BOOST_TEST((WIFEXITED(status) && WEXITSTATUS(status) == 1), err);
    BOOST_TEST(err == "rodem: error: write failed: " + (out / "checkpoints/t_0000.000020.ckpt").string() + ": " +
                          std::strerror(EFBIG) + "\n",
               err);
    for (const auto& e : fs::recursive_directory_iterator(out)) BOOST_TEST(e.path().string().find(".tmp") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(first_progress_line_at_once) {
    const fs::path out = fs::temp_directory_path() / "rodem_cli_progress";
    fs::remove_all(out);
    const fs::path log = fs::temp_directory_path() / "rodem_cli_progress.log";
    // The first line names the plan before step 1.
    std::system((std::string(RODEM_EXE) + " run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string() +
                 " > " + log.string() + " 2>&1")
                    .c_str());
    std::ifstream in(log);
    std::string first;
    std::getline(in, first);
    BOOST_TEST(first.find("rodem: 3D, 1 bodies (21 spheres), ") == 0u, first);
    BOOST_TEST(first.find("steps of dt = ") != std::string::npos, first);
}

BOOST_AUTO_TEST_SUITE_END()
