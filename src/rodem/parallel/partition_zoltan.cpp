// SPDX-License-Identifier: MIT
// The MPI Partition: Zoltan's recursive coordinate bisection computes the cuts. Rank 0 reads
// Zoltan's tree (its shape from Zoltan_RCB_Partition_Tree, each cut from the boxes on either
// side of it) and broadcasts it, so that every rank holds the same bits.
#include <zoltan.h>
#include <zoltan_partition_tree.h>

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

/// Zoltan's node m (1 <= m < parts) cuts between parts m - 1 and m: Zoltan_RCB_Box writes
/// each cut of a part's path into its box, so part m's lower face and part m-1's upper face
/// along the cut's axis are the cut itself (the cuts below node m move only part m's upper
/// faces and part m-1's lower ones). Along the other axes these faces come from cuts above
/// node m, and can be equal only where node m's box is empty (then any of them will do).
/// Zoltan's children: > 0 a node, <= 0 minus a part; here >= 0 a node index, < 0 minus rank+1.
template <int Dim, class Node>
bool read_tree(Zoltan_Struct* zz, int parts, std::vector<Node>& nodes, int& root) {
    std::vector<std::array<double, 3>> lo(parts), hi(parts);
    for (int p = 0; p < parts; ++p) {
        int ndim = 0;
        if (Zoltan_RCB_Box(zz, p, &ndim, &lo[p][0], &lo[p][1], &lo[p][2], &hi[p][0], &hi[p][1], &hi[p][2]) !=
                ZOLTAN_OK ||
            ndim != Dim)
            return false;
    }
    const auto child = [](int z) { return z - 1; };  // node m is nodes[m - 1]; part p, -p - 1
    nodes.assign(static_cast<std::size_t>(parts - 1), Node{});
    for (int m = 1; m < parts; ++m) {
        int parent = 0, left = 0, right = 0;
        if (Zoltan_RCB_Partition_Tree(zz, m, &parent, &left, &right) != ZOLTAN_OK) return false;
        Node& n = nodes[m - 1];
        n.dim = -1;
        for (int d = Dim - 1; d >= 0; --d)
            if (lo[m][d] == hi[m - 1][d]) n.dim = d;
        if (n.dim < 0) return false;
        n.cut = lo[m][n.dim];
        n.lower = child(left), n.upper = child(right);
    }
    int parent = 0, left = 0, top = 0;
    if (Zoltan_RCB_Partition_Tree(zz, 0, &parent, &left, &top) != ZOLTAN_OK || top <= 0) return false;
    root = child(top);
    return true;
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
    std::vector<Node> nodes;
    int root = -1;
    const bool read = ok && (!comm.root() || read_tree<Dim>(zz.get(), parts, nodes, root));
    // Decided together, so that a refusal on one rank does not leave the others waiting.
    if (comm.any(!read)) throw std::runtime_error("Partition::balance: Zoltan's RCB failed");
    std::string bytes(sizeof root + sizeof(Node) * nodes.size(), '\0');
    std::memcpy(bytes.data(), &root, sizeof root);
    if (!nodes.empty()) std::memcpy(bytes.data() + sizeof root, nodes.data(), sizeof(Node) * nodes.size());
    comm.broadcast(bytes);
    std::memcpy(&root, bytes.data(), sizeof root);
    nodes.resize((bytes.size() - sizeof root) / sizeof(Node));
    if (!nodes.empty()) std::memcpy(nodes.data(), bytes.data() + sizeof root, sizeof(Node) * nodes.size());
    set_tree(std::move(nodes), root, parts);
}

template class Partition<2>;
template class Partition<3>;

}  // namespace rodem::parallel
