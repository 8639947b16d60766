// Tests for tools/generators: topology, geometry, determinism, sizing and
// option validation of the synthetic meshes.

#include "core/error.h"
#include "tools/generators/generators.h"

#include <Eigen/Geometry>
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::gen;

namespace {

// ---- a self-contained topology checker --------------------------------------

struct Topology
{
    bool indices_valid = true;   // in range, three distinct per face
    bool edge_manifold = true;   // every edge in 1 or 2 faces, 2 only if opposite
    bool vertex_manifold = true; // every vertex's faces form one fan
    bool finite = true;
    bool no_zero_area = true;
    std::size_t referenced_vertices = 0, edges = 0, boundary_edges = 0, boundary_loops = 0, components = 0;
    long euler = 0;
    double volume = 0.0; // signed; positive when a closed mesh faces outward
    std::vector<double> edge_lengths;

    bool manifold() const { return indices_valid && edge_manifold && vertex_manifold; }
    bool closed() const { return manifold() && boundary_edges == 0; }
};

Eigen::Vector3d pos(const IndexedMesh& m, std::uint32_t v) { return m.positions[v].cast<double>(); }

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t v)
{
    while (parent[v] != v)
        v = parent[v] = parent[parent[v]];
    return v;
}

Topology analyse(const IndexedMesh& m)
{
    Topology r;
    const std::size_t nv = m.n_vertices();
    for (const auto& p : m.positions)
        r.finite = r.finite && p.allFinite();
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k)
            r.indices_valid = r.indices_valid && t[k] < nv && t[k] != t[(k + 1) % 3];
    if (!r.indices_valid)
        return r;

    // Edges: sort half-edges by undirected key.
    struct HalfEdge
    {
        std::uint64_t key;
        bool forward; // from the smaller to the larger index
        std::uint32_t from, to;
    };
    std::vector<HalfEdge> half;
    half.reserve(3 * m.n_faces());
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = pos(m, t[0]), b = pos(m, t[1]), c = pos(m, t[2]);
        const Eigen::Vector3d n = (b - a).cross(c - a);
        r.no_zero_area = r.no_zero_area && n.norm() > 0.0;
        r.volume += a.dot(b.cross(c)) / 6.0;
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t u = t[k], v = t[(k + 1) % 3];
            half.push_back({(std::uint64_t{std::min(u, v)} << 32) | std::max(u, v), u < v, u, v});
        }
    }
    std::sort(half.begin(), half.end(), [](const HalfEdge& a, const HalfEdge& b) { return a.key < b.key; });
    constexpr std::uint32_t none = ~0u;
    std::vector<std::uint32_t> boundary_next(nv, none);
    for (std::size_t i = 0; i < half.size();) {
        std::size_t j = i;
        while (j < half.size() && half[j].key == half[i].key)
            ++j;
        ++r.edges;
        r.edge_lengths.push_back((pos(m, half[i].from) - pos(m, half[i].to)).norm());
        if (j - i == 1) {
            ++r.boundary_edges;
            if (boundary_next[half[i].from] != none)
                r.vertex_manifold = false; // two boundary edges leave one vertex
            boundary_next[half[i].from] = half[i].to;
        } else if (j - i > 2 || half[i].forward == half[i + 1].forward) {
            r.edge_manifold = false;
        }
        i = j;
    }

    // Fans: around v, face (v, x, y) is the wedge x → y; one fan means the
    // wedges chain into a single path or cycle.
    std::vector<std::uint32_t> start(nv + 1, 0);
    for (const auto& t : m.triangles)
        for (const auto v : t)
            ++start[v + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<std::pair<std::uint32_t, std::uint32_t>> wedge(start[nv]);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k)
            wedge[fill[t[k]]++] = {t[(k + 1) % 3], t[(k + 2) % 3]};
    for (std::size_t v = 0; v < nv; ++v) {
        const auto* w = wedge.data() + start[v];
        const std::size_t n = start[v + 1] - start[v];
        if (n == 0)
            continue;
        ++r.referenced_vertices;
        std::size_t first = 0; // a wedge whose x ends no other wedge, if any
        for (std::size_t i = 0; i < n; ++i)
            if (std::none_of(w, w + n, [&](const auto& o) { return o.second == w[i].first; }))
                first = i;
        std::size_t visited = 1;
        for (std::uint32_t y = w[first].second; visited <= n; ++visited) {
            const auto* next = std::find_if(w, w + n, [&](const auto& o) { return o.first == y; });
            if (next == w + n || next == w + first)
                break;
            y = next->second;
        }
        if (visited != n)
            r.vertex_manifold = false;
    }

    // Boundary loops.
    std::vector<std::uint8_t> seen(nv, 0);
    for (std::size_t v = 0; v < nv; ++v) {
        if (boundary_next[v] == none || seen[v])
            continue;
        ++r.boundary_loops;
        for (std::uint32_t u = static_cast<std::uint32_t>(v); u != none && !seen[u]; u = boundary_next[u])
            seen[u] = 1;
    }

    // Components (over referenced vertices).
    std::vector<std::uint32_t> parent(nv);
    std::iota(parent.begin(), parent.end(), 0u);
    for (const auto& t : m.triangles)
        for (int k = 1; k < 3; ++k)
            parent[find_root(parent, t[k])] = find_root(parent, t[0]);
    for (std::size_t v = 0; v < nv; ++v)
        if (start[v + 1] > start[v] && find_root(parent, static_cast<std::uint32_t>(v)) == v)
            ++r.components;

    r.euler = static_cast<long>(r.referenced_vertices) - static_cast<long>(r.edges) + static_cast<long>(m.n_faces());
    return r;
}

