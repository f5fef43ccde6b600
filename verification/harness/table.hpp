// SPDX-License-Identifier: MIT
// A results table written as CSV (for the plots) and as Markdown (for people), with fmt.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rodem::verify {

class Table {
  public:
    explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}

    /// Starts a row; cells are appended with add() in column order.
    Table& row() {
        rows_.emplace_back();
        return *this;
    }
    Table& add(const std::string& s) {
        rows_.back().push_back(s);
        return *this;
    }
    Table& add(const char* s) { return add(std::string(s)); }
    Table& add(int v) { return add(std::to_string(v)); }
    Table& add(long v) { return add(std::to_string(v)); }
    /// Doubles with 10 significant digits; NaN is written as "nan" (read by numpy as NaN).
    Table& add(double v) { return add(std::isnan(v) ? std::string("nan") : fmt::format("{:.10g}", v)); }

    void write_csv(const std::string& path) const {
        std::ofstream out(path);
        if (!out) throw std::runtime_error("cannot write " + path);
        out << join(columns_, ",") << "\n";
        for (const auto& r : rows_) out << join(r, ",") << "\n";
    }
    /// Markdown; `digits` significant digits for numeric cells (they are re-rounded from the CSV text).
    void write_md(const std::string& path, const std::string& title, int digits = 5) const {
        std::ofstream out(path);
        if (!out) throw std::runtime_error("cannot write " + path);
        if (!title.empty()) out << "# " << title << "\n\n";
        out << "| " << join(columns_, " | ") << " |\n|";
        for (std::size_t k = 0; k < columns_.size(); ++k) out << "---|";
        out << "\n";
        for (const auto& r : rows_) {
            std::vector<std::string> cells;
            for (const auto& c : r) cells.push_back(round_cell(c, digits));
            out << "| " << join(cells, " | ") << " |\n";
        }
    }
    std::size_t size() const { return rows_.size(); }

  private:
    std::vector<std::string> columns_;
    std::vector<std::vector<std::string>> rows_;

    static std::string join(const std::vector<std::string>& v, const std::string& sep) {
        std::string s;
        for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
        return s;
    }
    static std::string round_cell(const std::string& c, int digits) {
        char* end = nullptr;
        const double v = std::strtod(c.c_str(), &end);
        if (c.empty() || end != c.c_str() + c.size() || c.find_first_of(".eE") == std::string::npos) return c;
        return fmt::format("{:.{}g}", v, digits);
    }
};

}  // namespace rodem::verify
