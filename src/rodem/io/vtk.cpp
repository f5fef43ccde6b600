// SPDX-License-Identifier: MIT
#include "rodem/io/vtk.hpp"

#include <fmt/format.h>

#include <map>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace rodem {
namespace {

/// The arrays of one file: the DataArray elements point into the appended data by offset.
class Appended {
  public:
    /// Appends the array (comps components per tuple) and returns its DataArray element.
    template <class T>
    std::string array(const char* name, int comps, const std::vector<T>& v) {
        const std::string element =
            fmt::format("<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>\n",
                        type_name<T>(), name, comps, data_.size());
        compress(reinterpret_cast<const unsigned char*>(v.data()), v.size() * sizeof(T));
        return element;
    }
    /// The AppendedData element that closes the file.
    std::string tail() const { return "<AppendedData encoding=\"raw\">\n_" + data_ + "\n</AppendedData>\n"; }

  private:
    static constexpr std::size_t block = 32768;
    template <class T>
    static const char* type_name() {
        if constexpr (std::is_same_v<T, float>) return "Float32";
        else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
        else static_assert(sizeof(T) == 0, "no VTK type");
    }
    void put(std::uint64_t x) { data_.append(reinterpret_cast<const char*>(&x), sizeof x); }
    /// Header: blocks, block size, size of a last partial block (0: full), each compressed size.
    void compress(const unsigned char* p, std::size_t n) {
        const std::size_t blocks = (n + block - 1) / block;
        put(blocks), put(block), put(n % block);
        const std::size_t sizes_at = data_.size();
        for (std::size_t k = 0; k < blocks; ++k) put(0);
        for (std::size_t k = 0; k < blocks; ++k) {
            const std::size_t len = std::min(block, n - k * block);
            uLongf out = compressBound(static_cast<uLong>(len));
            const std::size_t at = data_.size();
            data_.resize(at + out);
            if (compress2(reinterpret_cast<Bytef*>(data_.data() + at), &out, p + k * block, static_cast<uLong>(len),
                          Z_BEST_SPEED) != Z_OK)
                throw std::runtime_error("zlib could not compress a VTK array");
            data_.resize(at + out);
            const std::uint64_t c = out;
            std::memcpy(data_.data() + sizes_at + k * sizeof c, &c, sizeof c);
        }
    }
    std::string data_;
};

std::string file_head(int points, int verts, int lines, int polys) {
    return fmt::format(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
        "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n<PolyData>\n<Piece NumberOfPoints=\"{}\" "
        "NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
        points, verts, lines, polys);
}

template <class V>
void push_xyz(std::vector<float>& out, const V& v) {
    for (int a = 0; a < 3; ++a) out.push_back(static_cast<float>(v[a]));
}

/// connectivity + offsets of cells given as index lists.
std::string cells(Appended& ap, const char* tag, const std::vector<std::vector<std::int32_t>>& c) {
    std::vector<std::int32_t> conn, off;
    for (const auto& cell : c) conn.insert(conn.end(), cell.begin(), cell.end()), off.push_back(static_cast<std::int32_t>(conn.size()));
    return fmt::format("<{}>\n{}{}</{}>\n", tag, ap.array("connectivity", 1, conn), ap.array("offsets", 1, off), tag);
}

}  // namespace

template <int Dim>
std::string vtp_text(const Bodies<Dim>& b) {
    using S = Space<Dim>;
    const int ns = b.n_spheres(), nb = b.n_bodies();
    std::vector<float> x, r, axis, v, w;
    std::vector<std::int32_t> point_id, cell_id;
    for (auto* a : {&x, &axis, &v, &w}) a->reserve(3 * static_cast<std::size_t>(ns));
    for (int k = 0; k < ns; ++k) {
        const int i = b.sphere_body[k];
        push_xyz(x, S::xyz(b.sphere_x[k]));
        r.push_back(static_cast<float>(b.sphere_r[k]));
        point_id.push_back(b.id[i]);
        push_xyz(axis, S::xyz(b.axis(i)));
        push_xyz(v, S::xyz(b.v[i]));
        push_xyz(w, S::angvel_xyz(b.w[i]));
        cell_id.push_back(b.id[i]);
    }
    for (int i = 0; i < nb; ++i) cell_id.push_back(b.id[i]);
    Appended ap;
    std::string o = file_head(ns, ns, nb, 0);
    o += "<Points>\n" + ap.array("Points", 3, x) + "</Points>\n";
    o += "<PointData Scalars=\"radius\" Vectors=\"axis\">\n" + ap.array("radius", 1, r) + ap.array("body_id", 1, point_id) +
         ap.array("axis", 3, axis) + ap.array("velocity", 3, v) + ap.array("angular_velocity", 3, w) + "</PointData>\n";
    o += "<CellData Scalars=\"body_id\">\n" + ap.array("body_id", 1, cell_id) + "</CellData>\n";
    std::vector<std::vector<std::int32_t>> verts(ns), lines(nb);
    for (int k = 0; k < ns; ++k) verts[k] = {k};
    for (int i = 0; i < nb; ++i) lines[i] = {b.first_sphere[i], b.first_sphere[i + 1] - 1};
    o += cells(ap, "Verts", verts) + cells(ap, "Lines", lines);
    return o + "</Piece>\n</PolyData>\n" + ap.tail() + "</VTKFile>\n";
}

