// Halfedge mesh: construction, local operations and their invariants under
// long random sequences of splits and collapses (adversarial for the
// bookkeeping: boundaries, low valence, tiny components).

#include "core/error.h"
#include "core/mesh_arrays.h"
#include "core/surface_mesh.h"
#include "tests/mesh_compare.h"
#include "tests/test_meshes.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

using namespace meshres;

namespace {

// n × m unit squares.
IndexedMesh grid(int n, int m) { return test::grid(n, m, n, m); }

IndexedMesh octahedron()
{
    IndexedMesh o;
    o.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    o.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    return o;
}

// Euler characteristic and boundary-loop count from the halfedge structure.
struct Topo
{
    long euler;
    int loops;
};
Topo topo(const SurfaceMesh& m)
{
    long v = 0;
    for (std::uint32_t i = 0; i < m.vertices_size(); ++i)
        if (!m.is_deleted(Vertex(i)) && !m.is_isolated(Vertex(i)))
            ++v;
    std::vector<char> seen(m.halfedges_size(), 0);
    int loops = 0;
    for (std::uint32_t h = 0; h < m.halfedges_size(); ++h)
    {
        if (m.is_deleted(SurfaceMesh::edge(Halfedge(h))) || !m.is_boundary(Halfedge(h)) || seen[h])
            continue;
        ++loops;
        Halfedge x(h);
        do
        {
            seen[x.idx] = 1;
            x = m.next(x);
        } while (x != Halfedge(h));
    }
    return {v - long(m.n_edges()) + long(m.n_faces()), loops};
}

std::uint64_t splitmix(std::uint64_t& s)
{
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

// Random splits, collapses and flips, the mesh checked every 97 steps.
// Returns how many of each were applied (a refusal applies nothing).
struct OpCounts
{
    int splits = 0, collapses = 0, flips = 0;
};
OpCounts random_ops(SurfaceMesh& m, int steps, std::uint64_t seed)
{
    const Topo t0 = topo(m);
    OpCounts n;
    std::string why;
    for (int s = 0; s < steps; ++s)
    {
        const auto e = Edge(std::uint32_t(splitmix(seed) % m.edges_size()));
        if (m.is_deleted(e))
            continue;
        const auto kind = splitmix(seed) % 3;
        if (kind == 2)
        {
            if (m.is_flip_ok(e))
            {
                m.flip(e);
                ++n.flips;
            }
        }
        else if (kind == 1)
        {
            const Halfedge h = SurfaceMesh::halfedge(e, unsigned(splitmix(seed) % 2));
            if (m.is_collapse_ok(h))
            {
                const Vertex keep = m.to_vertex(h);
                m.collapse(h);
                ++n.collapses;
                REQUIRE(!m.is_deleted(keep));
            }
        }
        else
        {
            const Halfedge h = SurfaceMesh::halfedge(e, 0);
            const Eigen::Vector3f p = 0.5f * (m.position(m.to_vertex(h)) + m.position(m.from_vertex(h)));
            m.split(e, p);
            ++n.splits;
        }
        if (s % 97 == 0 || s == steps - 1)
        {
            INFO("step " << s << ": " << why);
            REQUIRE(m.is_valid(&why));
            const Topo t = topo(m);
            REQUIRE(t.euler == t0.euler);
            REQUIRE(t.loops == t0.loops);
        }
    }
    return n;
}

} // namespace

TEST_SUITE("mesh")
{
    TEST_CASE("build: grid has the expected halfedge structure")
    {
        const SurfaceMesh m = build_surface_mesh(grid(4, 3));
        std::string why;
        REQUIRE_MESSAGE(m.is_valid(&why), why);
        CHECK(m.n_faces() == 24);
        const Topo t = topo(m);
        CHECK(t.euler == 1);
        CHECK(t.loops == 1);
        // Corner vertex 0 is on the boundary with valence 2 (edges to 1 and to 5) + diagonal
        CHECK(m.is_boundary(Vertex(0)));
        CHECK(m.valence(Vertex(0)) == 3);
        CHECK(!m.is_boundary(Vertex(6)));
        CHECK(m.valence(Vertex(6)) == 6);
        CHECK(m.valence_at_most(Vertex(6), 6));
        CHECK(!m.valence_at_most(Vertex(6), 5));
        CHECK(m.valence_at_most(Vertex(0), 3));
        CHECK(!m.valence_at_most(Vertex(0), 2));
    }

    TEST_CASE("build: refuses non-manifold and inconsistent input")
    {
        IndexedMesh fin;
        fin.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
        fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
        CHECK_THROWS_AS(build_surface_mesh(fin), InvalidArgument);

        IndexedMesh flip;
        flip.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
        flip.triangles = {{0, 1, 2}, {1, 2, 3}}; // edge 1->2 used twice in the same direction
        CHECK_THROWS_AS(build_surface_mesh(flip), InvalidArgument);

        IndexedMesh bowtie;
        bowtie.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
        bowtie.triangles = {{0, 1, 2}, {0, 3, 4}};
        CHECK_THROWS_AS(build_surface_mesh(bowtie), InvalidArgument);

        IndexedMesh bad;
        bad.positions = {{0, 0, 0}};
        bad.triangles = {{0, 1, 2}};
        CHECK_THROWS_AS(build_surface_mesh(bad), InvalidArgument);
    }

    TEST_CASE("collapse refuses topology changes")
    {
        // A single triangle: any collapse would destroy the component.
        IndexedMesh tri;
        tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
        tri.triangles = {{0, 1, 2}};
        const SurfaceMesh t = build_surface_mesh(tri);
        for (std::uint32_t h = 0; h < t.halfedges_size(); ++h)
            CHECK(!t.is_collapse_ok(Halfedge(h)));

        // Tetrahedron: every collapse would leave a double-sided triangle.
        IndexedMesh tet;
        tet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        tet.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
        const SurfaceMesh m = build_surface_mesh(tet);
        for (std::uint32_t h = 0; h < m.halfedges_size(); ++h)
            CHECK(!m.is_collapse_ok(Halfedge(h)));

        // A square with a triangular hole in the middle: collapsing a hole edge closes the hole.
        IndexedMesh ring;
        ring.positions = {{0, 0, 0}, {3, 0, 0}, {3, 3, 0}, {0, 3, 0}, {1, 1, 0}, {2, 1, 0}, {1.5f, 2, 0}};
        ring.triangles = {{0, 1, 5}, {0, 5, 4}, {1, 2, 5}, {5, 2, 6}, {2, 3, 6}, {3, 0, 4}, {3, 4, 6}};
        const SurfaceMesh r = build_surface_mesh(ring);
        REQUIRE(r.is_valid());
        REQUIRE(topo(r).loops == 2);
        const Halfedge hole = r.find_halfedge(Vertex(4), Vertex(5));
        REQUIRE(hole.is_valid());
        CHECK(!r.is_collapse_ok(hole));
        CHECK(!r.is_collapse_ok(SurfaceMesh::opposite(hole)));
        // An interior edge joining the outer and the inner boundary must not collapse.
        const Halfedge bridge = r.find_halfedge(Vertex(0), Vertex(4));
        REQUIRE(bridge.is_valid());
        CHECK(!r.is_collapse_ok(bridge));
    }

    TEST_CASE("split interior and boundary edges")
    {
        SurfaceMesh m = build_surface_mesh(grid(1, 1));
        const std::size_t f0 = m.n_faces();
        // the diagonal (interior) and one boundary edge
        const Halfedge diag = m.find_halfedge(Vertex(0), Vertex(3));
        REQUIRE(diag.is_valid());
        m.split(SurfaceMesh::edge(diag), {0.5f, 0.5f, 0});
        CHECK(m.n_faces() == f0 + 2);
        const Halfedge side = m.find_halfedge(Vertex(0), Vertex(1));
        m.split(SurfaceMesh::edge(side), {0.5f, 0, 0});
        CHECK(m.n_faces() == f0 + 3);
        std::string why;
        CHECK_MESSAGE(m.is_valid(&why), why);
        CHECK(topo(m).loops == 1);
        CHECK(topo(m).euler == 1);
    }

    TEST_CASE("random split/collapse/flip sequences keep every invariant")
    {
        for (std::uint64_t seed = 1; seed <= 6; ++seed)
        {
            CAPTURE(seed);
            SurfaceMesh g = build_surface_mesh(grid(6, 5));
            const OpCounts a = random_ops(g, 3000, seed);
            SurfaceMesh o = build_surface_mesh(octahedron());
            const OpCounts b = random_ops(o, 3000, seed * 7919);
            // The invariants held over many operations of each kind, not
            // over refusals (a third of the steps try each kind).
            for (const OpCounts& n : {a, b})
            {
                CHECK(n.splits >= 150);
                CHECK(n.collapses >= 100);
                CHECK(n.flips >= 100);
            }
        }
    }

    TEST_CASE("to_indexed round trip")
    {
        const IndexedMesh in = grid(3, 3);
        const IndexedMesh out = build_surface_mesh(in).to_indexed();
        CHECK(out.positions == in.positions);
        CHECK(out.triangles == in.triangles);
    }
}

TEST_SUITE("mesh")
{
    TEST_CASE("vertex_split undoes collapse exactly, interior and boundary")
    {
        for (std::uint64_t seed = 1; seed <= 8; ++seed)
        {
            gen::SphereOptions so;
            so.frequency = 5;
            SurfaceMesh m = build_surface_mesh(seed % 2 ? grid(7, 6) : gen::make_sphere(so));
            // jitter positions so that canonical comparison is unambiguous
            std::uint64_t s = seed;
            for (std::uint32_t v = 0; v < m.vertices_size(); ++v)
                m.set_position(Vertex(v), m.position(Vertex(v)) +
                                              Eigen::Vector3f(float(splitmix(s) % 1000) * 1e-5f,
                                                              float(splitmix(s) % 1000) * 1e-5f, 0.0f));
            const auto original = test::canonical(m.to_indexed());
            struct Undo
            {
                Vertex removed, kept, wl, wr;
                Eigen::Vector3f removed_pos, kept_pos;
            };
            std::vector<Undo> undo;
            std::vector<std::vector<test::CanonicalTriangle>> states{original};
            for (int step = 0; step < 400 && m.n_faces() > 8; ++step)
            {
                const auto e = Edge(std::uint32_t(splitmix(s) % m.edges_size()));
                if (m.is_deleted(e))
                    continue;
                const Halfedge h = SurfaceMesh::halfedge(e, unsigned(splitmix(s) % 2));
                if (!m.is_collapse_ok(h))
                    continue;
                const Halfedge o = SurfaceMesh::opposite(h);
                Undo u{m.from_vertex(h), m.to_vertex(h), m.is_boundary(h) ? Vertex() : m.to_vertex(m.next(h)),
                       m.is_boundary(o) ? Vertex() : m.to_vertex(m.next(o)), m.position(m.from_vertex(h)),
                       m.position(m.to_vertex(h))};
                m.collapse(h);
                m.set_position(u.kept, 0.5f * (u.removed_pos + u.kept_pos));
                undo.push_back(u);
                states.push_back(test::canonical(m.to_indexed()));
            }
            REQUIRE(undo.size() > 5);
            std::string why;
            for (std::size_t i = undo.size(); i-- > 0;)
            {
                const Undo& u = undo[i];
                CHECK(m.vertex_split(u.kept, u.wl, u.wr, u.removed_pos, u.removed) == u.removed);
                m.set_position(u.kept, u.kept_pos);
                INFO("seed " << seed << " undo " << i);
                REQUIRE_MESSAGE(m.is_valid(&why), why);
                REQUIRE(test::canonical(m.to_indexed()) == states[i]);
            }
            CHECK(test::canonical(m.to_indexed()) == original);
        }
    }

    TEST_CASE("vertex_split refuses wings that do not leave the kept vertex, before any change")
    {
        SurfaceMesh m = build_surface_mesh(grid(4, 4));
        const Vertex v(12); // the grid's centre: interior, valence 6
        REQUIRE(!m.is_boundary(v));
        const Halfedge out = m.halfedge(v), other = m.cw_rotated(m.cw_rotated(m.cw_rotated(out)));
        REQUIRE(m.from_vertex(other) == v);
        const auto before = test::canonical(m.to_indexed());
        const std::size_t vertices = m.vertices_size(), halfedges = m.halfedges_size();
        const Eigen::Vector3f p(2.1f, 2.1f, 0.0f);
        // Towards v instead of away from it, on either side; and a halfedge
        // of another vertex's fan.
        CHECK_THROWS_AS(m.vertex_split(v, SurfaceMesh::opposite(out), other, p), InvalidArgument);
        CHECK_THROWS_AS(m.vertex_split(v, out, SurfaceMesh::opposite(other), p), InvalidArgument);
        CHECK_THROWS_AS(m.vertex_split(v, out, m.next(other), p), InvalidArgument);
        std::string why;
        CHECK_MESSAGE(m.is_valid(&why), why);
        CHECK(m.vertices_size() == vertices);
        CHECK(m.halfedges_size() == halfedges);
        CHECK(test::canonical(m.to_indexed()) == before);
        // The same wings the right way round split v.
        const Vertex nv = m.vertex_split(v, out, other, p);
        CHECK(m.is_valid(&why));
        CHECK(m.find_halfedge(nv, v).is_valid());
        CHECK(m.n_faces() == before.size() + 2);
    }

    TEST_CASE("mesh arrays: large ones are huge-page aligned and keep their contents as they grow")
    {
        using detail::kHugeArrayBytes;
        using detail::kHugePageBytes;
        // Below the threshold: as operator new gives it; from it up, 2 MiB
        // aligned (where huge_mesh_arrays()); every byte of the requested
        // size writable.
        for (const std::size_t bytes : {std::size_t(64), kHugeArrayBytes - 1, kHugeArrayBytes, kHugeArrayBytes + 5})
        {
            auto* p = static_cast<unsigned char*>(detail::allocate_mesh_array(bytes, 4));
            REQUIRE(p != nullptr);
            if (bytes >= kHugeArrayBytes && detail::huge_mesh_arrays())
                CHECK(reinterpret_cast<std::uintptr_t>(p) % kHugePageBytes == 0);
            std::memset(p, 0xa5, bytes);
            CHECK(p[bytes - 1] == 0xa5);
            detail::free_mesh_array(p, bytes, 4);
        }
        // A vector grown by push_back across the threshold (reallocations
        // from operator new to huge pages) keeps every element.
        detail::MeshArray<std::uint32_t> a;
        const std::uint32_t n = std::uint32_t(3 * kHugeArrayBytes / sizeof(std::uint32_t));
        for (std::uint32_t i = 0; i < n; ++i)
            a.push_back(i * 2654435761u);
        bool same = true;
        for (std::uint32_t i = 0; i < n; ++i)
            same = same && a[i] == i * 2654435761u;
        CHECK(same);
        detail::MeshArray<std::uint32_t> b = a; // copies allocate by the same rule
        CHECK(b == a);
        a.clear();
        a.shrink_to_fit();
        CHECK(a.capacity() == 0);
        CHECK_THROWS_AS(a.reserve(std::size_t(-1) / 2), std::length_error);
    }
}
