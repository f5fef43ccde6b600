// SPDX-License-Identifier: MIT
// The LAMMPS chute benchmark's data file (atom_style sphere), read by bench_chute and
// bench_chute_kernel.
#pragma once
#include <cctype>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "rodem/scene.hpp"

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


}  // namespace rodem::bench