/// Checks every generator promises: valid, finite, no zero-area faces, no
/// unreferenced vertices, 2-manifold, memory reserved exactly.
void check_basic(const IndexedMesh& m, const Topology& t)
{
    CHECK(m.n_faces() > 0);
    CHECK(t.indices_valid);
    CHECK(t.finite);
    CHECK(t.no_zero_area);
    CHECK(t.referenced_vertices == m.n_vertices());
    CHECK(t.edge_manifold);
    CHECK(t.vertex_manifold);
    // reserve(n) allocates exactly n in libstdc++ and libc++.
    CHECK(m.positions.capacity() == m.positions.size());
    CHECK(m.triangles.capacity() == m.triangles.size());
}

double median(std::vector<double> v)
{
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

double length_ratio(const Topology& t)
{
    const auto [lo, hi] = std::minmax_element(t.edge_lengths.begin(), t.edge_lengths.end());
    return *hi / *lo;
}

bool identical(const IndexedMesh& a, const IndexedMesh& b)
{
    return a.n_vertices() == b.n_vertices() && a.n_faces() == b.n_faces() &&
           std::memcmp(a.positions.data(), b.positions.data(), a.n_vertices() * sizeof(Eigen::Vector3f)) == 0 &&
           a.triangles == b.triangles;
}

} // namespace

