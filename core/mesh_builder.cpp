// Copyright meshres developers. MIT licence.
// Indexed triangles -> halfedge mesh, by sorting directed edges (no hash
// maps), so that a million-triangle mesh builds in a fraction of a second
// and handle order is deterministic.

#include "core/error.h"
#include "core/surface_mesh.h"

#include <algorithm>
#include <string>

namespace meshres {

namespace {
struct DirectedEdge
{
    std::uint64_t key; // (min << 32) | max
    std::uint32_t corner; // 3*face + k, the halfedge from corner k to k+1
};
} // namespace

SurfaceMesh build_surface_mesh(const IndexedMesh& in)
{
    const std::size_t nv = in.positions.size();
    const std::size_t nf = in.triangles.size();
    if (nf > (std::size_t(1) << 30) || nv > (std::size_t(1) << 31))
        throw InvalidArgument("mesh too large for 32-bit handles");

    // Directed edges ordered by (min vertex, max vertex, corner): a counting
    // sort on the min vertex (stable, so corners stay in order), then an
    // insertion sort of each small bucket on the max vertex. Same order as a
    // comparison sort, in linear time.
    std::vector<std::uint32_t> bucket_start(nv + 1, 0);
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const Triangle& t = in.triangles[f];
        for (unsigned k = 0; k < 3; ++k)
        {
            const std::uint32_t a = t[k], b = t[(k + 1) % 3];
            if (a >= nv || b >= nv)
                throw InvalidArgument("face " + std::to_string(f) + " has an out-of-range vertex index");
            if (a == b)
                throw InvalidArgument("face " + std::to_string(f) + " repeats a vertex");
            ++bucket_start[std::min(a, b) + 1];
        }
    }
    for (std::size_t v = 0; v < nv; ++v)
        bucket_start[v + 1] += bucket_start[v];
    std::vector<DirectedEdge> de(3 * nf);
    {
        std::vector<std::uint32_t> fill(bucket_start.begin(), bucket_start.end() - 1);
        for (std::uint32_t f = 0; f < nf; ++f)
            for (unsigned k = 0; k < 3; ++k)
            {
                const std::uint32_t a = in.triangles[f][k], b = in.triangles[f][(k + 1) % 3];
                const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
                de[fill[lo]++] = {(lo << 32) | hi, 3 * f + k};
            }
    }
    for (std::size_t v = 0; v < nv; ++v)
    {
        const auto first = de.begin() + bucket_start[v], last = de.begin() + bucket_start[v + 1];
        for (auto it = first + (first != last); it < last; ++it) // stable insertion sort on the key
        {
            const DirectedEdge x = *it;
            auto j = it;
            while (j > first && (j - 1)->key > x.key)
            {
                *j = *(j - 1);
                --j;
            }
            *j = x;
        }
    }
    bucket_start = {};

    // The arrays at their final sizes, filled in place (one pass each, not a
    // push_back per element).
    std::size_t ne = 0;
    for (std::size_t i = 0; i < de.size(); ++i)
        ne += i == 0 || de[i].key != de[i - 1].key;
    SurfaceMesh m;
    // Capacity for as many edges as corners: the normalizer's splits then
    // grow the arrays in place, where a reallocation would hold the old and
    // the new arrays at once (the peak memory of a normalize).
    m.reserve(nv, de.size(), nf);
    m.vpos_.assign(in.positions.begin(), in.positions.end());
    m.vhe_.assign(nv, Halfedge::invalid_index);
    m.vdel_.assign(nv, 0);
    m.fhe_.assign(nf, Halfedge::invalid_index);
    m.fdel_.assign(nf, 0);
    m.hto_.resize(2 * ne);
    m.hnext_.assign(2 * ne, Halfedge::invalid_index);
    m.hprev_.assign(2 * ne, Halfedge::invalid_index);
    m.hface_.assign(2 * ne, Face::invalid_index);
    m.edel_.assign(ne, 0);
    m.n_halfedges_ = std::uint32_t(2 * ne);
    m.n_faces_ = std::uint32_t(nf);
    std::uint32_t next_edge = 0;

