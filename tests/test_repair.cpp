// Tests for core/repair: adversarial meshes checked against the documented
// postcondition by an independent (slow, map-based) checker.

#include "core/error.h"
#include "core/io/mesh_io.h"
#include "core/repair.h"
#include "test_data.h"

#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <string>

using namespace meshres;

namespace {

/// Empty when `m` satisfies repair()'s postcondition, else what is wrong.
std::string violation(const IndexedMesh& m)
{
    const std::size_t nv = m.n_vertices();
    std::vector<std::size_t> refs(nv, 0);
    std::set<Triangle> vertex_sets;
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::pair<std::size_t, bool>>> edges;
    for (std::size_t f = 0; f < m.n_faces(); ++f) {
        const Triangle& t = m.triangles[f];
        for (auto v : t)
            if (v >= nv)
                return "face " + std::to_string(f) + " index out of range";
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
            return "face " + std::to_string(f) + " repeats a vertex";
        const Eigen::Vector3d a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                              c = m.positions[t[2]].cast<double>();
        if (!((b - a).cross(c - a).norm() > 0))
            return "face " + std::to_string(f) + " has zero area";
        Triangle s = t;
        std::sort(s.begin(), s.end());
        if (!vertex_sets.insert(s).second)
            return "face " + std::to_string(f) + " duplicates an earlier vertex set";
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t u = t[k], w = t[(k + 1) % 3];
            edges[{std::min(u, w), std::max(u, w)}].push_back({f, u < w});
            ++refs[u];
        }
    }
    for (std::size_t v = 0; v < nv; ++v)
        if (refs[v] == 0)
            return "vertex " + std::to_string(v) + " is unreferenced";
    for (const auto& [e, uses] : edges) {
        const std::string name = std::to_string(e.first) + "-" + std::to_string(e.second);
        if (uses.size() > 2)
            return "edge " + name + " has " + std::to_string(uses.size()) + " faces";
        if (uses.size() == 2 && uses[0].second == uses[1].second)
            return "edge " + name + " is used twice in the same direction";
    }
    // Fans: faces around v are linked when they share an edge (v, w) with 2 faces.
    std::vector<std::vector<std::size_t>> around(nv);
    for (std::size_t f = 0; f < m.n_faces(); ++f)
        for (auto v : m.triangles[f])
            around[v].push_back(f);
    // One union-find per vertex over its faces (listed in increasing order).
    std::vector<std::vector<std::size_t>> parent(nv);
    for (std::size_t v = 0; v < nv; ++v) {
        parent[v].resize(around[v].size());
        std::iota(parent[v].begin(), parent[v].end(), 0);
    }
    auto find = [&](std::size_t v, std::size_t i) {
        while (parent[v][i] != i)
            i = parent[v][i] = parent[v][parent[v][i]];
        return i;
    };
    auto local = [&](std::size_t v, std::size_t f) {
        return static_cast<std::size_t>(std::lower_bound(around[v].begin(), around[v].end(), f) - around[v].begin());
    };
    for (const auto& [e, uses] : edges) {
        if (uses.size() != 2)
            continue;
        for (const std::uint32_t v : {e.first, e.second})
            parent[v][find(v, local(v, uses[0].first))] = find(v, local(v, uses[1].first));
    }
    for (std::uint32_t v = 0; v < nv; ++v) {
        std::size_t fans = 0;
        for (std::size_t i = 0; i < around[v].size(); ++i)
            fans += find(v, i) == i;
        if (fans != 1)
            return "vertex " + std::to_string(v) + " has " + std::to_string(fans) + " fans";
    }
    return {};
}

IndexedMesh make(std::vector<Eigen::Vector3f> positions, std::vector<Triangle> triangles)
{
    IndexedMesh m;
    m.positions = std::move(positions);
    m.triangles = std::move(triangles);
    return m;
}

/// A square 0..3 around centre 4, all faces counter-clockwise seen from +z.
IndexedMesh square()
{
    return make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 0}},
                {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}});
}

IndexedMesh tetrahedron(const Eigen::Vector3f& offset = Eigen::Vector3f::Zero())
{
    return make({offset + Eigen::Vector3f(0, 0, 0), offset + Eigen::Vector3f(1, 0, 0),
                 offset + Eigen::Vector3f(0, 1, 0), offset + Eigen::Vector3f(0, 0, 1)},
                {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}});
}

