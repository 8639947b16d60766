// Copyright meshres developers. MIT licence.
// Mesh topology from an indexed face list: edges by sorting packed keys,
// vertex fans and components by union-find over face corners and faces,
// orientability by union-find with parity, genus from the Euler–Poincaré
// formula χ = 2 - 2g - b per component (e.g. Botsch et al., Polygon Mesh
// Processing, 2010, §1.3).
#include "core/metrics/topology.h"

#include "core/error.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

namespace meshres {

namespace {

class DisjointSets
{
public:
    explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }

    std::uint32_t find(std::uint32_t x)
    {
        while (parent_[x] != x)
        {
            parent_[x] = parent_[parent_[x]]; // path halving
            x = parent_[x];
        }
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b)
    {
        a = find(a);
        b = find(b);
        if (a != b)
            parent_[std::max(a, b)] = std::min(a, b); // deterministic roots; halving keeps paths short
    }

private:
    std::vector<std::uint32_t> parent_;
};

// Union-find that also tracks whether two faces must have opposite
// orientation flags ("parity") for their shared edges to be consistent.
class ParitySets
{
public:
    explicit ParitySets(std::size_t n) : parent_(n), parity_(n, 0) { std::iota(parent_.begin(), parent_.end(), 0u); }

    // Root of x and x's parity relative to it. Iterative two-pass to avoid recursion.
    std::pair<std::uint32_t, std::uint8_t> find(std::uint32_t x)
    {
        std::uint32_t root = x;
        std::uint8_t par = 0;
        while (parent_[root] != root)
        {
            par ^= parity_[root];
            root = parent_[root];
        }
        // Compress: point everything on the path straight at the root.
        std::uint8_t p = par;
        while (parent_[x] != root && parent_[x] != x)
        {
            const std::uint32_t next = parent_[x];
            const std::uint8_t next_p = p ^ parity_[x];
            parent_[x] = root;
            parity_[x] = p;
            x = next;
            p = next_p;
        }
        return {root, par};
    }
    // Records that parity(a) ^ parity(b) == rel; returns false on contradiction.
    bool relate(std::uint32_t a, std::uint32_t b, std::uint8_t rel)
    {
        const auto [ra, pa] = find(a);
        const auto [rb, pb] = find(b);
        if (ra == rb)
            return (pa ^ pb) == rel;
        const std::uint32_t lo = std::min(ra, rb), hi = std::max(ra, rb);
        parent_[hi] = lo;
        parity_[hi] = pa ^ pb ^ rel;
        return true;
    }

private:
    std::vector<std::uint32_t> parent_;
    std::vector<std::uint8_t> parity_;
};

// One face side, from corner `corner` to corner `corner + 1` of `face`.
struct Side
{
    std::uint64_t key; // min << 32 | max of the two vertex indices
    std::uint32_t face;
    std::uint8_t corner;
    bool forward; // traversed from the smaller to the larger index

    bool operator<(const Side& o) const { return key != o.key ? key < o.key : face < o.face; }
};

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

} // namespace