template <int Dim>
std::string walls_vtp_text(const std::vector<Wall<Dim>>& walls, double t, double plane_size) {
    using S = Space<Dim>;
    std::vector<float> x;
    std::vector<std::int32_t> line_id, poly_id;
    std::vector<std::vector<std::int32_t>> lines, polys;
    int n = 0;
    for (const auto& wall : walls) {
        if (!wall.active(t)) continue;
        const auto shape = wall.kind == WallKind::plane ? S::plane_patch(wall.point, wall.normal, 0.5 * plane_size)
                                                         : wall.vertices;
        std::vector<std::int32_t> cell;
        for (const auto& p : shape) push_xyz(x, S::xyz(p)), cell.push_back(n++);
        const bool line = cell.size() == 2;
        (line ? lines : polys).push_back(std::move(cell));
        (line ? line_id : poly_id).push_back(wall.id);
    }
    // Cell data runs over the lines first, then the polygons (VTK's order of the cell kinds).
    std::vector<std::int32_t> wall_id = line_id;
    wall_id.insert(wall_id.end(), poly_id.begin(), poly_id.end());
    Appended ap;
    std::string o = file_head(n, 0, static_cast<int>(lines.size()), static_cast<int>(polys.size()));
    o += "<Points>\n" + ap.array("Points", 3, x) + "</Points>\n";
    o += "<CellData Scalars=\"wall_id\">\n" + ap.array("wall_id", 1, wall_id) + "</CellData>\n";
    o += cells(ap, "Lines", lines) + cells(ap, "Polys", polys);
    return o + "</Piece>\n</PolyData>\n" + ap.tail() + "</VTKFile>\n";
}

template <int Dim>
std::string contacts_vtp_text(const Bodies<Dim>& b, const std::vector<ContactRecord<Dim>>& contacts) {
    using S = Space<Dim>;
    using Vec = typename S::Vec;
    // One line per pair of bodies (or body and wall), in the order of their first contact.
    struct Line {
        Vec a, b, f = Vec::Zero();
        double fn = 0.0, ft = 0.0;
    };
    std::vector<int> at_id(b.id.empty() ? 0 : *std::max_element(b.id.begin(), b.id.end()) + 1, -1);
    for (int k = 0; k < b.n_bodies(); ++k) at_id[b.id[k]] = k;
    auto here = [&](int id) { return id < 0 || (id < static_cast<int>(at_id.size()) && at_id[id] >= 0); };
    std::map<std::pair<int, int>, int> index;
    std::vector<Line> lines;
    for (const auto& c : contacts) {
        if (!here(c.body_i) || !here(c.body_j)) continue;  // (a body removed since the pass: by a sink)
        const int other = c.body_j >= 0 ? c.body_j : -1 - c.sphere_j;
        const auto [it, fresh] = index.try_emplace({c.body_i, other}, static_cast<int>(lines.size()));
        if (fresh) lines.push_back({b.x[at_id[c.body_i]], c.body_j >= 0 ? b.x[at_id[c.body_j]] : c.point});
        Line& l = lines[it->second];
        l.f += c.normal_force + c.tangential_force;
        l.fn += c.normal_force.norm(), l.ft += c.tangential_force.norm();
    }
    std::vector<float> x, fn, ft, f;
    std::vector<std::vector<std::int32_t>> cells_;
    for (const auto& l : lines) {
        const int n = static_cast<int>(x.size() / 3);
        push_xyz(x, S::xyz(l.a)), push_xyz(x, S::xyz(l.b));
        cells_.push_back({n, n + 1});
        fn.push_back(static_cast<float>(l.fn)), ft.push_back(static_cast<float>(l.ft));
        push_xyz(f, S::xyz(l.f));
    }
    Appended ap;
    std::string o = file_head(static_cast<int>(x.size() / 3), 0, static_cast<int>(lines.size()), 0);
    o += "<Points>\n" + ap.array("Points", 3, x) + "</Points>\n";
    o += "<CellData Scalars=\"normal_force\" Vectors=\"force\">\n" + ap.array("normal_force", 1, fn) +
         ap.array("tangential_force", 1, ft) + ap.array("force", 3, f) + "</CellData>\n";
    o += cells(ap, "Lines", cells_);
    return o + "</Piece>\n</PolyData>\n" + ap.tail() + "</VTKFile>\n";
}

std::string contacts_frame_name(const std::string& rods_frame) {
    std::string s = rods_frame;
    const auto at = s.rfind("frame_");
    if (at != std::string::npos) s.replace(at, 6, "contacts_");
    return s;
}

std::string walls_frame_name(const std::string& rods_frame) {
    std::string s = rods_frame;
    const auto at = s.rfind("frame_");
    if (at != std::string::npos) s.replace(at, 6, "walls_");
    return s;
}

std::string pvd_text(const std::vector<std::pair<double, std::string>>& frames, bool with_walls, bool with_contacts) {
    std::string o = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "<Collection>\n";
    for (const auto& [t, file] : frames) {
        o += fmt::format("<DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t, file);
        if (with_walls)
            o += fmt::format("<DataSet timestep=\"{:.9g}\" group=\"\" part=\"1\" file=\"{}\"/>\n", t, walls_frame_name(file));
        if (with_contacts)
            o += fmt::format("<DataSet timestep=\"{:.9g}\" group=\"\" part=\"2\" file=\"{}\"/>\n", t,
                             contacts_frame_name(file));
    }
    return o + "</Collection>\n</VTKFile>\n";
}

template std::string vtp_text<2>(const Bodies<2>&);
template std::string vtp_text<3>(const Bodies<3>&);
template std::string walls_vtp_text<2>(const std::vector<Wall<2>>&, double, double);
template std::string walls_vtp_text<3>(const std::vector<Wall<3>>&, double, double);
template std::string contacts_vtp_text<2>(const Bodies<2>&, const std::vector<ContactRecord<2>>&);
template std::string contacts_vtp_text<3>(const Bodies<3>&, const std::vector<ContactRecord<3>>&);

}  // namespace rodem
