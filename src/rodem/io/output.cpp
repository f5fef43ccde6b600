// SPDX-License-Identifier: MIT
#include "rodem/io/output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "rodem/io/checkpoint.hpp"

namespace rodem {
namespace {

/// The failure of an operation on `path`, with the reason errno gives (std::system_error:
/// Python raises it as OSError).
[[noreturn]] void io_failed(const char* what, const std::filesystem::path& path, int err) {
    throw std::system_error(err ? err : EIO, std::generic_category(), fmt::format("{} {}", what, path.string()));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
    tmp_ = target_;
    tmp_ += fmt::format(".tmp.{}", ::getpid());
    f_ = std::fopen(tmp_.c_str(), "wb");
    if (!f_) io_failed("cannot write", target_, errno);
}

AtomicFile::~AtomicFile() {
    if (f_) {
        std::fclose(f_);
        std::error_code ec;
        std::filesystem::remove(tmp_, ec);
    }
}

void AtomicFile::write(std::string_view text) {
    if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) io_failed("write failed:", target_, errno);
}

void AtomicFile::commit() {
    // On any failure the temporary goes (the target keeps what it held).
    std::error_code ec;
    int err = 0;
    if (std::fflush(f_) != 0 || ::fsync(::fileno(f_)) != 0) err = errno;
    if (std::fclose(f_) != 0 && err == 0) err = errno;
    f_ = nullptr;
    if (err == 0 && ::rename(tmp_.c_str(), target_.c_str()) != 0) {
        err = errno;
        std::filesystem::remove(tmp_, ec);
        io_failed("cannot write", target_, err);
    }
    if (err != 0) {
        std::filesystem::remove(tmp_, ec);
        io_failed("write failed:", target_, err);
    }
}

void write_file_atomic(const std::filesystem::path& target, std::string_view text) {
    AtomicFile f(target);
    f.write(text);
    f.commit();
}

SeriesFile::SeriesFile(std::filesystem::path target) : target_(std::move(target)) {}

void SeriesFile::create() {
    f_ = std::fopen(partial().c_str(), "wb");
    if (!f_) io_failed("cannot write", partial(), errno);
}

std::filesystem::path SeriesFile::partial() const {
    auto p = target_;
    p += ".partial";
    return p;
}

bool SeriesFile::resume(const std::vector<std::filesystem::path>& sources, std::uint64_t bytes, std::uint32_t crc) {
    std::error_code ec;
    for (const auto& src : sources) {
        if (!std::filesystem::is_regular_file(src, ec) || std::filesystem::file_size(src, ec) < bytes || ec) continue;
        std::unique_ptr<std::FILE, int (*)(std::FILE*)> in(std::fopen(src.c_str(), "rb"), std::fclose);
        if (!in) continue;
        std::string head(bytes, '\0');
        if (bytes && std::fread(head.data(), 1, bytes, in.get()) != bytes) continue;
        if (crc32_of(head) != crc) continue;
        in.reset();
        create();
        bytes_ = 0, crc_ = 0;
        write(head);
        return true;
    }
    return false;
}

SeriesFile::~SeriesFile() {
    if (f_) std::fclose(f_);  // the partial file stays: a restart continues it
}

void SeriesFile::write(std::string_view text) {
    if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) io_failed("write failed:", partial(), errno);
    bytes_ += text.size();
    crc_ = crc32_of(text, crc_);
}

void SeriesFile::sync() {
    if (std::fflush(f_) != 0 || ::fsync(::fileno(f_)) != 0) io_failed("write failed:", partial(), errno);
}

void SeriesFile::commit() {
    sync();
    const int closed = std::fclose(f_);
    f_ = nullptr;
    if (closed != 0) io_failed("write failed:", partial(), errno);
    if (::rename(partial().c_str(), target_.c_str()) != 0) io_failed("cannot write", target_, errno);
}

template <int Dim>
std::string body_rows(const Bodies<Dim>& b, const std::string& prefix) {
    std::string out;
    for (int i : b.by_id()) {
        using S = Space<Dim>;  // (2D: zero z components, the angular velocity about z)
        const Eigen::Vector3d x = S::xyz(b.x[i]), v = S::xyz(b.v[i]), w = S::angvel_xyz(b.w[i]), a = S::xyz(b.axis(i));
        fmt::format_to(std::back_inserter(out),
                       "{}{},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                       prefix, b.id[i], x.x(), x.y(), x.z(), v.x(), v.y(), v.z(), w.x(), w.y(), w.z(), a.x(), a.y(), a.z());
    }
    return out;
}

template <int Dim>
std::string body_rows(const Bodies<Dim>& b, const std::string& prefix, const Periodic<Dim>& box,
                      const std::vector<typename Space<Dim>::Vec>& unwrap, bool unwrapped) {
    Bodies<Dim> w;  // (a copy with the wrapped centres: the row format stays in one place)
    w.id = b.id, w.x = b.x, w.v = b.v, w.w = b.w, w.q = b.q, w.shape = b.shape;
    w.first_sphere = b.first_sphere, w.sphere_x = b.sphere_x;
    for (std::size_t i = 0; i < w.x.size(); ++i) {  // (with shear, a wrapped centre takes its image's velocity)
        typename Space<Dim>::Vec count = Space<Dim>::Vec::Zero();
        box.wrap_body(w.x[i], w.v[i], count);
    }
    const std::string rows = body_rows(w, prefix);
    if (!unwrapped) return rows;
    // Each row gets its body's unwrapped centre appended (rows are in id order).
    std::string out;
    std::size_t at = 0;
    for (int i : b.by_id()) {
        const std::size_t end = rows.find('\n', at);
        const Eigen::Vector3d u = Space<Dim>::xyz(box.unwrapped(b.x[i], unwrap[i]));
        out.append(rows, at, end - at);
        fmt::format_to(std::back_inserter(out), ",{:.17g},{:.17g},{:.17g}\n", u[0], u[1], u[2]);
        at = end + 1;
    }
    return out;
}

template std::string body_rows<2>(const Bodies<2>&, const std::string&);
template std::string body_rows<3>(const Bodies<3>&, const std::string&);
template std::string body_rows<2>(const Bodies<2>&, const std::string&, const Periodic<2>&,
                                  const std::vector<Space<2>::Vec>&, bool);
template std::string body_rows<3>(const Bodies<3>&, const std::string&, const Periodic<3>&,
                                  const std::vector<Space<3>::Vec>&, bool);

}  // namespace rodem