TopologySummary topology_summary(const IndexedMesh& mesh)
{
    TopologySummary out;
    const std::size_t nv = mesh.positions.size();
    const std::size_t nf_all = mesh.triangles.size();
    if (nf_all >= kNone / 3)
        throw InvalidArgument("topology: too many faces (" + std::to_string(nf_all) + ")");

    // Proper faces, renumbered densely so corner ids are 3 f + c.
    std::vector<Triangle> faces;
    faces.reserve(nf_all);
    for (std::size_t f = 0; f < nf_all; ++f)
    {
        const Triangle& t = mesh.triangles[f];
        for (const std::uint32_t v : t)
            if (v >= nv)
                throw InvalidArgument("topology: face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(v) + " but there are only " + std::to_string(nv));
        if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
            ++out.degenerate_faces;
        else
            faces.push_back(t);
    }
    const auto nf = static_cast<std::uint32_t>(faces.size());
    out.faces = nf;

    std::vector<std::uint8_t> referenced(nv, 0);
    for (const Triangle& t : faces)
        for (const std::uint32_t v : t)
            referenced[v] = 1;
    out.vertices = static_cast<std::size_t>(std::count(referenced.begin(), referenced.end(), 1));
    out.isolated_vertices = nv - out.vertices;
    if (nf == 0)
    {
        out.genus = 0;
        return out;
    }

    std::vector<Side> sides;
    sides.reserve(3 * static_cast<std::size_t>(nf));
    for (std::uint32_t f = 0; f < nf; ++f)
        for (std::uint8_t c = 0; c < 3; ++c)
        {
            const std::uint32_t i = faces[f][c], j = faces[f][(c + 1) % 3];
            sides.push_back({static_cast<std::uint64_t>(std::min(i, j)) << 32 | std::max(i, j), f, c, i < j});
        }
    std::sort(sides.begin(), sides.end());

    const auto corner_of = [&](std::uint32_t f, std::uint32_t v) {
        const Triangle& t = faces[f];
        return 3 * f + (t[0] == v ? 0u : (t[1] == v ? 1u : 2u));
    };

    DisjointSets face_sets(nf);
    DisjointSets corner_sets(3 * static_cast<std::size_t>(nf));
    ParitySets orientation(nf);
    bool orientation_conflict = false;
    // Boundary edges as (face, u, w); their component is their face's.
    struct BoundaryEdge
    {
        std::uint32_t face, u, w;
    };
    std::vector<BoundaryEdge> boundary;
    // One face per edge, to attribute edges to components later.
    std::vector<std::uint32_t> edge_face;
    edge_face.reserve(sides.size() / 2 + 1);

    for (std::size_t i = 0; i < sides.size();)
    {
        std::size_t j = i + 1;
        while (j < sides.size() && sides[j].key == sides[i].key)
            ++j;
        const std::size_t m = j - i;
        const auto u = static_cast<std::uint32_t>(sides[i].key >> 32);
        const auto w = static_cast<std::uint32_t>(sides[i].key);
        edge_face.push_back(sides[i].face);
        for (std::size_t k = i + 1; k < j; ++k)
            face_sets.unite(sides[i].face, sides[k].face);
        if (m == 1)
        {
            boundary.push_back({sides[i].face, u, w});
        }
        else if (m == 2)
        {
            // A two-face edge joins the fans at both ends, whatever the orientation:
            // the surface is locally a disk there.
            const std::uint32_t f = sides[i].face, g = sides[i + 1].face;
            corner_sets.unite(corner_of(f, u), corner_of(g, u));
            corner_sets.unite(corner_of(f, w), corner_of(g, w));
            const bool same_direction = sides[i].forward == sides[i + 1].forward;
            if (same_direction)
            {
                ++out.nonmanifold_edges;
                ++out.inconsistently_oriented_edges;
            }
            // Same direction means exactly one of the two faces must be flipped.
            if (!orientation.relate(f, g, same_direction ? 1 : 0))
                orientation_conflict = true;
        }
        else
        {
            ++out.nonmanifold_edges;
        }
        i = j;
    }
    out.edges = edge_face.size();
    out.boundary_edges = boundary.size();
    out.euler = static_cast<long long>(out.vertices) - static_cast<long long>(out.edges) +
                static_cast<long long>(out.faces);

    // Fans: distinct corner roots per vertex.
    {
        std::vector<std::uint64_t> vertex_fan;
        vertex_fan.reserve(3 * static_cast<std::size_t>(nf));
        for (std::uint32_t f = 0; f < nf; ++f)
            for (std::uint32_t c = 0; c < 3; ++c)
                vertex_fan.push_back(static_cast<std::uint64_t>(faces[f][c]) << 32 | corner_sets.find(3 * f + c));
        std::sort(vertex_fan.begin(), vertex_fan.end());
        vertex_fan.erase(std::unique(vertex_fan.begin(), vertex_fan.end()), vertex_fan.end());
        for (std::size_t i = 0; i < vertex_fan.size();)
        {
            std::size_t j = i + 1;
            while (j < vertex_fan.size() && (vertex_fan[j] >> 32) == (vertex_fan[i] >> 32))
                ++j;
            if (j - i > 1)
                ++out.nonmanifold_vertices;
            i = j;
        }
    }

    // Boundary loops: the two boundary edges ending a fan are consecutive on a loop.
    std::vector<std::uint32_t> loop_root(boundary.size());
    {
        std::vector<std::pair<std::uint32_t, std::uint32_t>> fan_edge; // (fan root corner, boundary edge)
        fan_edge.reserve(2 * boundary.size());
        for (std::uint32_t b = 0; b < boundary.size(); ++b)
        {
            fan_edge.emplace_back(corner_sets.find(corner_of(boundary[b].face, boundary[b].u)), b);
            fan_edge.emplace_back(corner_sets.find(corner_of(boundary[b].face, boundary[b].w)), b);
        }
        std::sort(fan_edge.begin(), fan_edge.end());
        DisjointSets loops(boundary.size());
        for (std::size_t i = 1; i < fan_edge.size(); ++i)
            if (fan_edge[i].first == fan_edge[i - 1].first)
                loops.unite(fan_edge[i].second, fan_edge[i - 1].second);
        for (std::uint32_t b = 0; b < boundary.size(); ++b)
        {
            loop_root[b] = loops.find(b);
            if (loop_root[b] == b)
                ++out.boundary_loops;
        }
    }

    // Components, and per-component counts for the genus.
    std::vector<std::uint32_t> component(nf);
    std::vector<std::uint32_t> root_to_component(nf, kNone);
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        const std::uint32_t r = face_sets.find(f);
        if (root_to_component[r] == kNone)
            root_to_component[r] = static_cast<std::uint32_t>(out.components++);
        component[f] = root_to_component[r];
    }

    out.orientable = !orientation_conflict;
    if (!out.manifold() || !out.orientable)
    {
        out.genus = -1;
        return out;
    }
    // Manifold here: each vertex lies in exactly one component.
    std::vector<long long> chi(out.components, 0), loops_in(out.components, 0);
    std::vector<std::uint32_t> vertex_component(nv, kNone);
    for (std::uint32_t f = 0; f < nf; ++f)
    {
        chi[component[f]] += 1;
        for (const std::uint32_t v : faces[f])
            vertex_component[v] = component[f];
    }
    for (const std::uint32_t c : vertex_component)
        if (c != kNone)
            chi[c] += 1;
    for (const std::uint32_t f : edge_face)
        chi[component[f]] -= 1;
    for (std::uint32_t b = 0; b < boundary.size(); ++b)
        if (loop_root[b] == b)
            loops_in[component[boundary[b].face]] += 1;
    long long genus = 0;
    for (std::size_t c = 0; c < out.components; ++c)
    {
        const long long twice_g = 2 - chi[c] - loops_in[c];
        if (twice_g < 0 || twice_g % 2 != 0) // cannot happen for a true orientable surface
        {
            genus = -1;
            break;
        }
        genus += twice_g / 2;
    }
    out.genus = genus;
    return out;
}

} // namespace meshres