    // corner -> halfedge
    std::vector<std::uint32_t> corner_he(3 * nf);
    // The halfedges without a face, in increasing order: the twins of edges
    // that only one corner uses.
    std::vector<std::uint32_t> boundary;
    for (std::size_t i = 0; i < de.size();)
    {
        std::size_t j = i + 1;
        while (j < de.size() && de[j].key == de[i].key)
            ++j;
        const auto lo = static_cast<std::uint32_t>(de[i].key >> 32);
        const auto hi = static_cast<std::uint32_t>(de[i].key & 0xffffffffu);
        if (j - i > 2)
            throw InvalidArgument("non-manifold edge between vertices " + std::to_string(lo) + " and " +
                                  std::to_string(hi));
        const Halfedge h(2 * next_edge++); // h: lo->hi
        m.hto_[h.idx] = hi;
        m.hto_[h.idx ^ 1u] = lo;
        for (std::size_t k = i; k < j; ++k)
        {
            const std::uint32_t c = de[k].corner;
            const std::uint32_t a = in.triangles[c / 3][c % 3];
            const std::uint32_t hh = (a == lo) ? h.idx : (h.idx ^ 1u);
            if (j - i == 2 && k == i + 1 && hh == corner_he[de[i].corner])
                throw InvalidArgument("inconsistent orientation at edge between vertices " + std::to_string(lo) +
                                      " and " + std::to_string(hi));
            corner_he[c] = hh;
        }
        if (j - i == 1)
            boundary.push_back(corner_he[de[i].corner] ^ 1u);
        i = j;
    }

    // Face loops.
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const std::uint32_t hs[3] = {corner_he[3 * f], corner_he[3 * f + 1], corner_he[3 * f + 2]};
        for (unsigned k = 0; k < 3; ++k)
        {
            m.hface_[hs[k]] = f;
            m.set_next(Halfedge(hs[k]), Halfedge(hs[(k + 1) % 3]));
            m.vhe_[in.triangles[f][k]] = hs[k];
        }
        m.fhe_[f] = hs[2]; // so that face_vertices() starts at corner 0
    }
    corner_he = {};

    // Boundary halfedges: each boundary vertex has exactly one outgoing one.
    // (Edges are numbered in key order, so `boundary` is in increasing
    // order, as a scan of all halfedges would find them.)
    const std::size_t nh = m.halfedges_size();
    if (!boundary.empty())
    {
        m.has_boundary_ = true;
        std::vector<std::uint32_t> boundary_out(nv, Halfedge::invalid_index);
        for (const std::uint32_t h : boundary)
        {
            const std::uint32_t from = m.hto_[h ^ 1u];
            if (boundary_out[from] != Halfedge::invalid_index)
                throw InvalidArgument("non-manifold vertex " + std::to_string(from) + " (several boundary gaps)");
            boundary_out[from] = h;
        }
        for (const std::uint32_t h : boundary)
        {
            m.set_next(Halfedge(h), Halfedge(boundary_out[m.hto_[h]]));
            m.vhe_[m.hto_[h ^ 1u]] = h;
        }
    }

    // One fan per vertex: the rotation around v must visit all its halfedges.
    std::vector<std::uint32_t> degree(nv, 0);
    for (std::uint32_t h = 0; h < nh; ++h)
        ++degree[m.hto_[h ^ 1u]];
    for (std::uint32_t v = 0; v < nv; ++v)
    {
        if (m.vhe_[v] == Halfedge::invalid_index)
            continue;
        unsigned around = 0;
        m.for_each_outgoing(Vertex(v), [&](Halfedge) { ++around; });
        if (around != degree[v])
            throw InvalidArgument("non-manifold vertex " + std::to_string(v) + " (several fans)");
    }
    return m;
}

} // namespace meshres
