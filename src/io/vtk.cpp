// SPDX-License-Identifier: MIT
#include "rodem/io/vtk.hpp"

#include <fmt/format.h>

#include <iterator>

namespace rodem {

template <int Dim>
std::string vtp_text(const Bodies<Dim>& b) {
    const int ns = b.n_spheres(), nb = b.n_bodies();
    std::string o;
    auto out = std::back_inserter(o);
    fmt::format_to(out,
                   "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                   "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" "
                   "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
                   ns, ns, nb);
    auto xyz = [&](const typename Space<Dim>::Vec& v) {
        if constexpr (Dim == 3)
            fmt::format_to(out, "{:.9g} {:.9g} {:.9g}\n", v.x(), v.y(), v.z());
        else
            fmt::format_to(out, "{:.9g} {:.9g} 0\n", v.x(), v.y());
    };
    o += "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) xyz(b.sphere_x[k]);
    o += "</DataArray>\n</Points>\n";
    o += "<PointData Scalars=\"radius\" Vectors=\"axis\">\n<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) fmt::format_to(out, "{:.9g}\n", b.sphere_r[k]);
    o += "</DataArray>\n<DataArray type=\"Int32\" Name=\"body_id\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) fmt::format_to(out, "{}\n", b.id[b.sphere_body[k]]);
    o += "</DataArray>\n<DataArray type=\"Float64\" Name=\"axis\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) xyz(b.axis(b.sphere_body[k]));
    o += "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) xyz(b.v[b.sphere_body[k]]);
    o += "</DataArray>\n</PointData>\n";
    o += "<CellData Scalars=\"body_id\">\n<DataArray type=\"Int32\" Name=\"body_id\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) fmt::format_to(out, "{}\n", b.id[b.sphere_body[k]]);
    for (int i = 0; i < nb; ++i) fmt::format_to(out, "{}\n", b.id[i]);
    o += "</DataArray>\n</CellData>\n";
    o += "<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) fmt::format_to(out, "{}\n", k);
    o += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (int k = 0; k < ns; ++k) fmt::format_to(out, "{}\n", k + 1);
    o += "</DataArray>\n</Verts>\n";
    o += "<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (int i = 0; i < nb; ++i) fmt::format_to(out, "{} {}\n", b.first_sphere[i], b.first_sphere[i + 1] - 1);
    o += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (int i = 0; i < nb; ++i) fmt::format_to(out, "{}\n", 2 * (i + 1));
    o += "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
    return o;
}

std::string pvd_text(const std::vector<std::pair<double, std::string>>& frames) {
    std::string o = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                    "<Collection>\n";
    for (const auto& [t, file] : frames)
        o += fmt::format("<DataSet timestep=\"{:.9g}\" group=\"\" part=\"0\" file=\"{}\"/>\n", t, file);
    return o + "</Collection>\n</VTKFile>\n";
}

template std::string vtp_text<2>(const Bodies<2>&);
template std::string vtp_text<3>(const Bodies<3>&);

}  // namespace rodem
