// Metrics on hand-made meshes with answers known in closed form, and on the
// real meshes of ../shared/data against the values in its README.
#include "tests/test_meshes.h"
#include "core/error.h"
#include "core/indexed_mesh.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/histogram_svg.h"
#include "core/metrics/quality.h"
#include "core/metrics/topology.h"
#include "core/surface_mesh.h"
#include "test_data.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace meshres;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

using test::grid;

IndexedMesh torus(int n, int m, double R = 2.0, double r = 0.5)
{
    IndexedMesh t;
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < n; ++i)
        {
            const double u = 2 * std::numbers::pi * i / n, w = 2 * std::numbers::pi * j / m;
            t.positions.emplace_back(float((R + r * std::cos(w)) * std::cos(u)),
                                     float((R + r * std::cos(w)) * std::sin(u)), float(r * std::sin(w)));
        }
    const auto v = [&](int i, int j) { return std::uint32_t((j % m) * n + (i % n)); };
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < n; ++i)
        {
            t.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
            t.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
        }
    return t;
}

IndexedMesh tetrahedron()
{
    IndexedMesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
    return m;
}

using test::uv_sphere;

IndexedMesh append(IndexedMesh a, const IndexedMesh& b, const Vector3f& shift = Vector3f::Zero())
{
    const auto base = std::uint32_t(a.positions.size());
    for (const Vector3f& p : b.positions)
        a.positions.push_back(p + shift);
    for (const Triangle& t : b.triangles)
        a.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    return a;
}

// Tiny OFF reader for the shared meshes (the project's readers are written
// elsewhere): "OFF", counts, vertices, polygons fan-triangulated, '#' comments.
bool load_off(const std::string& path, IndexedMesh& m)
{
    std::ifstream in(path);
    std::stringstream clean;
    for (std::string line; std::getline(in, line);)
        clean << line.substr(0, line.find('#')) << '\n';
    std::string magic;
    std::size_t nv = 0, nf = 0, ne = 0;
    if (!(clean >> magic) || magic != "OFF" || !(clean >> nv >> nf >> ne))
        return false;
    m = {};
    m.positions.resize(nv);
    for (auto& p : m.positions)
        if (!(clean >> p.x() >> p.y() >> p.z()))
            return false;
    for (std::size_t f = 0; f < nf; ++f)
    {
        std::size_t k = 0;
        if (!(clean >> k) || k < 3)
            return false;
        std::vector<std::uint32_t> idx(k);
        for (auto& i : idx)
            if (!(clean >> i))
                return false;
        for (std::size_t c = 1; c + 1 < k; ++c)
            m.triangles.push_back({idx[0], idx[c], idx[c + 1]});
        std::string rest;
        std::getline(clean, rest); // optional colour
    }
    return true;
}

// Balanced-tag check good enough for the SVG we write: no attributes contain '<' or '>'.
bool balanced_xml(const std::string& s, std::string& why)
{
    std::vector<std::string> open;
    for (std::size_t i = s.find('<'); i != std::string::npos; i = s.find('<', i + 1))
    {
        const std::size_t close = s.find('>', i);
        if (close == std::string::npos)
            return why = "unterminated tag", false;
        const std::string tag = s.substr(i + 1, close - i - 1);
        if (tag.empty())
            return why = "empty tag", false;
        if (tag[0] == '?' || tag[0] == '!')
            continue;
        if (tag[0] == '/')
        {
            if (open.empty() || open.back() != tag.substr(1))
                return why = "mismatched </" + tag.substr(1) + ">", false;
            open.pop_back();
            continue;
        }
        if (tag.back() == '/')
            continue;
        open.push_back(tag.substr(0, tag.find_first_of(" \t\n")));
    }
    if (!open.empty())
        return why = "unclosed <" + open.back() + ">", false;
    // Every '&' starts an entity.
    for (std::size_t i = s.find('&'); i != std::string::npos; i = s.find('&', i + 1))
        if (s.find(';', i) == std::string::npos || s.find(';', i) - i > 6)
            return why = "bare &", false;
    return true;
}