/// A triangulated Möbius strip with n segments (non-orientable, one boundary).
IndexedMesh moebius(int n)
{
    IndexedMesh m;
    const float pi = 3.14159265f;
    for (int i = 0; i < n; ++i) {
        const float theta = 2 * pi * float(i) / float(n), phi = theta / 2;
        const Eigen::Vector3f centre(2 * std::cos(theta), 2 * std::sin(theta), 0);
        const Eigen::Vector3f radial(std::cos(theta), std::sin(theta), 0);
        const Eigen::Vector3f d = std::cos(phi) * radial + std::sin(phi) * Eigen::Vector3f::UnitZ();
        m.positions.push_back(centre + 0.5f * d); // a_i = 2i
        m.positions.push_back(centre - 0.5f * d); // b_i = 2i + 1
    }
    for (int i = 0; i < n; ++i) {
        const auto a = std::uint32_t(2 * i), b = a + 1;
        // After a full turn the strip comes back upside down: a meets b.
        const std::uint32_t a1 = i + 1 < n ? a + 2 : 1, b1 = i + 1 < n ? b + 2 : 0;
        m.triangles.push_back({a, b, b1});
        m.triangles.push_back({a, b1, a1});
    }
    return m;
}

/// A Klein bottle on an n x m grid: rows wrap normally, columns wrap with a
/// reflection. Closed and non-orientable; every vertex is interior.
IndexedMesh klein_bottle(int n, int rows)
{
    IndexedMesh m;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < n; ++i)
            m.positions.emplace_back(u(rng), u(rng), u(rng));
    auto v = [&](int i, int j) {
        if (j == rows) {
            j = 0;
            i = (n - i) % n;
        }
        return std::uint32_t(j * n + (i % n));
    };
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < n; ++i) {
            m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
            m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
        }
    return m;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

} // namespace

