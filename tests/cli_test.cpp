// SPDX-License-Identifier: MIT
// The command line end to end: a good scene writes its three files; a bad one exits with 2, one
// line on stderr, and writes nothing.
#include <sys/wait.h>

#include <boost/test/unit_test.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {
int run(const std::string& args, std::string& err) {
    const fs::path log = fs::temp_directory_path() / "rodem_cli_test.err";
    const int status = std::system((std::string(RODEM_EXE) + " " + args + " 2> " + log.string() + " > /dev/null").c_str());
    std::ifstream in(log);
    err.assign(std::istreambuf_iterator<char>(in), {});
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
    BOOST_TEST(err.find(RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml:") == 0u);
    BOOST_TEST(err.find("material[0].restitution: must be in (0, 1]") != std::string::npos);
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
    // time and step, and leaves the offending state as a checkpoint.
    const fs::path out = fs::temp_directory_path() / "rodem_cli_guard";
    fs::remove_all(out);
    std::string err;
    const int rc = run("run " RODEM_SOURCE_DIR "/data/drop_bounce_3d.toml --out " + out.string() +
                           " --allow-unstable --set simulation.time_step=1e-4",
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

BOOST_AUTO_TEST_SUITE_END()
