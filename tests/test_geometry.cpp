// Closest point on segment/triangle and the triangle BVH, checked against
// brute force: dense sampling, optimality conditions and linear scans.
#include "tests/test_meshes.h"
#include "core/error.h"
#include "core/geometry/bvh.h"
#include "core/geometry/closest_point.h"
#include "core/indexed_mesh.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

using namespace meshres;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {

Vector3d random_point(std::mt19937_64& rng, double lo, double hi)
{
    std::uniform_real_distribution<double> u(lo, hi);
    return {u(rng), u(rng), u(rng)};
}

// Minimum distance from p to a dense barycentric grid of the triangle (including its edges).
double sampled_min_distance(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c, int n)
{
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n - i; ++j)
        {
            const double s = double(i) / n, t = double(j) / n;
            best = std::min(best, (a + s * (b - a) + t * (c - a) - p).norm());
        }
    return best;
}

double brute_segments_sq(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c)
{
    return std::min({point_segment_distance_squared(p, a, b), point_segment_distance_squared(p, b, c),
                     point_segment_distance_squared(p, c, a)});
}

// The point x of a convex set is the closest to p iff (p - x)·(y - x) <= 0
// for every y in the set; for a triangle checking its three corners suffices.
double optimality_violation(const Vector3d& p, const TriangleClosestPoint& r, const Vector3d& a, const Vector3d& b,
                            const Vector3d& c)
{
    const Vector3d g = p - r.point;
    return std::max({g.dot(a - r.point), g.dot(b - r.point), g.dot(c - r.point)});
}

using test::uv_sphere;

IndexedMesh random_soup(std::mt19937_64& rng, std::size_t n, double size)
{
    IndexedMesh m;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vector3d c = random_point(rng, 0.0, 1.0);
        const double s = size * (0.05 + u(rng)); // varied sizes
        for (int k = 0; k < 3; ++k)
            m.positions.push_back((c + s * random_point(rng, -1.0, 1.0)).cast<float>());
        const auto b = std::uint32_t(3 * i);
        m.triangles.push_back({b, b + 1, b + 2});
    }
    return m;
}

struct BruteHit
{
    double sq = std::numeric_limits<double>::infinity();
    std::uint32_t face = 0;
};

BruteHit brute_closest(const IndexedMesh& m, const Vector3d& q)
{
    BruteHit best;
    for (std::uint32_t f = 0; f < m.triangles.size(); ++f)
    {
        const auto& t = m.triangles[f];
        const double sq = closest_point_on_triangle(q, m.positions[t[0]].cast<double>(),
                                                    m.positions[t[1]].cast<double>(),
                                                    m.positions[t[2]].cast<double>())
                              .sq_distance;
        if (sq < best.sq)
            best = {sq, f};
    }
    return best;
}

double face_sq(const IndexedMesh& m, std::uint32_t f, const Vector3d& q)
{
    const auto& t = m.triangles[f];
    return closest_point_on_triangle(q, m.positions[t[0]].cast<double>(), m.positions[t[1]].cast<double>(),
                                     m.positions[t[2]].cast<double>())
        .sq_distance;
}

void check_bvh_against_brute(const IndexedMesh& m, const TriangleBvh& bvh, const std::vector<Vector3d>& queries)
{
    std::size_t mismatches = 0;
    for (const Vector3d& q : queries)
    {
        const BruteHit want = brute_closest(m, q);
        const BvhHit got = bvh.closest_point(q);
        REQUIRE(got.found());
        // Same function on the same float data: the distances agree bit for bit;
        // the face may differ only where two faces are equally close.
        if (got.sq_distance != want.sq || face_sq(m, got.face, q) != want.sq)
            ++mismatches;
        CHECK((got.point - q).squaredNorm() == doctest::Approx(got.sq_distance).epsilon(1e-9));
    }
    CHECK(mismatches == 0);
}

} // namespace

namespace {

// A double rounded to float and widened again, in two lanes: the pattern GCC
// 12's SLP vectorizer folds to identity (CMakeLists.txt builds our code with
// -fno-tree-slp-vectorize, but for MESHRES_SLP_SOURCES, which round through
// stored_float(): test_float_store.cpp). Out of line, and fed through
// volatile loads, so that the compiler cannot fold the test's constants.
[[gnu::noinline]] void round_pair(const double* in, float* stored, double* widened)
{
    stored[0] = float(in[0]);
    stored[1] = float(in[1]);
    widened[0] = double(stored[0]);
    widened[1] = double(stored[1]);
}

} // namespace