std::size_t count(const std::string& hay, const std::string& needle)
{
    std::size_t n = 0;
    for (std::size_t i = hay.find(needle); i != std::string::npos; i = hay.find(needle, i + 1))
        ++n;
    return n;
}

std::string g6(double x)
{
    char b[64];
    std::snprintf(b, sizeof b, "%.6g", x);
    return b;
}

} // namespace

TEST_SUITE("metrics")
{
    // ---- edge statistics ------------------------------------------------------
    TEST_CASE("edge_length_stats: unit square in two triangles")
    {
        const IndexedMesh sq = grid(1, 1);
        const auto e = unique_edges(sq);
        CHECK(e.size() == 5); // the diagonal is shared, counted once
        const EdgeLengthStats s = edge_length_stats(sq);
        CHECK(s.count == 5);
        CHECK(s.min == doctest::Approx(1.0));
        CHECK(s.q1 == doctest::Approx(1.0));
        CHECK(s.median == doctest::Approx(1.0));
        CHECK(s.q3 == doctest::Approx(1.0));
        CHECK(s.max == doctest::Approx(std::sqrt(2.0)));
        CHECK(s.mean == doctest::Approx((4 + std::sqrt(2.0)) / 5));
        CHECK(s.spread == doctest::Approx(0.0));
    }

    TEST_CASE("edge_length_stats: quartiles follow type 7 (linear interpolation)")
    {
        // {1, 2, 3, 4}: h = 3p -> Q1 = 1.75, median 2.5, Q3 = 3.25 (type 6 would give 1.25 / 3.75).
        const std::vector<double> four = {4, 1, 3, 2};
        const EdgeLengthStats s = edge_length_stats(std::span<const double>(four));
        CHECK(s.q1 == doctest::Approx(1.75));
        CHECK(s.median == doctest::Approx(2.5));
        CHECK(s.q3 == doctest::Approx(3.25));
        CHECK(s.spread == doctest::Approx(1.5));

        // A 3-4-5 triangle: edges 3, 4, 5.
        IndexedMesh t;
        t.positions = {{0, 0, 0}, {3, 0, 0}, {0, 4, 0}};
        t.triangles = {{0, 1, 2}};
        const EdgeLengthStats r = edge_length_stats(t);
        CHECK(r.count == 3);
        CHECK(r.q1 == doctest::Approx(3.5));
        CHECK(r.median == doctest::Approx(4.0));
        CHECK(r.q3 == doctest::Approx(4.5));
        CHECK(r.relative_spread() == doctest::Approx(0.25));

        // Selection-based quantiles equal the textbook formula on a sorted copy.
        std::mt19937_64 rng(1);
        std::lognormal_distribution<double> d(0.0, 0.7);
        for (int n : {1, 2, 5, 100, 1001})
        {
            std::vector<double> v(n);
            for (double& x : v)
                x = d(rng);
            std::vector<double> sorted = v;
            std::sort(sorted.begin(), sorted.end());
            for (double p : {0.0, 0.25, 0.5, 0.75, 1.0})
            {
                const double h = (n - 1) * p;
                const auto k = std::size_t(std::floor(h));
                const double want = k + 1 < sorted.size() ? sorted[k] + (h - k) * (sorted[k + 1] - sorted[k]) : sorted[k];
                std::vector<double> w = v;
                CHECK(quantile_type7(w, p) == doctest::Approx(want).epsilon(1e-15));
            }
        }
        CHECK(edge_length_stats(std::span<const double>()).count == 0);
        std::vector<double> one = {1.0};
        CHECK_THROWS_AS(quantile_type7(one, 1.5), InvalidArgument);
    }

    TEST_CASE("edge_length_stats of a halfedge mesh with removed elements equals that of its indexed mesh")
    {
        // Collapses leave deleted edges in the arrays; the SurfaceMesh
        // overload must skip them and count each live edge once.
        SurfaceMesh m = build_surface_mesh(test::uv_sphere(12, 24));
        std::mt19937 rng(5);
        int collapsed = 0;
        for (int tries = 0; tries < 400 && collapsed < 60; ++tries)
        {
            const Halfedge h(std::uint32_t(rng() % m.halfedges_size()));
            if (m.is_deleted(SurfaceMesh::edge(h)) || !m.is_collapse_ok(h))
                continue;
            m.collapse(h);
            ++collapsed;
        }
        REQUIRE(collapsed == 60);
        REQUIRE(m.edges_size() > m.n_edges());
        const EdgeLengthStats a = edge_length_stats(m), b = edge_length_stats(m.to_indexed());
        CHECK(a.count == m.n_edges());
        CHECK(a.count == b.count);
        CHECK(a.min == b.min);
        CHECK(a.q1 == b.q1);
        CHECK(a.median == b.median);
        CHECK(a.q3 == b.q3);
        CHECK(a.max == b.max);
        CHECK(a.mean == doctest::Approx(b.mean).epsilon(1e-12));
    }

    TEST_CASE("edge_lengths: repeated-index faces add no zero-length edge; bad indices throw")
    {
        IndexedMesh m = grid(1, 1);
        m.triangles.push_back({0, 0, 1});
        CHECK(edge_lengths(m).size() == 5);
        m.triangles.push_back({0, 1, 99});
        CHECK_THROWS_AS(edge_lengths(m), InvalidArgument);
    }

    // ---- topology -------------------------------------------------------------
    TEST_CASE("topology: tetrahedron")
    {
        const TopologySummary t = topology_summary(tetrahedron());
        CHECK(t.vertices == 4);
        CHECK(t.edges == 6);
        CHECK(t.faces == 4);
        CHECK(t.euler == 2);
        CHECK(t.boundary_loops == 0);
        CHECK(t.components == 1);
        CHECK(t.genus == 0);
        CHECK(t.manifold());
        CHECK(t.closed());
        CHECK(t.nonmanifold_edges == 0);
        CHECK(t.nonmanifold_vertices == 0);
    }

    TEST_CASE("topology: torus grid has χ = 0 and genus 1")
    {
        const TopologySummary t = topology_summary(torus(12, 8));
        CHECK(t.vertices == 96);
        CHECK(t.edges == 288);
        CHECK(t.faces == 192);
        CHECK(t.euler == 0);
        CHECK(t.boundary_loops == 0);
        CHECK(t.genus == 1);
    }

    TEST_CASE("topology: grid with a hole has two boundary loops")
    {
        const TopologySummary t = topology_summary(grid(3, 3, 1, 1, 0, [](int i, int j) { return !(i == 1 && j == 1); }));
        CHECK(t.boundary_loops == 2);
        CHECK(t.boundary_edges == 16);
        CHECK(t.euler == 0);
        CHECK(t.components == 1);
        CHECK(t.genus == 0);
        const TopologySummary disk = topology_summary(grid(3, 3));
        CHECK(disk.boundary_loops == 1);
        CHECK(disk.euler == 1);
    }

    TEST_CASE("topology: two disjoint components; isolated vertices are not components")
    {
        IndexedMesh two = append(tetrahedron(), tetrahedron(), Vector3f(5, 0, 0));
        two.positions.emplace_back(9.f, 9.f, 9.f); // isolated
        const TopologySummary t = topology_summary(two);
        CHECK(t.components == 2);
        CHECK(t.euler == 4);
        CHECK(t.genus == 0);
        CHECK(t.vertices == 8);
        CHECK(t.isolated_vertices == 1);
    }

    TEST_CASE("topology: bowtie has one non-manifold vertex")
    {
        IndexedMesh b;
        b.positions = {{0, 0, 0}, {1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}};
        b.triangles = {{0, 2, 1}, {0, 3, 4}};
        const TopologySummary t = topology_summary(b);
        CHECK(t.nonmanifold_vertices == 1);
        CHECK(t.nonmanifold_edges == 0);
        CHECK(t.components == 2);     // edge-connected
        CHECK(t.boundary_loops == 2); // one per triangle, not one through the shared vertex
        CHECK(t.genus == -1);
        CHECK_FALSE(t.manifold());
    }

    TEST_CASE("topology: three faces on one edge")
    {
        IndexedMesh m;
        m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, -1, 0}, {0.5, 0, 1}};
        m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
        const TopologySummary t = topology_summary(m);
        CHECK(t.nonmanifold_edges == 1);
        CHECK(t.inconsistently_oriented_edges == 0);
        CHECK(t.edges == 7);
        CHECK(t.components == 1);
        CHECK(t.genus == -1);
    }

    TEST_CASE("topology: a figure-eight boundary (two holes touching at a vertex) is one loop")
    {
        // 4 × 4 grid without quads (1,1) and (2,2), which share only the vertex (2,2).
        const IndexedMesh m = grid(4, 4, 1, 1, 0, [](int i, int j) { return !((i == 1 && j == 1) || (i == 2 && j == 2)); });
        const TopologySummary t = topology_summary(m);
        CHECK(t.nonmanifold_vertices == 1);
        CHECK(t.boundary_edges == 16 + 8);
        // Outer square + the figure-eight; splitting the pinch vertex gives a
        // disk with one hole: χ = 25 + 1 - 54 + 28 = 0 = 2 - b.
        CHECK(t.euler == -1);
        CHECK(t.boundary_loops == 2);
        // The same holes apart are two loops.
        const IndexedMesh apart =
            grid(5, 5, 1, 1, 0, [](int i, int j) { return !((i == 1 && j == 1) || (i == 3 && j == 3)); });
        CHECK(topology_summary(apart).boundary_loops == 3);
        CHECK(topology_summary(apart).nonmanifold_vertices == 0);
        CHECK(topology_summary(apart).genus == 0);
    }

    TEST_CASE("topology: orientation — a flipped face, a Möbius strip")
    {
        IndexedMesh tet = tetrahedron();
        std::swap(tet.triangles[0][1], tet.triangles[0][2]);
        const TopologySummary t = topology_summary(tet);
        CHECK(t.inconsistently_oriented_edges == 3);
        CHECK(t.nonmanifold_edges == 3);
        CHECK(t.orientable); // flipping the face back repairs it
        CHECK(t.genus == 0);

        // Strip of 6 quads whose ends are glued with a half twist.
        IndexedMesh mob;
        const int n = 6;
        for (int i = 0; i < n; ++i)
        {
            const double u = 2 * std::numbers::pi * i / n;
            for (const double w : {-0.3, 0.3})
                mob.positions.emplace_back(float((1 + w * std::cos(u / 2)) * std::cos(u)),
                                           float((1 + w * std::cos(u / 2)) * std::sin(u)), float(w * std::sin(u / 2)));
        }
        for (int i = 0; i < n; ++i)
        {
            const std::uint32_t a = 2 * i, b = 2 * i + 1;
            std::uint32_t c = 2 * ((i + 1) % n), d = c + 1;
            if (i == n - 1)
                std::swap(c, d); // the half twist
            mob.triangles.push_back({a, c, d});
            mob.triangles.push_back({a, d, b});
        }
        const TopologySummary m = topology_summary(mob);
        CHECK_FALSE(m.orientable);
        CHECK(m.genus == -1);
        CHECK(m.boundary_loops == 1);
        CHECK(m.euler == 0);
    }

    TEST_CASE("topology: repeated-index faces are counted apart")
    {
        IndexedMesh m = tetrahedron();
        m.triangles.push_back({0, 0, 1});
        const TopologySummary t = topology_summary(m);
        CHECK(t.degenerate_faces == 1);
        CHECK(t.faces == 4);
        CHECK(t.euler == 2);
        CHECK(topology_summary(IndexedMesh{}).components == 0);
    }

    // ---- quality ----------------------------------------------------------------
    TEST_CASE("triangle_quality: equilateral, right and skinny triangles")
    {
        IndexedMesh eq;
        eq.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, float(std::sqrt(3.0) / 2), 0}};
        eq.triangles = {{0, 1, 2}};
        const QualityStats e = triangle_quality(eq);
        CHECK(e.min_angle_deg == doctest::Approx(60.0).epsilon(1e-5));
        CHECK(e.max_angle_deg == doctest::Approx(60.0).epsilon(1e-5));
        CHECK(e.small_angle_fraction == 0.0);

        // Isosceles with base 1 and height 0.05: base angles atan(0.1).
        IndexedMesh sk;
        sk.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 0.05f, 0}, {0, 1, 0}};
        sk.triangles = {{0, 1, 2}, {0, 1, 3}, {2, 2, 3}};
        const QualityStats s = triangle_quality(sk);
        const double base = std::atan(0.1) * 180 / std::numbers::pi;
        CHECK(s.faces == 3);
        CHECK(s.degenerate_faces == 1);
        CHECK(s.min_angle_deg == doctest::Approx(base).epsilon(1e-5));
        CHECK(s.max_angle_deg == doctest::Approx(180 - 2 * base).epsilon(1e-5));
        CHECK(s.small_angle_fraction == doctest::Approx(0.5)); // the skinny one of two
        CHECK(s.mean_min_angle_deg == doctest::Approx((base + 45) / 2).epsilon(1e-5));
    }

    TEST_CASE("count_flipped_faces: reversed faces are found, a different tessellation has none")
    {
        const IndexedMesh ref = uv_sphere(30, 60);
        IndexedMesh res = uv_sphere(17, 33);
        CHECK(count_flipped_faces(res, ref) == 0);
        for (std::size_t f : {3u, 100u, 200u, 301u, 400u})
            std::swap(res.triangles[f][1], res.triangles[f][2]);
        CHECK(count_flipped_faces(res, ref) == 5);
        // With a 0° tolerance every face whose normal differs at all counts.
        CHECK(count_flipped_faces(res, ref, FlipOptions{0.0, 1}) > res.n_faces() / 2);
        CHECK_THROWS_AS(count_flipped_faces(res, ref, FlipOptions{200.0, 1}), InvalidArgument);
    }

    // ---- Hausdorff ----------------------------------------------------------------
    TEST_CASE("hausdorff: identical meshes are at distance 0")
    {
        const IndexedMesh s = uv_sphere(12, 24);
        const HausdorffResult r = hausdorff(s, s);
        CHECK(r.distance < 1e-12); // rounding of the sample points only
        CHECK(r.mean_a_to_b < 1e-12);
        CHECK(r.forward.face_samples >= s.n_faces());
    }

    TEST_CASE("hausdorff: unit square vs a copy shifted by 0.1 along z")
    {
        const IndexedMesh a = grid(1, 1), b = grid(1, 1, 1, 1, 0.1);
        const HausdorffResult r = hausdorff(a, b);
        const double d = double(0.1f);
        CHECK(r.a_to_b == doctest::Approx(d).epsilon(1e-12));
        CHECK(r.b_to_a == doctest::Approx(d).epsilon(1e-12));
        CHECK(r.mean_a_to_b == doctest::Approx(d).epsilon(1e-12));
        CHECK(r.distance == doctest::Approx(d).epsilon(1e-12));
    }

    TEST_CASE("hausdorff: a fine grid and a coarse grid of the same plane")
    {
        const IndexedMesh fine = grid(40, 30, 2.0, 1.5), coarse = grid(3, 2, 2.0, 1.5);
        const HausdorffResult r = hausdorff(fine, coarse);
        CHECK(r.distance < 1e-6);
    }

    TEST_CASE("hausdorff: mean of the distance to a tilted plane")
    {
        // From (x, y, 0) on the unit square to the plane z = x: x / √2. Mean 1/(2√2), max 1/√2.
        IndexedMesh tilted = grid(1, 1, 3.0, 3.0);
        for (Vector3f& p : tilted.positions)
        {
            p.x() -= 1.f;
            p.y() -= 1.f;
            p.z() = p.x();
        }
        // Uneven faces (x -> x², small near x = 0 where the distance is small) so that an
        // estimator that did not weight faces by area would be biased low.
        IndexedMesh square = grid(8, 8);
        for (Vector3f& p : square.positions)
            p.x() = p.x() * p.x();
        const TriangleBvh bvh(tilted);
        const DirectedHausdorff d = directed_hausdorff(square, tilted, bvh);
        CHECK(d.max == doctest::Approx(1 / std::sqrt(2.0)).epsilon(1e-6));
        CHECK(d.mean == doctest::Approx(1 / (2 * std::sqrt(2.0))).epsilon(2e-3));
    }

    TEST_CASE("hausdorff: every face gets a sample, even when the budget is one per face")
    {
        // One big face and many tiny ones: proportional allocation alone would skip the tiny ones.
        IndexedMesh m = grid(30, 30, 0.01, 0.01);
        const auto base = std::uint32_t(m.positions.size());
        m.positions.insert(m.positions.end(), {{0, 0, 1}, {10, 0, 1}, {0, 10, 1}});
        m.triangles.push_back({base, base + 1, base + 2});
        HausdorffOptions o;
        o.min_samples = 0;
        o.max_samples = m.n_faces();
        const TriangleBvh bvh(m);
        const DirectedHausdorff d = directed_hausdorff(m, m, bvh, o);
        CHECK(d.face_samples == m.n_faces());
        CHECK(d.rounds == 1);
        CHECK(std::isfinite(d.mean));
        CHECK(d.mean < 1e-9);
    }

    TEST_CASE("hausdorff: one sphere vertex pushed out by d")
    {
        const IndexedMesh b = uv_sphere(30, 60);
        IndexedMesh a = b;
        const std::uint32_t k = 1 + 14 * 60 + 7; // a vertex near the equator
        const double d = 0.05;
        a.positions[k] *= float(1 + d); // radial: inside the normal cone of the convex polyhedron
        const double pushed = (a.positions[k].cast<double>() - b.positions[k].cast<double>()).norm();
        const HausdorffResult r = hausdorff(a, b);
        CHECK(r.a_to_b == doctest::Approx(pushed).epsilon(1e-9));
        CHECK(pushed == doctest::Approx(d).epsilon(1e-6));
        CHECK((r.forward.where - a.positions[k].cast<double>()).norm() < 1e-9);
        CHECK(r.b_to_a < 0.99 * pushed); // the bulge passes closer than d to every unmoved point
        CHECK(r.b_to_a > 0.0);
        CHECK(r.where == r.forward.where);
    }

    TEST_CASE("hausdorff: a maximum inside a face, missed by vertices and edge midpoints")
    {
        // A: equilateral triangle, side 1. B: the three corner triangles of A
        // scaled by s = 0.2 towards each corner. A's vertices are on B (0) and
        // its edge midpoints are 1/2 - s = 0.3 from B, but the centroid is
        // h (2/3 - s) ≈ 0.404 from the nearest corner piece's far edge
        // (h = √3/2 the height): that is the directed A→B Hausdorff distance.
        const double s = 0.2, h = std::sqrt(3.0) / 2;
        IndexedMesh A;
        A.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, float(h), 0}};
        A.triangles = {{0, 1, 2}};
        IndexedMesh B;
        for (int i = 0; i < 3; ++i)
        {
            const Vector3f vi = A.positions[i], vj = A.positions[(i + 1) % 3], vk = A.positions[(i + 2) % 3];
            const auto base = std::uint32_t(B.positions.size());
            B.positions.push_back(vi);
            B.positions.push_back(vi + float(s) * (vj - vi));
            B.positions.push_back(vi + float(s) * (vk - vi));
            B.triangles.push_back({base, base + 1, base + 2});
        }
        const double expected = h * (2.0 / 3.0 - s);

        // Independent brute force: a dense barycentric grid over A against B's three faces.
        const TriangleBvh bvh_b(B);
        double brute = 0;
        const int n = 600;
        for (int i = 0; i <= n; ++i)
            for (int j = 0; j <= n - i; ++j)
            {
                const Vector3d a0 = A.positions[0].cast<double>();
                const Vector3d q = a0 + double(i) / n * (A.positions[1].cast<double>() - a0) +
                                   double(j) / n * (A.positions[2].cast<double>() - a0);
                brute = std::max(brute, std::sqrt(bvh_b.closest_point(q).sq_distance));
            }
        CHECK(brute == doctest::Approx(expected).epsilon(1e-3));

        HausdorffOptions points_only;
        points_only.sample_faces = false;
        const double at_points = directed_hausdorff(A, B, bvh_b, points_only).max;
        CHECK(at_points == doctest::Approx(0.5 - s).epsilon(1e-6));

        HausdorffOptions no_refine;
        no_refine.refine = false;
        const DirectedHausdorff sampled = directed_hausdorff(A, B, bvh_b, no_refine);
        CHECK(sampled.max <= expected * (1 + 1e-6));
        CHECK(sampled.max == doctest::Approx(expected).epsilon(5e-3));

        const HausdorffResult full = hausdorff(A, B);
        MESSAGE("face-interior max: expected " << expected << ", points only " << at_points << ", sampled "
                                               << sampled.max << " (" << sampled.face_samples << " samples, "
                                               << sampled.rounds << " rounds), refined " << full.a_to_b);
        CHECK(full.a_to_b == doctest::Approx(expected).epsilon(1e-5));
        CHECK(full.a_to_b <= expected * (1 + 1e-6)); // a lower bound: never overshoots
        CHECK((full.forward.where - Vector3d(0.5, h / 3, 0)).norm() < 1e-3);
        CHECK(full.b_to_a < 1e-6); // B lies on A
    }

    TEST_CASE("hausdorff: deterministic for a seed, independent of the thread count")
    {
        const IndexedMesh a = uv_sphere(20, 40), b = uv_sphere(13, 27, 1.02);
        HausdorffOptions one;
        one.threads = 1;
        HausdorffOptions two;
        two.threads = 2;
        const HausdorffResult r1 = hausdorff(a, b, one), r2 = hausdorff(a, b, two), r3 = hausdorff(a, b, two);
        CHECK(r1.a_to_b == r2.a_to_b);
        CHECK(r1.b_to_a == r2.b_to_a);
        CHECK(r2.mean_a_to_b == r3.mean_a_to_b);
        CHECK(r1.mean_a_to_b == doctest::Approx(r2.mean_a_to_b).epsilon(1e-12));
        CHECK(r1.samples == r2.samples);
        CHECK_THROWS_AS(hausdorff(a, IndexedMesh{}), InvalidArgument);
    }

    TEST_CASE("bbox_diagonal")
    {
        IndexedMesh m = tetrahedron();
        m.positions.emplace_back(100.f, 100.f, 100.f); // unreferenced: ignored
        CHECK(bbox_diagonal(m) == doctest::Approx(std::sqrt(3.0)));
        CHECK(bbox_diagonal(IndexedMesh{}) == 0.0);
    }

    // ---- histogram SVG ------------------------------------------------------------
    TEST_CASE("histogram_svg: bars, median label, quartile lines, bounds, valid markup")
    {
        // Values at bin centres of [0, 1] in 10 bins: bins 0, 1, 4, 9 are used; 2.0 overflows.
        const std::vector<double> lengths = {0.05, 0.05, 0.15, 0.45, 0.95, 2.0};
        HistogramSvgOptions o;
        o.bins = 10;
        o.range_max = 1.0;
        o.title = "femur <level 2> & more";
        o.l_min = 0.1;
        o.l0 = 0.2;
        o.l_max = 0.3;
        const std::string svg = histogram_svg(lengths, o);
        CHECK(svg.find("<svg") != std::string::npos);
        CHECK(svg.find("xmlns=\"http://www.w3.org/2000/svg\"") != std::string::npos);
        CHECK(svg.find("viewBox=") != std::string::npos);
        CHECK(count(svg, "<rect class=\"bar\"") == 4);
        CHECK(count(svg, "<rect class=\"bound\"") == 3);
        CHECK(count(svg, "class=\"quartile\"") == 2);
        CHECK(count(svg, "class=\"median\"") == 1);
        // median of the six values: (0.15 + 0.45) / 2
        CHECK(svg.find("median = " + g6(0.3)) != std::string::npos);
        CHECK(svg.find("femur &lt;level 2&gt; &amp; more") != std::string::npos);
        CHECK(svg.find("edge length") != std::string::npos);
        CHECK(svg.find("1 edge &gt; 1 not shown") != std::string::npos);
        std::string why;
        CHECK_MESSAGE(balanced_xml(svg, why), why);
        CHECK(svg.find("nan") == std::string::npos);
    }

    TEST_CASE("histogram_svg: the paper's label format, robust range, empty input")
    {
        const std::vector<double> paper = {0.01, 0.0130223, 0.02};
        CHECK(histogram_svg(paper).find("median = 0.0130223") != std::string::npos);

        std::vector<double> v;
        for (int i = 0; i < 100; ++i)
            v.push_back(1.0 + i / 99.0);
        v.push_back(1000.0); // one huge edge must not squash the plot
        const std::string svg = histogram_svg(v);
        CHECK(svg.find("1 edge &gt;") != std::string::npos);
        // q1 = x_25 = 1.2525, q3 = x_75 = 1.7576 (type 7 on 101 values), so the axis ends at
        // q3 + 3 iqr = 3.2727 instead of 1000; bins are 0.06545 wide and [1, 2] covers bins 15..30.
        CHECK(count(svg, "<rect class=\"bar\"") == 16);
        std::string why;
        CHECK_MESSAGE(balanced_xml(svg, why), why);

        const std::string empty = histogram_svg(std::vector<double>{});
        CHECK(empty.find("no edges") != std::string::npos);
        CHECK_MESSAGE(balanced_xml(empty, why), why);
        HistogramSvgOptions no_bins;
        no_bins.bins = 0;
        CHECK_THROWS_AS(histogram_svg(v, no_bins), InvalidArgument);

        const std::string mesh_svg = histogram_svg(grid(1, 1));
        CHECK(mesh_svg.find("median = 1<") != std::string::npos);
    }

    // ---- the real meshes in ../shared/data ------------------------------------------
    TEST_CASE("shared meshes: resolution, spread and topology match the README table")
    {
        struct Row
        {
            const char* file;
            std::size_t v, f, loops, components;
            long long euler;
            double median, iqr_over_median, diagonal;
        };
        const Row rows[] = {
            {"femur.off", 3897, 7798, 0, 1, -2, 0.010803, 1.003, 1.128},
            {"fandisk.off", 6475, 12946, 0, 1, 2, 0.019221, 0.310, 1.452},
            {"cylinder_locally_refined.off", 8285, 16442, 1, 1, 1, 0.002317, 0.943, 1.247},
            {"elephant-with-holes.off", 2798, 4463, 106, 1, -110, 0.020233, 0.589, 1.372},
            {"three_peaks.off", 1907, 3671, 1, 1, 1, 0.519586, 0.921, 29.99},
            {"blobby.off", 2027, 4050, 0, 1, 2, 0.018910, 0.564, 1.014},
            {"knot1.off", 3200, 6400, 0, 1, 0, 0.031051, 0.265, 1.462},
            {"camel.off", 9770, 19536, 0, 1, 2, 0.009585, 1.157, 1.432},
            {"anchor_dense.off", 3793, 7598, 0, 1, -6, 0.030295, 0.264, 1.458},
        };
        int found = 0;
        for (const Row& row : rows)
        {
            const std::string file = row.file;
            CAPTURE(file);
            const auto path = test::shared_mesh(row.file);
            if (!path)
                continue;
            ++found;
            IndexedMesh m;
            REQUIRE(load_off(*path, m));
            CHECK(m.n_vertices() == row.v);
            CHECK(m.n_faces() == row.f);
            const EdgeLengthStats s = edge_length_stats(m);
            CHECK(s.median == doctest::Approx(row.median).epsilon(1e-4));
            CHECK(std::abs(s.relative_spread() - row.iqr_over_median) <= 0.01);
            const TopologySummary t = topology_summary(m);
            CHECK(t.boundary_loops == row.loops);
            CHECK(t.components == row.components);
            CHECK(t.euler == row.euler);
            CHECK(bbox_diagonal(m) == doctest::Approx(row.diagonal).epsilon(1e-3));
            MESSAGE(file << ": median " << s.median << ", iqr/median " << s.relative_spread() << ", genus "
                             << t.genus << ", non-manifold edges/vertices " << t.nonmanifold_edges << "/"
                             << t.nonmanifold_vertices);
        }
        if (found == 0)
            MESSAGE("skipped: no meshes in " << test::shared_data_dir());
    }
}
