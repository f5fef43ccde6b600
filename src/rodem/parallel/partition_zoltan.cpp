// SPDX-License-Identifier: MIT
// The MPI Partition: Zoltan's recursive coordinate bisection computes the cuts; its boxes, as
// rank 0 read them, are broadcast so that every rank builds its tree from the same bits.
#include <zoltan.h>

#include <cfloat>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "rodem/parallel/partition.hpp"

namespace rodem::parallel {
namespace {

template <int Dim>
struct Objects {
    const std::vector<std::array<double, Dim>>& points;
    const std::vector<double>& weights;
    const std::vector<long>& ids;
};

template <int Dim>
int num_obj(void* data, int* ierr) {
    *ierr = ZOLTAN_OK;
    return static_cast<int>(static_cast<const Objects<Dim>*>(data)->points.size());
}

template <int Dim>
void obj_list(void* data, int, int, ZOLTAN_ID_PTR gids, ZOLTAN_ID_PTR lids, int, float* weights, int* ierr) {
    const auto& o = *static_cast<const Objects<Dim>*>(data);
    for (std::size_t i = 0; i < o.points.size(); ++i) {
        gids[i] = static_cast<ZOLTAN_ID_TYPE>(o.ids[i]);
        lids[i] = static_cast<ZOLTAN_ID_TYPE>(i);
        weights[i] = static_cast<float>(o.weights[i]);
    }
    *ierr = ZOLTAN_OK;
}

template <int Dim>
int num_geom(void*, int* ierr) {
    *ierr = ZOLTAN_OK;
    return Dim;
}

template <int Dim>
void geom_multi(void* data, int, int, int n, ZOLTAN_ID_PTR, ZOLTAN_ID_PTR lids, int, double* xs, int* ierr) {
    const auto& o = *static_cast<const Objects<Dim>*>(data);
    for (int i = 0; i < n; ++i)
        for (int d = 0; d < Dim; ++d) xs[Dim * i + d] = o.points[lids[i]][d];
    *ierr = ZOLTAN_OK;
}

struct ZoltanFree {
    void operator()(Zoltan_Struct* zz) const { Zoltan_Destroy(&zz); }
};
using ZoltanPtr = std::unique_ptr<Zoltan_Struct, ZoltanFree>;

/// Deterministic RCB into one part per rank, part p on rank p, cuts kept for Zoltan_RCB_Box.
/// Rectilinear blocks keep the points that share a coordinate on one side of a cut, as
/// owner() puts them; average cuts lie halfway between the nearest points of the two sides.
bool configure(Zoltan_Struct* zz, int parts) {
    const std::string n = std::to_string(parts);
    const char* params[][2] = {{"DEBUG_LEVEL", "0"},       {"LB_METHOD", "RCB"},
                               {"LB_APPROACH", "PARTITION"}, {"NUM_GID_ENTRIES", "1"},
                               {"NUM_LID_ENTRIES", "1"},   {"OBJ_WEIGHT_DIM", "1"},
                               {"RETURN_LISTS", "NONE"},   {"KEEP_CUTS", "1"},
                               {"RCB_RECTILINEAR_BLOCKS", "1"}, {"AVERAGE_CUTS", "1"},
                               {"REMAP", "0"},             {"DETERMINISTIC", "1"},
                               {"IMBALANCE_TOL", "1.02"},  {"NUM_GLOBAL_PARTS", n.c_str()}};
    for (const auto& p : params)
        if (Zoltan_Set_Param(zz, p[0], p[1]) != ZOLTAN_OK) return false;
    return true;
}

template <int Dim>
bool run_rcb(Zoltan_Struct* zz, Objects<Dim>& objects) {
    bool ok = Zoltan_Set_Num_Obj_Fn(zz, num_obj<Dim>, &objects) == ZOLTAN_OK &&
              Zoltan_Set_Obj_List_Fn(zz, obj_list<Dim>, &objects) == ZOLTAN_OK &&
              Zoltan_Set_Num_Geom_Fn(zz, num_geom<Dim>, &objects) == ZOLTAN_OK &&
              Zoltan_Set_Geom_Multi_Fn(zz, geom_multi<Dim>, &objects) == ZOLTAN_OK;
    if (!ok) return false;
    int changes = 0, ngid = 0, nlid = 0, nimport = 0, nexport = 0;
    ZOLTAN_ID_PTR import_gids = nullptr, import_lids = nullptr, export_gids = nullptr, export_lids = nullptr;
    int *import_procs = nullptr, *import_parts = nullptr, *export_procs = nullptr, *export_parts = nullptr;
    const int rc = Zoltan_LB_Partition(zz, &changes, &ngid, &nlid, &nimport, &import_gids, &import_lids,
                                       &import_procs, &import_parts, &nexport, &export_gids, &export_lids,
                                       &export_procs, &export_parts);
    Zoltan_LB_Free_Part(&import_gids, &import_lids, &import_procs, &import_parts);
    Zoltan_LB_Free_Part(&export_gids, &export_lids, &export_procs, &export_parts);
    return rc == ZOLTAN_OK || rc == ZOLTAN_WARN;
}

/// Zoltan's outer faces are +-DBL_MAX: infinite here, so that every point lies in some box.
double face(double v) { return v <= -DBL_MAX ? -HUGE_VAL : v >= DBL_MAX ? HUGE_VAL : v; }

/// The parts' boxes as bytes: lo then hi of each part; empty if Zoltan refuses.
template <int Dim>
std::string read_boxes(Zoltan_Struct* zz, int parts) {
    std::string bytes;
    for (int p = 0; p < parts; ++p) {
        int ndim = 0;
        double lo[3], hi[3];
        if (Zoltan_RCB_Box(zz, p, &ndim, &lo[0], &lo[1], &lo[2], &hi[0], &hi[1], &hi[2]) != ZOLTAN_OK) return {};
        for (double* v : {lo, hi})
            for (int d = 0; d < Dim; ++d) {
                const double f = face(v[d]);
                bytes.append(reinterpret_cast<const char*>(&f), sizeof f);
            }
    }
    return bytes;
}

}  // namespace

template <int Dim>
void Partition<Dim>::balance(Comm& comm, const std::vector<Point>& points, const std::vector<double>& weights,
                             const std::vector<long>& ids) {
    if (weights.size() != points.size() || ids.size() != points.size())
        throw std::invalid_argument("Partition::balance: points, weights and ids differ in number");
    // One rank, or nothing to cut: Zoltan's single part has no box to ask for.
    if (comm.size() == 1 || comm.sum(static_cast<long>(points.size())) == 0) return;
    static const bool started = [] {
        float version = 0.0f;
        return Zoltan_Initialize(0, nullptr, &version) == ZOLTAN_OK;
    }();
    // Zoltan duplicates the communicator it is given: world's ranks are Comm's ranks.
    ZoltanPtr zz(started ? Zoltan_Create(MPI_COMM_WORLD) : nullptr);
    Objects<Dim> objects{points, weights, ids};
    const int parts = comm.size();
    const bool ok = zz && configure(zz.get(), parts) && run_rcb(zz.get(), objects);
    std::string boxes = ok && comm.root() ? read_boxes<Dim>(zz.get(), parts) : std::string();
    // Decided together, so that a refusal on one rank does not leave the others waiting.
    if (comm.any(!ok || (comm.root() && boxes.empty())))
        throw std::runtime_error("Partition::balance: Zoltan's RCB failed");
    comm.broadcast(boxes);
    std::vector<Point> lo(parts), hi(parts);
    for (int p = 0; p < parts; ++p) {
        std::memcpy(lo[p].data(), boxes.data() + sizeof(double) * Dim * (2 * p), sizeof(double) * Dim);
        std::memcpy(hi[p].data(), boxes.data() + sizeof(double) * Dim * (2 * p + 1), sizeof(double) * Dim);
    }
    set_boxes(std::move(lo), std::move(hi));
}

template class Partition<2>;
template class Partition<3>;

}  // namespace rodem::parallel