TEST_SUITE("geometry")
{
    TEST_CASE("a value rounded to float32 and widened again is the rounded value (the build's vectorizer setting)")
    {
        // Halfway between two floats, and a value that is not a float: the
        // widened values must equal the stored floats, not the inputs.
        static volatile double source[2] = {0.9166666567325592, 0.1};
        const double in[2] = {source[0], source[1]};
        float stored[2];
        double widened[2];
        round_pair(in, stored, widened);
        for (int i = 0; i < 2; ++i)
        {
            volatile float reference = float(in[i]); // a memory round trip nothing folds
            CHECK(stored[i] == reference);
            CHECK(widened[i] == double(reference));
            CHECK(widened[i] != in[i]);
        }
        // As the normalizer stores a collapse's position (Eigen, three lanes).
        const Eigen::Vector3d p(in[0], in[1], in[0] - 2.6333333551883697);
        const Eigen::Vector3f f = p.cast<float>();
        const Eigen::Vector3d back = f.cast<double>();
        for (int i = 0; i < 3; ++i)
            CHECK(back[i] == double(f[i]));
    }

    TEST_CASE("point_segment_distance_squared: interior, endpoints, zero length")
    {
        const Vector3d a(0, 0, 0), b(2, 0, 0);
        CHECK(point_segment_distance_squared({1, 1, 0}, a, b) == doctest::Approx(1.0));
        CHECK(point_segment_distance_squared({-1, 1, 0}, a, b) == doctest::Approx(2.0));
        CHECK(point_segment_distance_squared({3, 0, 2}, a, b) == doctest::Approx(5.0));
        CHECK(point_segment_distance_squared({1, 2, 2}, a, a) == doctest::Approx(9.0));
        double t = -1;
        closest_point_on_segment({0.5, 3, 0}, a, b, t);
        CHECK(t == doctest::Approx(0.25));
    }

    TEST_CASE("closest_point_on_triangle: every Voronoi region of a right triangle")
    {
        const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
        struct Case
        {
            const char* region;
            Vector3d p, point, bary;
        };
        const Case cases[] = {
            {"vertex a", {-1, -1, 1}, {0, 0, 0}, {1, 0, 0}},
            {"vertex b", {2, -1, 0.5}, {1, 0, 0}, {0, 1, 0}},
            {"vertex c", {-1, 2, -0.5}, {0, 1, 0}, {0, 0, 1}},
            {"edge ab", {0.3, -2, 1}, {0.3, 0, 0}, {0.7, 0.3, 0}},
            {"edge ac", {-2, 0.4, 0}, {0, 0.4, 0}, {0.6, 0, 0.4}},
            {"edge bc", {1, 1, 2}, {0.5, 0.5, 0}, {0, 0.5, 0.5}},
            {"face", {0.2, 0.3, -0.7}, {0.2, 0.3, 0}, {0.5, 0.2, 0.3}},
        };
        for (const Case& k : cases)
        {
            const std::string region = k.region;
            CAPTURE(region);
            const TriangleClosestPoint r = closest_point_on_triangle(k.p, a, b, c);
            CHECK((r.point - k.point).norm() < 1e-14);
            CHECK((r.barycentric - k.bary).norm() < 1e-14);
            CHECK(r.sq_distance == doctest::Approx((k.p - k.point).squaredNorm()).epsilon(1e-14));
        }
    }

    TEST_CASE("closest_point_on_triangle matches dense sampling and the optimality condition")
    {
        std::mt19937_64 rng(7);
        double worst_gap = 0, worst_violation = 0;
        for (int trial = 0; trial < 300; ++trial)
        {
            const Vector3d a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), c = random_point(rng, -1, 1);
            const Vector3d p = random_point(rng, -2, 2);
            const TriangleClosestPoint r = closest_point_on_triangle(p, a, b, c);
            // The reported point is on the triangle and consistent with its barycentrics.
            CHECK(r.barycentric.minCoeff() >= -1e-12);
            CHECK(r.barycentric.sum() == doctest::Approx(1.0).epsilon(1e-12));
            CHECK((r.barycentric[0] * a + r.barycentric[1] * b + r.barycentric[2] * c - r.point).norm() < 1e-12);
            CHECK(r.sq_distance == doctest::Approx((p - r.point).squaredNorm()).epsilon(1e-12));
            worst_violation = std::max(worst_violation, optimality_violation(p, r, a, b, c));
            // No sample of the triangle is closer, and the samples get within their spacing.
            const int n = 150;
            const double diam = std::max({(a - b).norm(), (b - c).norm(), (c - a).norm()});
            const double sampled = sampled_min_distance(p, a, b, c, n);
            const double d = std::sqrt(r.sq_distance);
            CHECK(sampled >= d - 1e-12);
            CHECK(sampled - d <= diam / n);
            worst_gap = std::max(worst_gap, sampled - d);
        }
        MESSAGE("max (sampled - exact) distance: " << worst_gap << ", max optimality violation: " << worst_violation);
        CHECK(worst_violation < 1e-12);
    }

    TEST_CASE("closest_point_on_triangle: degenerate triangles give the closest point on the edges, no NaN")
    {
        std::mt19937_64 rng(11);
        const Vector3d o(0.1, -0.2, 0.3), d(0.6, 0.3, -0.2);
        struct Tri
        {
            const char* name;
            Vector3d a, b, c;
        };
        const Tri tris[] = {
            {"collinear, c between", o, o + 2 * d, o + d},
            {"collinear, c outside", o, o + d, o + 3 * d},
            {"a == b", o, o, o + d},
            {"b == c", o, o + d, o + d},
            {"c == a", o + d, o, o + d},
            {"all coincident", o, o, o},
            {"sliver", o, o + d, o + 0.5 * d + Vector3d(1e-12, -1e-12, 1e-12)},
        };
        for (const Tri& t : tris)
        {
            const std::string name = t.name;
            CAPTURE(name);
            for (int i = 0; i < 200; ++i)
            {
                const Vector3d p = random_point(rng, -2, 2);
                const TriangleClosestPoint r = closest_point_on_triangle(p, t.a, t.b, t.c);
                REQUIRE(std::isfinite(r.sq_distance));
                REQUIRE(r.point.allFinite());
                REQUIRE(r.barycentric.allFinite());
                const double want = brute_segments_sq(p, t.a, t.b, t.c);
                CHECK(std::abs(r.sq_distance - want) <= 1e-12 * (1 + want));
                CHECK((r.barycentric[0] * t.a + r.barycentric[1] * t.b + r.barycentric[2] * t.c - r.point).norm() <
                      1e-9);
            }
        }
    }

    TEST_CASE("TriangleBvh equals brute force on random soups")
    {
        std::mt19937_64 rng(3);
        for (const unsigned leaf : {1u, 4u, 8u})
        {
            CAPTURE(leaf);
            IndexedMesh m = random_soup(rng, 3000, 0.03);
            // A few degenerate faces too.
            m.positions.push_back({0.5f, 0.5f, 0.5f});
            m.positions.push_back({0.6f, 0.5f, 0.5f});
            const auto n = std::uint32_t(m.positions.size());
            m.triangles.push_back({n - 2, n - 1, n - 1});
            m.triangles.push_back({n - 2, n - 2, n - 2});
            const TriangleBvh bvh(m, BvhOptions{leaf, 16});
            CHECK(bvh.n_faces() == m.triangles.size());
            std::vector<Vector3d> queries;
            for (int i = 0; i < 400; ++i)
                queries.push_back(random_point(rng, -0.5, 1.5));
            check_bvh_against_brute(m, bvh, queries);
        }
    }

    TEST_CASE("TriangleBvh equals brute force on a sphere, and on a soup large enough for the threaded build")
    {
        std::mt19937_64 rng(5);
        const IndexedMesh sphere = uv_sphere(40, 80);
        const TriangleBvh bvh(sphere);
        std::vector<Vector3d> queries;
        for (int i = 0; i < 300; ++i)
        {
            Vector3d dir = random_point(rng, -1, 1).normalized();
            queries.push_back(dir * std::uniform_real_distribution<double>(0.0, 1.5)(rng));
        }
        check_bvh_against_brute(sphere, bvh, queries);

        const IndexedMesh big = random_soup(rng, 100'000, 0.004); // > 2^16 faces: two build threads
        const TriangleBvh big_bvh(big);
        MESSAGE("100k soup: " << big_bvh.n_nodes() << " nodes, depth " << big_bvh.depth() << ", "
                              << double(big_bvh.memory_bytes()) / big.n_faces() << " bytes/face");
        CHECK(double(big_bvh.memory_bytes()) / big.n_faces() <= 72.0);
        std::vector<Vector3d> big_queries;
        for (int i = 0; i < 100; ++i)
            big_queries.push_back(random_point(rng, -0.2, 1.2));
        check_bvh_against_brute(big, big_bvh, big_queries);
    }

    TEST_CASE("TriangleBvh: max_sq bound, empty BVH, coincident triangles, bad input")
    {
        const IndexedMesh sphere = uv_sphere(10, 20);
        const TriangleBvh bvh(sphere);
        const Vector3d q(0, 0, 3); // 2 from the north pole
        const BvhHit full = bvh.closest_point(q);
        REQUIRE(full.found());
        CHECK(full.sq_distance == doctest::Approx(4.0).epsilon(1e-6));
        CHECK_FALSE(bvh.closest_point(q, 3.9).found());
        CHECK(std::isinf(bvh.closest_point(q, 3.9).sq_distance));
        CHECK(bvh.closest_point(q, 4.1).face == full.face);

        const TriangleBvh empty;
        CHECK_FALSE(empty.closest_point(q).found());

        // Many copies of one triangle: no SAH split exists, the median fallback must still terminate.
        IndexedMesh same;
        same.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
        for (int i = 0; i < 1000; ++i)
            same.triangles.push_back({0, 1, 2});
        const TriangleBvh same_bvh(same);
        CHECK(same_bvh.depth() <= 12);
        CHECK(same_bvh.closest_point({0.2, 0.2, 1}).sq_distance == doctest::Approx(1.0));

        IndexedMesh bad;
        bad.positions = {{0, 0, 0}, {1, 0, 0}};
        bad.triangles = {{0, 1, 2}};
        CHECK_THROWS_AS(TriangleBvh{bad}, InvalidArgument);
        CHECK_THROWS_AS(TriangleBvh(sphere, BvhOptions{0, 16}), InvalidArgument);
    }
}
