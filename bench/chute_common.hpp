// SPDX-License-Identifier: MIT
// What bench_chute and bench_chute_kernel share of the LAMMPS chute benchmark: its data file
// (atom_style sphere), its materials in rodem's terms, its gravity, and the timed step loop with
// the kinetic-energy rows that are compared with LAMMPS's thermo output.
#pragma once
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "common.hpp"
#include "rodem/contact/linear_dashpot.hpp"
#include "rodem/scene/scene.hpp"

namespace rodem::bench {

struct Atom {
    int type = 1;
    double d = 1, rho = 1;
    Vec3 x{}, v{}, w{};
};

struct Data {
    std::vector<Atom> atoms;
    Vec3 lo{}, hi{};
};

/// Where LAMMPS's chute data file is: the `data=PATH` argument, else $RODEM_CHUTE_DIR/data.chute
/// (a folder holding in.chute and data.chute, such as the `bench/` folder of a LAMMPS source
/// tree), else the copy in this repository (bench/lammps_chute/data.chute.gz), which CMake
/// unpacks into the build tree.
inline std::string chute_data_path(const Args& args) {
    std::string path = args.str("data", "");
    if (path.empty()) {
        if (const char* dir = std::getenv("RODEM_CHUTE_DIR"); dir && *dir) {
            path = std::string(dir) + "/data.chute";
        } else {
#ifdef RODEM_CHUTE_DATA
            path = RODEM_CHUTE_DATA;
#endif
        }
    }
    if (path.empty())
        throw std::runtime_error(
            "no LAMMPS chute data: give data=PATH/data.chute or set RODEM_CHUTE_DIR to a folder holding "
            "LAMMPS's in.chute and data.chute (bench/lammps_chute/ of the rodem source tree)");
    if (!std::filesystem::exists(path)) throw std::runtime_error("LAMMPS chute data not found: " + path);
    return path;
}

inline Data read_data(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    Data d;
    std::string line, section;
    std::map<long, int> index;
    while (std::getline(in, line)) {
        const auto hash = line.find('#');
        const std::string body = hash == std::string::npos ? line : line.substr(0, hash);
        std::istringstream ls(body);
        std::vector<std::string> tok;
        for (std::string t; ls >> t;) tok.push_back(t);
        if (tok.empty()) continue;
        if (tok.size() == 4 && tok[2] == "xlo") d.lo[0] = std::stod(tok[0]), d.hi[0] = std::stod(tok[1]);
        else if (tok.size() == 4 && tok[2] == "ylo") d.lo[1] = std::stod(tok[0]), d.hi[1] = std::stod(tok[1]);
        else if (tok.size() == 4 && tok[2] == "zlo") d.lo[2] = std::stod(tok[0]), d.hi[2] = std::stod(tok[1]);
        else if (tok.size() == 1 && std::isalpha(static_cast<unsigned char>(tok[0][0]))) section = tok[0];
        else if (section == "Atoms" && tok.size() >= 7) {
            // atom_style sphere: id type diameter density x y z [ix iy iz]
            Atom a;
            a.type = std::stoi(tok[1]);
            a.d = std::stod(tok[2]);
            a.rho = std::stod(tok[3]);
            a.x = {std::stod(tok[4]), std::stod(tok[5]), std::stod(tok[6])};
            index[std::stol(tok[0])] = static_cast<int>(d.atoms.size());
            d.atoms.push_back(a);
        } else if (section == "Velocities" && tok.size() >= 7) {
            Atom& a = d.atoms.at(index.at(std::stol(tok[0])));
            a.v = {std::stod(tok[1]), std::stod(tok[2]), std::stod(tok[3])};
            a.w = {std::stod(tok[4]), std::stod(tok[5]), std::stod(tok[6])};
        }
    }
    return d;
}


/// in.chute's `pair_style gran/hooke/history 200000.0 NULL 50.0 NULL 0.5 0` in rodem's terms.
/// LAMMPS's damping force is m_eff gamma_n v_n with m_eff = m_i m_j / (m_i + m_j) (m_i against a
/// frozen sphere); rodem's is gamma = 2 zeta sqrt(k_n m_eff) with zeta from the pair's
/// restitution, so zeta = gamma_n sqrt(m_eff) / (2 sqrt(k_n)) per pair type, and the two
/// materials' restitutions are chosen so that their geometric means give these pairs.
struct ChuteMaterials {
    double k_n = 2.0e5, gamma_n = 50.0, mu = 0.5, kt_ratio = 2.0 / 7.0;
    double zeta_mm, zeta_mb;  ///< mobile-mobile and mobile-base damping ratios
    double e_mm, e_mb;        ///< their restitutions
    double e_mobile, e_base;  ///< the two materials' restitutions (e_mm = e_mobile, e_mb^2 = e_mobile e_base)
    ChuteMaterials() {
        const double m = std::numbers::pi / 6.0;  // d = 1, rho = 1
        zeta_mm = gamma_n * std::sqrt(0.5 * m) / (2.0 * std::sqrt(k_n));
        zeta_mb = gamma_n * std::sqrt(m) / (2.0 * std::sqrt(k_n));
        e_mm = LinearDashpot::restitution_for_zeta(zeta_mm);
        e_mb = LinearDashpot::restitution_for_zeta(zeta_mb);
        e_mobile = e_mm;
        e_base = e_mb * e_mb / e_mm;
    }
};

/// `fix gravity 1.0 chute 26.0`.
inline Vec3 chute_gravity() {
    const double deg = 26.0 * std::numbers::pi / 180.0;
    return {std::sin(deg), 0.0, -std::cos(deg)};
}

/// Runs `steps` steps and returns the seconds spent inside step() alone. Prints the kinetic
/// energies (translational, rotational: LAMMPS's `ke` and `c_1` with `norm no`) at the start and
/// every ke_every steps, and appends those rows to ke_rows ("step,ke,erot") when given.
inline double timed_steps(long steps, long ke_every, const std::function<void()>& step,
                          const std::function<std::pair<double, double>()>& energies,
                          std::string* ke_rows = nullptr) {
    fmt::print("  {:>6} {:>14} {:>14}\n", "step", "ke", "erot");
    {
        const auto [ke, er] = energies();
        fmt::print("  {:>6} {:>14.6g} {:>14.6g}\n", 0, ke, er);
    }
    double loop_s = 0.0;
    for (long s = 1; s <= steps; ++s) {
        const double t0 = now_s();
        step();
        loop_s += now_s() - t0;
        if (ke_every > 0 && s % ke_every == 0) {
            const auto [ke, er] = energies();
            fmt::print("  {:>6} {:>14.6g} {:>14.6g}\n", s, ke, er);
            if (ke_rows) *ke_rows += fmt::format("{},{:.9g},{:.9g}\n", s, ke, er);
        }
    }
    return loop_s;
}

}  // namespace rodem::bench