TEST_SUITE("repair")
{
    TEST_CASE("the checker itself catches each kind of violation")
    {
        CHECK(violation(square()).empty());
        CHECK(violation(tetrahedron()).empty());
        CHECK(contains(violation(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 1, 2}, {0, 1, 3}, {0, 1, 3}})),
                       "duplicates"));
        IndexedMesh flipped = square();
        std::swap(flipped.triangles[1][0], flipped.triangles[1][1]);
        CHECK(contains(violation(flipped), "same direction"));
        CHECK(contains(violation(make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}}, {{0, 1, 2}, {0, 3, 4}})),
                       "fans"));
        CHECK(contains(violation(moebius(6)), "same direction"));
        CHECK(contains(violation(klein_bottle(4, 4)), "same direction"));
    }

    TEST_CASE("a clean mesh is left exactly as it is")
    {
        for (IndexedMesh m : {square(), tetrahedron()}) {
            const IndexedMesh before = m;
            const RepairReport r = repair(m);
            CHECK(!r.changed());
            CHECK(r.warnings().empty());
            CHECK(m.positions == before.positions);
            CHECK(m.triangles == before.triangles);
        }
    }

    TEST_CASE("three faces on one edge: the first and an oppositely oriented one are kept")
    {
        IndexedMesh m = make({{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, 0, 1}, {0.5f, -1, 0}},
                             {{0, 1, 2}, {0, 1, 3}, {1, 0, 4}});
        const RepairReport r = repair(m);
        CHECK(violation(m).empty());
        CHECK(r.nonmanifold_edges == 1);
        CHECK(r.nonmanifold_faces == 1);
        CHECK(r.unreferenced_vertices == 1); // vertex 3 lost its only face
        CHECK(r.flipped_faces == 0);
        const std::vector<Triangle> expected = {{0, 1, 2}, {1, 0, 3}};
        CHECK(m.triangles == expected);
        CHECK(m.positions[3] == Eigen::Vector3f(0.5f, -1, 0));

        // All three in the same direction: keep the first two, flip the second.
        IndexedMesh same = make({{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, 0, 1}, {0.5f, -1, 0}},
                                {{0, 1, 2}, {0, 1, 4}, {0, 1, 3}});
        const RepairReport s = repair(same);
        CHECK(violation(same).empty());
        CHECK(s.nonmanifold_faces == 1);
        CHECK(s.flipped_faces == 1);
        CHECK(same.triangles == std::vector<Triangle>{{0, 1, 2}, {0, 3, 1}});

        // Five faces on an edge of a closed tetrahedron: the tetrahedron survives.
        IndexedMesh fin = tetrahedron();
        fin.positions.emplace_back(2, 2, 2);
        fin.positions.emplace_back(-2, 2, -2);
        fin.triangles.push_back({0, 1, 4});
        fin.triangles.push_back({1, 0, 5});
        fin.triangles.push_back({0, 4, 5});
        const RepairReport f = repair(fin);
        CHECK(violation(fin).empty());
        CHECK(f.nonmanifold_edges >= 1);
        CHECK(fin.triangles.size() >= 4);
        CHECK(std::equal(fin.triangles.begin(), fin.triangles.begin() + 4, tetrahedron().triangles.begin()));
    }

    TEST_CASE("a bowtie vertex is split into one vertex per fan")
    {
        IndexedMesh m = make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}});
        const RepairReport r = repair(m);
        CHECK(violation(m).empty());
        CHECK(r.split_vertices == 1);
        REQUIRE(m.n_vertices() == 6);
        CHECK(m.positions[5] == m.positions[0]);
        CHECK(m.triangles == std::vector<Triangle>{{0, 1, 2}, {5, 3, 4}});
        CHECK(r.warnings() == std::vector<std::string>{"added 1 vertex copy to split non-manifold vertices"});

        // Two closed tetrahedra touching at one vertex (closed fans): the
        // second's corner 0 sits on the first's vertex 3 and is shared.
        IndexedMesh two = tetrahedron();
        const IndexedMesh second = tetrahedron(Eigen::Vector3f(0, 0, 1));
        two.positions.insert(two.positions.end(), second.positions.begin() + 1, second.positions.end());
        for (Triangle t : second.triangles) {
            for (auto& v : t)
                v = v == 0 ? 3 : v + 3;
            two.triangles.push_back(t);
        }
        const RepairReport t = repair(two);
        CHECK(violation(two).empty());
        CHECK(t.split_vertices == 1);
        CHECK(two.n_vertices() == 8);
        CHECK(two.n_faces() == 8);
    }

    TEST_CASE("a Moebius strip is cut into an orientable strip")
    {
        for (int n : {3, 5, 12}) {
            CAPTURE(n);
            IndexedMesh m = moebius(n);
            const std::size_t faces = m.n_faces(), vertices = m.n_vertices();
            const RepairReport r = repair(m);
            CHECK(violation(m).empty());
            CHECK(r.cut_edges == 1);
            CHECK(m.n_faces() == faces); // cutting removes no face
            CHECK(m.n_vertices() == vertices + 2); // both ends of the cut are boundary vertices
            CHECK(r.split_vertices == 2);
            CHECK(r.nonmanifold_faces == 0);
        }
    }

    TEST_CASE("a closed non-orientable surface (Klein bottle) is made orientable")
    {
        for (int n : {3, 4, 7}) {
            CAPTURE(n);
            IndexedMesh m = klein_bottle(n, n + 1);
            const std::size_t faces = m.n_faces();
            REQUIRE(contains(violation(m), "same direction"));
            const RepairReport r = repair(m);
            CHECK(violation(m).empty());
            CHECK(r.cut_edges >= 1);
            CHECK(r.split_vertices >= 1);
            CHECK(m.n_faces() == faces);
        }
    }

    TEST_CASE("mixed orientation is made consistent with the component's first face")
    {
        IndexedMesh m = square();
        std::swap(m.triangles[1][1], m.triangles[1][2]);
        std::swap(m.triangles[3][1], m.triangles[3][2]);
        const RepairReport r = repair(m);
        CHECK(violation(m).empty());
        CHECK(r.flipped_faces == 2);
        CHECK(m.triangles == square().triangles); // flips keep the first vertex

        // When the first face is the odd one out, the others follow it.
        IndexedMesh odd = square();
        std::swap(odd.triangles[0][1], odd.triangles[0][2]);
        const RepairReport o = repair(odd);
        CHECK(violation(odd).empty());
        CHECK(o.flipped_faces == 3);
        CHECK(odd.triangles[0] == Triangle{0, 4, 1});

        // Components are oriented independently.
        IndexedMesh two = square();
        const IndexedMesh t = tetrahedron(Eigen::Vector3f(5, 0, 0));
        for (const auto& p : t.positions)
            two.positions.push_back(p);
        for (Triangle f : t.triangles) {
            for (auto& v : f)
                v += 5;
            std::swap(f[0], f[1]); // the whole tetrahedron inside out: consistent, so kept
            two.triangles.push_back(f);
        }
        const RepairReport c = repair(two);
        CHECK(c.flipped_faces == 0);
        CHECK(violation(two).empty());
    }

    TEST_CASE("duplicate faces (same vertex set, any order) are removed, the first kept")
    {
        IndexedMesh m = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}},
                             {{0, 1, 2}, {0, 1, 2}, {2, 1, 0}, {1, 2, 0}, {1, 3, 2}, {3, 2, 1}});
        const RepairReport r = repair(m);
        CHECK(violation(m).empty());
        CHECK(r.duplicate_faces == 4);
        CHECK(m.triangles == std::vector<Triangle>{{0, 1, 2}, {1, 3, 2}});
        CHECK(contains(r.warnings().at(0), "removed 4 duplicate faces"));
    }

    TEST_CASE("degenerate faces: repeated index, collinear, coincident; a thin valid face stays")
    {
        IndexedMesh m = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {0, 1, 0}, {0.5f, 1e-3f, 0}},
                             {{0, 1, 2}, {0, 0, 1}, {0, 1, 3}, {0, 2, 4}, {1, 0, 5}});
        const RepairReport r = repair(m);
        CHECK(violation(m).empty());
        CHECK(r.degenerate_faces == 3);
        CHECK(r.unreferenced_vertices == 2); // 3 and 4
        REQUIRE(m.n_faces() == 2);
        CHECK(m.positions[m.triangles[1][2]] == Eigen::Vector3f(0.5f, 1e-3f, 0));
        CHECK(r.warnings().at(0) == "removed 3 degenerate faces (repeated vertex or zero area)");

        // Only a degenerate face left: the result is empty, not an error.
        IndexedMesh flat = make({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 1, 2}});
        CHECK(repair(flat).degenerate_faces == 1);
        CHECK(flat.n_faces() == 0);
        CHECK(flat.n_vertices() == 0);
    }

    TEST_CASE("unreferenced vertices are dropped and indices compacted in order")
    {
        IndexedMesh m = make({{9, 9, 9}, {0, 0, 0}, {8, 8, 8}, {1, 0, 0}, {0, 1, 0}, {7, 7, 7}}, {{1, 3, 4}});
        const RepairReport r = repair(m);
        CHECK(r.unreferenced_vertices == 3);
        CHECK(m.positions == std::vector<Eigen::Vector3f>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
        CHECK(m.triangles == std::vector<Triangle>{{0, 1, 2}});
        CHECK(r.warnings() == std::vector<std::string>{"removed 3 unreferenced vertices"});
    }

    TEST_CASE("with allow_nonmanifold_fix = false, problems are refused and the mesh is untouched")
    {
        RepairOptions refuse;
        refuse.allow_nonmanifold_fix = false;
        refuse.file = "bad.off";
        auto message = [&](IndexedMesh m) {
            const IndexedMesh before = m;
            std::string what = "no exception";
            try {
                repair(m, refuse);
            } catch (const InputError& e) {
                what = e.what();
            }
            CHECK(m.positions == before.positions);
            CHECK(m.triangles == before.triangles);
            return what;
        };
        const std::string edge = message(make({{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, 0, 1}, {0.5f, -1, 0}, {9, 9, 9}},
                                              {{1, 2, 0}, {3, 0, 1}, {0, 1, 4}, {5, 5, 1}}));
        CHECK(contains(edge, "bad.off"));
        CHECK(contains(edge, "non-manifold edge between vertices 0 and 1"));
        CHECK(contains(message(make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}}, {{0, 1, 2}, {0, 3, 4}})),
                       "bad.off: non-manifold vertex 0"));
        CHECK(contains(message(moebius(5)), "non-orientable"));

        // Fixable-anyway problems are still fixed without complaint.
        IndexedMesh flipped = square();
        std::swap(flipped.triangles[2][0], flipped.triangles[2][1]);
        flipped.triangles.push_back({0, 0, 1});
        const RepairReport r = repair(flipped, refuse);
        CHECK(r.flipped_faces == 1);
        CHECK(r.degenerate_faces == 1);
        CHECK(violation(flipped).empty());
    }

    TEST_CASE("an out-of-range index is an InvalidArgument")
    {
        IndexedMesh m = square();
        m.triangles[2][2] = 5;
        CHECK_THROWS_AS(repair(m), InvalidArgument);
    }

    TEST_CASE("random triangle soups: postcondition always holds and repair is idempotent")
    {
        std::mt19937 rng(12345);
        RepairReport total; // the soups must exercise every kind of fix
        for (int trial = 0; trial < 3000; ++trial) {
            CAPTURE(trial);
            const int nv = 4 + int(rng() % 9);
            const int nf = 1 + int(rng() % 30);
            IndexedMesh m;
            std::uniform_real_distribution<float> u(-1, 1);
            for (int i = 0; i < nv; ++i) // a few exactly repeated positions too
                m.positions.push_back(i > 0 && rng() % 8 == 0 ? m.positions[rng() % i]
                                                              : Eigen::Vector3f(u(rng), u(rng), u(rng)));
            for (int f = 0; f < nf; ++f)
                m.triangles.push_back({std::uint32_t(rng() % nv), std::uint32_t(rng() % nv), std::uint32_t(rng() % nv)});
            IndexedMesh fixed = m;
            const RepairReport r = repair(fixed);
            const std::string why = violation(fixed);
            CHECK_MESSAGE(why.empty(), why);
            CHECK(fixed.n_faces() + r.degenerate_faces + r.duplicate_faces + r.nonmanifold_faces == m.n_faces());
            total.degenerate_faces += r.degenerate_faces;
            total.duplicate_faces += r.duplicate_faces;
            total.nonmanifold_edges += r.nonmanifold_edges;
            total.flipped_faces += r.flipped_faces;
            total.cut_edges += r.cut_edges;
            total.split_vertices += r.split_vertices;
            total.unreferenced_vertices += r.unreferenced_vertices;

            IndexedMesh again = fixed;
            CHECK(!repair(again).changed());
            CHECK(again.triangles == fixed.triangles);

            // Refusing instead: either it throws, or it needed none of the refused fixes.
            IndexedMesh strict = m;
            try {
                const RepairReport s = repair(strict, RepairOptions{false, 1e-12, "soup"});
                CHECK(s.nonmanifold_edges + s.cut_edges + s.split_vertices == 0);
                CHECK(violation(strict).empty());
            } catch (const InputError& e) {
                CHECK(contains(e.what(), "soup: non-"));
            }
        }
        CHECK(total.degenerate_faces > 0);
        CHECK(total.duplicate_faces > 0);
        CHECK(total.nonmanifold_edges > 0);
        CHECK(total.flipped_faces > 0);
        CHECK(total.cut_edges > 0);
        CHECK(total.split_vertices > 0);
        CHECK(total.unreferenced_vertices > 0);
    }

    TEST_CASE("repair leaves the shared real meshes unchanged")
    {
        int found = 0;
        for (const char* name : {"femur.off", "fandisk.off", "cylinder_locally_refined.off", "elephant-with-holes.off",
                                 "three_peaks.off", "blobby.off", "knot1.off", "camel.off", "anchor_dense.off"}) {
            const auto path = test::shared_mesh(name);
            if (!path)
                continue;
            ++found;
            CAPTURE(name);
            IndexedMesh m = read_mesh(*path);
            const IndexedMesh before = m;
            const RepairReport r = repair(m);
            CHECK(!r.changed());
            for (const std::string& w : r.warnings())
                MESSAGE(name, ": ", w);
            CHECK(m.positions == before.positions);
            CHECK(m.triangles == before.triangles);
            CHECK(violation(m).empty());
        }
        if (found == 0)
            MESSAGE("skipping: no shared meshes in ", test::shared_data_dir().string());
    }
}
