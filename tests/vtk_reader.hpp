// SPDX-License-Identifier: MIT
// A small reader of rodem's .vtp files for the tests: the piece's counts and any named array,
// decoded from the appended, zlib-compressed data (header_type UInt64, blocks of VTK's layout).
#pragma once
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

namespace rodem::test {

struct VtpFile {
    std::string text;
    /// NumberOfPoints, NumberOfVerts, NumberOfLines, NumberOfPolys of the piece.
    long count(const std::string& what) const {
        const auto at = text.find(what + "=\"");
        if (at == std::string::npos) throw std::runtime_error("no " + what);
        return std::stol(text.substr(at + what.size() + 2));
    }
    /// The values of the first array named `name` after `from` (e.g. "<CellData"), as doubles.
    std::vector<double> array(const std::string& name, const std::string& from = "") const {
        const auto start = from.empty() ? 0 : text.find(from);
        const auto at = text.find("Name=\"" + name + "\"", start);
        if (at == std::string::npos) throw std::runtime_error("no array " + name);
        const auto open = text.rfind("<DataArray", at), close = text.find("/>", at);
        const std::string el = text.substr(open, close - open);
        std::smatch m;
        if (!std::regex_search(el, m, std::regex("type=\"(\\w+)\"")))
            throw std::runtime_error("no type");
        const std::string type = m[1];
        if (!std::regex_search(el, m, std::regex("offset=\"(\\d+)\""))) throw std::runtime_error("no offset");
        const auto base = text.find("<AppendedData encoding=\"raw\">\n_");
        if (base == std::string::npos) throw std::runtime_error("no appended data");
        const std::string raw = inflate(base + 31 + std::stoul(m[1]));
        std::vector<double> v;
        if (type == "Float32") {
            for (std::size_t k = 0; k + 4 <= raw.size(); k += 4) v.push_back(get<float>(raw, k));
        } else if (type == "Int32") {
            for (std::size_t k = 0; k + 4 <= raw.size(); k += 4) v.push_back(get<std::int32_t>(raw, k));
        } else {
            throw std::runtime_error("type " + type);
        }
        return v;
    }

  private:
    template <class T>
    static T get(const std::string& s, std::size_t at) {
        T x;
        std::memcpy(&x, s.data() + at, sizeof x);
        return x;
    }
    std::string inflate(std::size_t at) const {
        const auto blocks = get<std::uint64_t>(text, at), block = get<std::uint64_t>(text, at + 8),
                   last = get<std::uint64_t>(text, at + 16);
        std::size_t p = at + 24 + 8 * blocks;
        std::string out;
        for (std::uint64_t k = 0; k < blocks; ++k) {
            const auto c = get<std::uint64_t>(text, at + 24 + 8 * k);
            uLongf n = (k + 1 == blocks && last) ? last : block;
            std::string b(n, '\0');
            if (uncompress(reinterpret_cast<Bytef*>(b.data()), &n, reinterpret_cast<const Bytef*>(text.data() + p), c) != Z_OK)
                throw std::runtime_error("bad zlib block");
            out += b.substr(0, n);
            p += c;
        }
        return out;
    }
};

}  // namespace rodem::test