TEST_SUITE("generators")
{
    // The checker itself must be able to fail.
    TEST_CASE("topology checker detects defects")
    {
        IndexedMesh tet;
        tet.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
        auto t = analyse(tet);
        CHECK(t.closed());
        CHECK(t.euler == 2);
        CHECK(t.volume == doctest::Approx(1.0 / 6));

        IndexedMesh flipped = tet;
        std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
        CHECK_FALSE(analyse(flipped).edge_manifold);

        IndexedMesh open = tet;
        open.triangles.pop_back();
        t = analyse(open);
        CHECK(t.manifold());
        CHECK(t.boundary_loops == 1);
        CHECK(t.euler == 1);

        // Two triangles sharing only a vertex: a bow-tie.
        IndexedMesh bowtie;
        bowtie.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
        bowtie.triangles = {{0, 1, 2}, {0, 3, 4}};
        t = analyse(bowtie);
        CHECK_FALSE(t.vertex_manifold);

        IndexedMesh flat = tet;
        flat.positions[2] = {0.5f, 0, 0}; // face {0, 2, 1} becomes collinear
        CHECK_FALSE(analyse(flat).no_zero_area);
    }

    TEST_CASE("cube: even grid, watertight, genus 0")
    {
        const IndexedMesh m = make_cube({});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(m.n_faces() == 12 * 20 * 20);
        CHECK(m.n_vertices() == 6 * 20 * 20 + 2);
        CHECK(t.closed());
        CHECK(t.euler == 2);
        CHECK(t.components == 1);
        CHECK(t.volume == doctest::Approx(1.0).epsilon(1e-5));
        const double h = 1.0 / 20;
        for (const double len : t.edge_lengths) {
            const bool grid = std::abs(len - h) < 1e-6 || std::abs(len - h * std::sqrt(2.0)) < 1e-6;
            CHECK_MESSAGE(grid, "edge length " << len);
            if (!grid)
                break;
        }
        for (const auto& p : m.positions)
            CHECK(p.cwiseAbs().maxCoeff() == 0.5f); // on the surface
    }

    TEST_CASE("cube: n = 1 and other sizes")
    {
        for (const int n : {1, 2, 7}) {
            const IndexedMesh m = make_cube({.size = 3.0f, .n = n});
            const Topology t = analyse(m);
            check_basic(m, t);
            CHECK(t.closed());
            CHECK(t.euler == 2);
            CHECK(m.n_vertices() == std::size_t(6 * n * n + 2));
            CHECK(t.volume == doctest::Approx(27.0).epsilon(1e-5));
        }
    }

    TEST_CASE("cube: uneven spacing varies edge lengths widely, still closed")
    {
        const IndexedMesh m = make_cube({.uneven = true});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(t.closed());
        CHECK(t.euler == 2);
        CHECK(t.components == 1);
        CHECK(t.volume == doctest::Approx(1.0).epsilon(1e-5));
        CHECK(length_ratio(t) > 4.0);
        for (const auto& p : m.positions)
            CHECK(p.cwiseAbs().maxCoeff() == 0.5f);
        CHECK_FALSE(identical(m, make_cube({.uneven = true, .seed = 2})));
    }

    TEST_CASE("blob: closed genus-0 marching-tetrahedra surface with short edges")
    {
        const IndexedMesh m = make_blob({});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(t.closed());
        CHECK(t.euler == 2);
        CHECK(t.components == 1);
        CHECK(t.volume > 0.0);
        const auto [lo, hi] = std::minmax_element(t.edge_lengths.begin(), t.edge_lengths.end());
        CHECK(*lo / median(t.edge_lengths) < 0.1);
        CHECK(*hi < 2.0 * std::sqrt(3.0) / 64); // no edge longer than a cell diagonal, twice
        for (const auto& p : m.positions)
            CHECK(p.cwiseAbs().maxCoeff() < 0.5f);
    }

    TEST_CASE("blob: watertight across resolutions and seeds")
    {
        for (const int res : {4, 7, 10, 13, 32, 50})
            for (const std::uint64_t seed : {1, 2, 3, 42})
                for (const int bumps : {0, 6, 20}) {
                    CAPTURE(res);
                    CAPTURE(seed);
                    CAPTURE(bumps);
                    const IndexedMesh m = make_blob({.resolution = res, .bumps = bumps, .seed = seed});
                    const Topology t = analyse(m);
                    check_basic(m, t);
                    CHECK(t.closed()); // at any resolution
                    CHECK(t.volume > 0.0);
                    if (res >= 10) { // coarser grids may pinch or bridge thin bumps
                        CHECK(t.components == 1);
                        CHECK(t.euler == 2);
                    }
                }
        const IndexedMesh ball = make_blob({.bumps = 0});
        CHECK(analyse(ball).euler == 2);
    }

    TEST_CASE("range image: manifold with holes and discontinuity slits")
    {
        const IndexedMesh m = make_range_image({});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(t.boundary_edges > 0);
        CHECK(t.boundary_loops >= 3);
        CHECK(t.components >= 1);
        CHECK(m.n_faces() < 2u * 319 * 239);
        CHECK(m.n_faces() > 2u * 319 * 239 * 8 / 10);
        // Every face was seen from the sensor: its normal has a component
        // towards it (view direction (0, -0.6, -0.8)).
        const Eigen::Vector3d to_sensor(0, 0.6, 0.8);
        std::size_t facing = 0;
        for (const auto& f : m.triangles)
            facing += (pos(m, f[1]) - pos(m, f[0])).cross(pos(m, f[2]) - pos(m, f[0])).dot(to_sensor) > 0.0;
        CHECK(facing == m.n_faces());
    }

    TEST_CASE("range image: options change the result as documented")
    {
        const Topology plain = analyse(make_range_image({.holes = 0}));
        const Topology holey = analyse(make_range_image({.holes = 8}));
        CHECK(holey.boundary_loops > plain.boundary_loops);
        const IndexedMesh noisy = make_range_image({.width = 64, .height = 48, .noise = 0.3f});
        check_basic(noisy, analyse(noisy));
        const IndexedMesh tiny = make_range_image({.width = 2, .height = 2});
        CHECK(tiny.n_faces() <= 2);
        // Without a discontinuity threshold worth the name, more survives.
        CHECK(make_range_image({.discontinuity_factor = 100.0f}).n_faces() > make_range_image({}).n_faces());
    }

    TEST_CASE("terrain: a disc with one boundary loop")
    {
        const IndexedMesh m = make_terrain({.size = 129});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(m.n_vertices() == 129u * 129);
        CHECK(m.n_faces() == 2u * 128 * 128);
        CHECK(t.euler == 1);
        CHECK(t.boundary_loops == 1);
        CHECK(t.components == 1);
        float zmin = 1e9f, zmax = -1e9f;
        for (const auto& p : m.positions) {
            zmin = std::min(zmin, p.z());
            zmax = std::max(zmax, p.z());
            CHECK(std::abs(p.x()) <= 0.5f);
            CHECK(std::abs(p.y()) <= 0.5f);
        }
        CHECK(zmin == 0.0f);
        CHECK(zmax == doctest::Approx(0.15f));
        for (const auto& f : m.triangles) // CCW from above
            CHECK((pos(m, f[1]) - pos(m, f[0])).cross(pos(m, f[2]) - pos(m, f[0])).z() > 0.0);
        CHECK_FALSE(identical(m, make_terrain({.size = 129, .ridge = 0.0f})));
    }

    TEST_CASE("sphere: closed, on the analytic surface")
    {
        const IndexedMesh m = make_sphere({.radius = 2.0f, .frequency = 20});
        const Topology t = analyse(m);
        check_basic(m, t);
        CHECK(m.n_faces() == 20u * 400);
        CHECK(m.n_vertices() == 10u * 400 + 2);
        CHECK(t.closed());
        CHECK(t.euler == 2);
        CHECK(t.components == 1);
        CHECK(t.volume > 0.0);
        for (const auto& p : m.positions)
            CHECK(p.norm() == doctest::Approx(2.0f).epsilon(1e-6));
        CHECK(length_ratio(t) < 1.5);

        const SphereOptions bumpy{.frequency = 30, .bump_amplitude = 0.3f, .unevenness = 4.0f, .seed = 7};
        const IndexedMesh b = make_sphere(bumpy);
        const Topology tb = analyse(b);
        check_basic(b, tb);
        CHECK(tb.closed());
        CHECK(tb.euler == 2);
        CHECK(tb.volume > 0.0);
        CHECK(length_ratio(tb) > 4.0);
        double worst = 0.0;
        for (const auto& p : b.positions)
            worst = std::max(worst, double(std::abs(p.norm() - sphere_surface_radius(bumpy, p))));
        CHECK(worst < 1e-5);
        for (const int f : {1, 2, 3})
            CHECK(analyse(make_sphere({.frequency = f})).closed());
    }

    TEST_CASE("sphere: a million triangles")
    {
        const IndexedMesh m = make_sphere({.frequency = 224, .bump_amplitude = 0.1f, .unevenness = 4.0f});
        CHECK(m.n_faces() == 1003520);
        CHECK(static_cast<long>(m.n_vertices()) - static_cast<long>(m.n_faces()) / 2 == 2); // χ of a closed mesh
    }

    TEST_CASE("determinism: same options, identical bytes")
    {
        CHECK(identical(make_cube({.n = 9, .uneven = true, .seed = 5}), make_cube({.n = 9, .uneven = true, .seed = 5})));
        CHECK(identical(make_blob({.resolution = 24, .seed = 5}), make_blob({.resolution = 24, .seed = 5})));
        CHECK(identical(make_range_image({.width = 80, .height = 60, .noise = 0.1f, .seed = 5}),
                        make_range_image({.width = 80, .height = 60, .noise = 0.1f, .seed = 5})));
        CHECK(identical(make_terrain({.size = 65, .seed = 5}), make_terrain({.size = 65, .seed = 5})));
        CHECK(identical(make_sphere({.frequency = 9, .bump_amplitude = 0.2f, .unevenness = 3.0f, .seed = 5}),
                        make_sphere({.frequency = 9, .bump_amplitude = 0.2f, .unevenness = 3.0f, .seed = 5})));
        // and the seed matters
        CHECK_FALSE(identical(make_blob({.resolution = 24, .seed = 5}), make_blob({.resolution = 24, .seed = 6})));
        CHECK_FALSE(identical(make_range_image({.width = 80, .height = 60, .seed = 5}),
                              make_range_image({.width = 80, .height = 60, .seed = 6})));
        CHECK_FALSE(identical(make_terrain({.size = 65, .seed = 5}), make_terrain({.size = 65, .seed = 6})));
    }

    TEST_CASE("make_sample: every kind lands near the requested size")
    {
        CHECK(sample_kinds() == std::vector<std::string>{"cube", "blob", "range", "terrain", "sphere"});
        for (const auto& kind : sample_kinds())
            for (const std::size_t target : {1000u, 100000u}) {
                CAPTURE(kind);
                CAPTURE(target);
                const IndexedMesh m = make_sample(kind, target, 3);
                const double ratio = double(m.n_faces()) / double(target);
                CHECK(ratio > 1.0 / 1.5);
                CHECK(ratio < 1.5);
                if (target == 1000u) {
                    const Topology t = analyse(m);
                    check_basic(m, t);
                    CHECK(identical(m, make_sample(kind, target, 3)));
                }
            }
        CHECK_THROWS_AS(make_sample("teapot", 1000, 1), InvalidArgument);
        try {
            make_sample("teapot", 1000, 1);
        } catch (const InvalidArgument& e) {
            const std::string what = e.what();
            CHECK(what.find("teapot") != std::string::npos);
            for (const auto& kind : sample_kinds())
                CHECK(what.find(kind) != std::string::npos);
        }
        CHECK_THROWS_AS(make_sample("cube", 0, 1), InvalidArgument);
    }

    TEST_CASE("invalid options throw InvalidArgument")
    {
        const float nan = std::nanf("");
        CHECK_THROWS_AS(make_cube({.n = 0}), InvalidArgument);
        CHECK_THROWS_AS(make_cube({.n = -3}), InvalidArgument);
        CHECK_THROWS_AS(make_cube({.size = 0.0f}), InvalidArgument);
        CHECK_THROWS_AS(make_cube({.size = nan}), InvalidArgument);
        CHECK_THROWS_AS(make_cube({.uneven_ratio = 0.5f}), InvalidArgument);
        CHECK_THROWS_AS(make_cube({.n = 100000}), InvalidArgument); // 1.2e11 triangles
        CHECK_THROWS_AS(make_blob({.resolution = 3}), InvalidArgument);
        CHECK_THROWS_AS(make_blob({.resolution = 5000}), InvalidArgument);
        CHECK_THROWS_AS(make_blob({.size = -1.0f}), InvalidArgument);
        CHECK_THROWS_AS(make_blob({.bumps = -1}), InvalidArgument);
        CHECK_THROWS_AS(make_blob({.bumps = 21}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.width = 1}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.width = 100000, .height = 100000}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.discontinuity_factor = 1.0f}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.holes = -1}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.hole_radius = nan}), InvalidArgument);
        CHECK_THROWS_AS(make_range_image({.noise = 2.0f}), InvalidArgument);
        CHECK_THROWS_AS(make_terrain({.size = 1}), InvalidArgument);
        CHECK_THROWS_AS(make_terrain({.size = 50000}), InvalidArgument); // 5e9 triangles
        CHECK_THROWS_AS(make_terrain({.roughness = 1.0f}), InvalidArgument);
        CHECK_THROWS_AS(make_terrain({.extent = nan}), InvalidArgument);
        CHECK_THROWS_AS(make_terrain({.height = -0.1f}), InvalidArgument);
        CHECK_THROWS_AS(make_sphere({.frequency = 0}), InvalidArgument);
        CHECK_THROWS_AS(make_sphere({.frequency = 10000}), InvalidArgument); // 2e9 triangles
        CHECK_THROWS_AS(make_sphere({.radius = nan}), InvalidArgument);
        CHECK_THROWS_AS(make_sphere({.bump_amplitude = 0.9f}), InvalidArgument);
        CHECK_THROWS_AS(make_sphere({.unevenness = 0.5f}), InvalidArgument);
        CHECK_THROWS_AS(sphere_surface_radius({}, Eigen::Vector3f::Zero()), InvalidArgument);
    }
}
