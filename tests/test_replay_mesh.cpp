// The reader's mesh (stream/replay_mesh.h) on its own. Streams round-trip
// whatever plane the writer and reader agree on, so only a direct check
// shows that the fan plane a record is coded against is its fan's: Newell's
// normal of the ring, computed here from the grid points, on closed meshes
// and on boundary vertices, whose polygon passes through the vertex itself.

#include "core/normalize/shape_change.h"
#include "core/surface_mesh.h"
#include "stream/replay_mesh.h"
#include "tests/replay_mesh_on_grid.h"
#include "tools/generators/generators.h"

#include <Eigen/Geometry>
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
using namespace meshres::stream::detail;

namespace {

// Newell's area vector of the polygon through `points`, closed.
Eigen::Matrix<std::int64_t, 3, 1> newell(const std::vector<GridPoint>& points)
{
    Eigen::Matrix<std::int64_t, 3, 1> n = Eigen::Matrix<std::int64_t, 3, 1>::Zero();
    for (std::size_t i = 0; i < points.size(); ++i)
    {
        const GridPoint& p = points[i];
        const GridPoint& q = points[(i + 1) % points.size()];
        n[0] += (p[1] - q[1]) * (p[2] + q[2]);
        n[1] += (p[2] - q[2]) * (p[0] + q[0]);
        n[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    return n;
}

} // namespace

TEST_SUITE("replay mesh")
{
    TEST_CASE("the fan plane of every vertex is Newell's normal of its ring, through the vertex on a boundary")
    {
        gen::TerrainOptions terrain;
        terrain.size = 33;
        gen::RangeImageOptions range;
        range.width = 64;
        range.height = 48;
        gen::SphereOptions sphere;
        sphere.frequency = 8;
        sphere.unevenness = 2.0f;
        const std::pair<const char*, IndexedMesh> meshes[] = {{"terrain", gen::make_terrain(terrain)},
                                                              {"range image", gen::make_range_image(range)},
                                                              {"uneven sphere", gen::make_sphere(sphere)}};
        for (const auto& named : meshes)
        {
            const auto& [name, in] = named;
            CAPTURE(named.first); // CAPTURE is a lambda: clang 14 cannot capture a binding
            ReplayMesh m = quantized_replay_mesh(in, 14);
            std::size_t checked = 0, on_boundary = 0, mismatches = 0;
            for (std::uint32_t i = 0; i < m.mesh().vertices_size(); ++i)
            {
                const Vertex v(i);
                if (m.mesh().is_deleted(v) || m.mesh().is_isolated(v))
                    continue;
                const auto ring = m.ring(v);
                std::vector<GridPoint> polygon;
                const bool boundary = m.mesh().is_boundary(v);
                if (boundary)
                    polygon.push_back(m.position(v).q);
                for (const Halfedge h : ring)
                    polygon.push_back(m.position(m.mesh().to_vertex(h)).q);
                const auto n = newell(polygon);
                int axis = 0;
                for (int k = 1; k < 3; ++k)
                    if (std::abs(n[k]) > std::abs(n[axis]))
                        axis = k;
                const FanPlane plane = m.fan_plane();
                bool same = plane.axis == (n[axis] == 0 ? -1 : axis);
                for (int k = 0; same && plane.axis >= 0 && k < 3; ++k)
                    same = plane.slope[k] == (k == axis ? 0.0 : double(n[k]) / double(n[axis]));
                mismatches += !same;
                ++checked;
                on_boundary += boundary;
            }
            MESSAGE(std::string(name) << ": " << checked << " vertices, " << on_boundary << " on a boundary");
            CHECK(checked == m.mesh().n_vertices());
            CHECK(mismatches == 0);
            if (std::string(name) != "uneven sphere")
                CHECK(on_boundary > 0);
        }
    }

    TEST_CASE("a mirrored kept vertex on a curved surface is predicted off the mirror image, towards the chord")
    {
        // An equation-4 collapse leaves its vertex c on the surface, so the two
        // endpoints of the edge it undoes lie on one side of c's tangent plane,
        // and the mirror image 2c − new misses the kept endpoint by twice the
        // chord's sagitta along the normal. Fans on a unit sphere, turned every
        // way, so that the normal is seldom a grid axis: the shifted prediction
        // must remove most of the in-plane part of that miss; on a flat fan
        // there is nothing to remove.
        std::mt19937_64 rng(11);
        std::normal_distribution<double> gauss;
        auto unit = [&] {
            Eigen::Vector3d v(gauss(rng), gauss(rng), gauss(rng));
            return Eigen::Vector3d(v.normalized());
        };
        double miss_mirror = 0, miss_shifted = 0;
        int fans = 0;
        for (int trial = 0; trial < 200; ++trial)
        {
            const bool flat = trial % 4 == 0;
            const Eigen::Vector3d c = unit();
            const Eigen::Vector3d t1 = c.cross(unit()).normalized(), t2 = c.cross(t1);
            // The point at angle a from c towards direction (cos φ, sin φ); on the
            // tangent plane instead of the sphere for a flat fan.
            auto at = [&](double a, double phi) -> Eigen::Vector3d {
                const Eigen::Vector3d dir = std::cos(phi) * t1 + std::sin(phi) * t2;
                return flat ? Eigen::Vector3d(c + a * dir) : Eigen::Vector3d(std::cos(a) * c + std::sin(a) * dir);
            };
            IndexedMesh fan;
            fan.positions.push_back(c.cast<float>());
            for (int i = 0; i < 6; ++i)
                fan.positions.push_back(at(0.3, -i * M_PI / 3).cast<float>()); // clockwise about c's normal
            for (std::uint32_t i = 0; i < 6; ++i)
                fan.triangles.push_back({0, 1 + (i + 1) % 6, 1 + i});
            const double phi = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng);
            const Eigen::Vector3f new_p = at(0.12, phi).cast<float>(), kept_p = at(0.12, phi + M_PI).cast<float>();
            auto [lo, hi] = position_bounds(fan.positions);
            lo = lo.cwiseMin(new_p).cwiseMin(kept_p);
            hi = hi.cwiseMax(new_p).cwiseMax(kept_p);
            // build --fast-replay: the mirror image, not equation 4 inverted.
            ReplayMesh m = replay_mesh_on_grid(fan, Quantization::over_box(14, lo, hi), SplitPrediction::mirror, false);
            m.ring(Vertex(0));
            const FanPlane plane = m.fan_plane();
            REQUIRE(plane.axis >= 0);
            const VertexPos pn = m.storable(new_p), pk = m.storable(kept_p), pc = m.position(Vertex(0));
            const GridPoint mirror = 2 * pc.q - pn.q;
            const GridPoint shifted = m.predict_kept(Vertex(0), pn, KeptVertex::mirrored, plane, 0, 3).q;
            // The plane's axis coordinate is coded against the plane, not the prediction.
            double miss[2] = {0, 0};
            for (int k = 0; k < 3; ++k)
                if (k != plane.axis)
                {
                    miss[0] += double((pk.q[k] - mirror[k]) * (pk.q[k] - mirror[k]));
                    miss[1] += double((pk.q[k] - shifted[k]) * (pk.q[k] - shifted[k]));
                }
            if (flat)
            {
                CHECK(std::sqrt(miss[1]) <= std::sqrt(miss[0]) + 2.0); // grid rounding only
                continue;
            }
            miss_mirror += std::sqrt(miss[0]);
            miss_shifted += std::sqrt(miss[1]);
            ++fans;
            // Without both wings (a boundary edge) the prediction stays the mirror image.
            CHECK(m.predict_kept(Vertex(0), pn, KeptVertex::mirrored, plane, -1, 3).q == mirror);
        }
        MESSAGE("in-plane miss of the kept vertex, mean over " << fans << " curved fans, grid steps: mirror "
                                                                << miss_mirror / fans << ", shifted " << miss_shifted / fans);
        // The shift takes 3/4 of the sagitta's in-plane part away: expect about a quarter left.
        CHECK(miss_shifted < 0.4 * miss_mirror);
        CHECK(miss_mirror / fans > 50.0); // the fans are curved enough to tell
    }

    TEST_CASE("a mirrored kept vertex is predicted by inverting equation 4, within a few grid steps")
    {
        // The normalizer's own equation-4 collapse (evaluate_collapse) of an
        // edge (a, b) whose star is a ring of 6 to 10 on a unit sphere (or,
        // every fourth trial, on its tangent plane), turned every way, with
        // the edge and the ring jittered: fans of 3 to 5 faces, which the
        // inversion takes four at a time. The split that undoes it knows c (the
        // collapse's point), a (the new vertex) and the ring: inverting
        // equation 4 must find b to within grid rounding where the mirror
        // image, even shifted along the normal, misses by the sagitta.
        std::mt19937_64 rng(5);
        std::normal_distribution<double> gauss;
        std::uniform_real_distribution<double> jitter(-1.0, 1.0);
        auto unit = [&] {
            Eigen::Vector3d v(gauss(rng), gauss(rng), gauss(rng));
            return Eigen::Vector3d(v.normalized());
        };
        int bits_inverted = 0, bits_mirror = 0, collapses = 0, within_two = 0;
        for (int trial = 0; trial < 200; ++trial)
        {
            const bool flat = trial % 4 == 0;
            const Eigen::Vector3d c0 = unit();
            const Eigen::Vector3d t1 = c0.cross(unit()).normalized(), t2 = c0.cross(t1);
            auto at = [&](double x, double y) -> Eigen::Vector3d {
                const Eigen::Vector3d in_plane = c0 + x * t1 + y * t2;
                return flat ? in_plane : Eigen::Vector3d(in_plane.normalized());
            };
            const int n = 6 + trial % 5, half = n / 2; // ring size; a's faces
            const double d = 0.08 * (1.0 + 0.3 * jitter(rng));
            IndexedMesh star;
            star.positions.push_back(at(-d, 0.02 * jitter(rng)).cast<float>()); // a
            star.positions.push_back(at(d, 0.02 * jitter(rng)).cast<float>());  // b
            for (int j = 0; j < n; ++j)
            {
                const double theta = j * 2 * M_PI / n + 0.1 * jitter(rng), rho = 0.2 * (1.0 + 0.15 * jitter(rng));
                star.positions.push_back(at(rho * std::cos(theta), rho * std::sin(theta)).cast<float>());
            }
            auto r = [n](int j) { return std::uint32_t(2 + (j % n)); };
            for (int j = 2; j < 2 + half; ++j)
                star.triangles.push_back({0, r(j), r(j + 1)}); // a's fan: ring 2..2 + half
            for (int j = 2 + half; j < 2 + n; ++j)
                star.triangles.push_back({1, r(j), r(j + 1)}); // b's fan: on to ring n + 2 (2)
            star.triangles.push_back({0, 1, r(2)});             // the wings
            star.triangles.push_back({1, 0, r(2 + half)});
            const SurfaceMesh before = build_surface_mesh(star);
            const Halfedge ab = before.find_halfedge(Vertex(0), Vertex(1));
            REQUIRE(ab.is_valid());
            ShapeChangeScratch scratch;
            const CollapseCandidate cand = evaluate_collapse(before, SurfaceMesh::edge(ab), CollapseRules{}, scratch);
            if (!cand.ok)
                continue;
            // The collapsed fan, on a 12-bit grid over the sphere's box: the
            // edge spans about 300 grid steps, as coarse levels' edges do.
            IndexedMesh fan;
            fan.positions.push_back(cand.position);
            for (int j = 0; j < n; ++j)
                fan.positions.push_back(star.positions[r(j)]);
            for (std::uint32_t j = 0; j < std::uint32_t(n); ++j)
                fan.triangles.push_back({0, 1 + j, 1 + (j + 1) % std::uint32_t(n)});
            const Quantization q = Quantization::over_box(12, Eigen::Vector3f::Constant(-1.5f), Eigen::Vector3f::Constant(1.5f));
            ReplayMesh inverted = replay_mesh_on_grid(fan, q, SplitPrediction::mirror, true),
                       mirrored = replay_mesh_on_grid(fan, q, SplitPrediction::mirror, false);
            // a's side of the ring: the new vertex takes kept's edges after
            // the right wing (ring vertex 2 + half) and before the left (2).
            const auto ring = inverted.ring(Vertex(0));
            mirrored.ring(Vertex(0));
            int il = -1, ir = -1;
            for (std::size_t i = 0; i < ring.size(); ++i)
            {
                const Vertex w = inverted.mesh().to_vertex(ring[i]);
                il = w == Vertex(1 + 2) ? int(i) : il;
                ir = w == Vertex(1 + (2 + half) % n) ? int(i) : ir;
            }
            REQUIRE((il >= 0 && ir >= 0));
            const FanPlane plane = inverted.fan_plane();
            REQUIRE(plane.axis >= 0);
            const VertexPos pa = inverted.storable(star.positions[0]), pb = inverted.storable(star.positions[1]);
            const GridPoint g = inverted.predict_kept(Vertex(0), pa, KeptVertex::mirrored, plane, il, ir).q;
            const GridPoint m = mirrored.predict_kept(Vertex(0), pa, KeptVertex::mirrored, plane, il, ir).q;
            // What each codes (kept_plane: the inverted prediction on all
            // three axes, the mirror image with the plane's axis against the
            // plane), in bucket bits: the bit length of each residual.
            CHECK(inverted.kept_plane(plane, KeptVertex::mirrored).axis < 0);
            CHECK(mirrored.kept_plane(plane, KeptVertex::mirrored).axis == plane.axis);
            const VertexPos pc = inverted.position(Vertex(0));
            std::uint64_t res_inverted[3], res_mirror[3];
            inverted.residuals(pb, VertexPos{g, {}}, inverted.kept_plane(plane, KeptVertex::mirrored), pc, res_inverted);
            mirrored.residuals(pb, VertexPos{m, {}}, mirrored.kept_plane(plane, KeptVertex::mirrored), pc, res_mirror);
            for (int k = 0; k < 3; ++k)
            {
                bits_inverted += std::bit_width(res_inverted[k]);
                bits_mirror += std::bit_width(res_mirror[k]);
            }
            within_two += (pb.q - g).cwiseAbs().maxCoeff() <= 2;
            ++collapses;
        }
        MESSAGE("kept vertex residuals, mean bucket bits over " << collapses << " collapses: equation 4 inverted "
                                                                << double(bits_inverted) / collapses << ", mirror image "
                                                                << double(bits_mirror) / collapses
                                                                << "; within 2 grid steps on every axis: " << within_two);
        REQUIRE(collapses >= 150);
        CHECK(within_two >= 0.9 * collapses);
        CHECK(bits_inverted < 0.6 * bits_mirror);
    }

    TEST_CASE("without mode bytes, a split of an interior edge at a boundary vertex keeps that vertex in place")
    {
        // The normalizer collapses an interior edge with a boundary endpoint
        // into that endpoint, where it stays: the split that undoes it codes
        // the kept vertex against where it is (shifted), every other split
        // mirrors it.
        gen::TerrainOptions terrain;
        terrain.size = 33;
        const ReplayMesh m = quantized_replay_mesh(gen::make_terrain(terrain), 14);
        std::size_t boundary = 0, interior = 0;
        for (std::uint32_t v = 0; v < m.mesh().vertices_size(); ++v)
        {
            const bool b = m.mesh().is_boundary(Vertex(v));
            (b ? boundary : interior) += 1;
            CHECK(m.implied_mode(Vertex(v), true) == (b ? KeptVertex::shifted : KeptVertex::mirrored));
            CHECK(m.implied_mode(Vertex(v), false) == KeptVertex::mirrored);
        }
        CHECK(boundary > 0);
        CHECK(interior > 0);
    }

    TEST_CASE("the new-vertex shares step by 1/1024 towards each split's new vertex, within their bounds")
    {
        gen::SphereOptions sphere;
        sphere.frequency = 12;
        // Mirrored splits step one share, splits whose new vertex is an edge
        // away (here: kept stays) the other, with and without split modes.
        for (const SplitPrediction prediction : {SplitPrediction::mirror, SplitPrediction::per_split})
            for (const KeptVertex mode : {KeptVertex::mirrored, KeptVertex::stays})
            {
                CAPTURE(int(prediction));
                CAPTURE(int(mode));
                ReplayMesh m = quantized_replay_mesh(gen::make_sphere(sphere), 14, prediction);
                const bool mirrored = mode == KeptVertex::mirrored;
                std::vector<UndoEntry> journal;
                // Split vertex v with its new vertex at `ahead` times the way
                // from v to the prediction.
                auto split = [&](std::uint32_t v, double ahead) {
                    const Vertex kept(v);
                    const std::size_t n = m.ring(kept).size();
                    REQUIRE(n >= 4);
                    const int il = 0, ir = int(n / 2);
                    const VertexPos c = m.position(kept);
                    ReplayMesh::ShareStep step;
                    const VertexPos p = m.predict_new(il, ir, mode, c, step);
                    REQUIRE(p.q != c.q);
                    VertexPos a;
                    for (int k = 0; k < 3; ++k)
                        a.q[k] = c.q[k] + std::int64_t(std::llround(ahead * double(p.q[k] - c.q[k])));
                    m.split(kept, il, ir, a, c, step, &journal);
                };
                const std::int32_t s0 = m.new_vertex_share(mirrored), other = m.new_vertex_share(!mirrored);
                CHECK(s0 == (mirrored ? ReplayMesh::kShareStart : ReplayMesh::kEdgeShareStart));
                split(0, 3.0); // beyond the prediction: the share grows
                CHECK(m.new_vertex_share(mirrored) == s0 + 1);
                split(1, 0.0); // at the kept vertex: it shrinks
                CHECK(m.new_vertex_share(mirrored) == s0);
                split(2, 1.0); // on the prediction: it stays
                CHECK(m.new_vertex_share(mirrored) == s0);
                // Down to the floor, and no further.
                for (std::uint32_t v = 3; v < 3 + 160; ++v)
                    split(v, 0.0);
                CHECK(m.new_vertex_share(mirrored) == (mirrored ? ReplayMesh::kShareMin : ReplayMesh::kEdgeShareMin));
                CHECK(m.new_vertex_share(!mirrored) == other); // the other share never moved
                // Undoing restores each share in turn, back to the start.
                std::int32_t back_to = m.new_vertex_share(mirrored);
                for (std::size_t i = journal.size(); i-- > 0;)
                {
                    m.undo(journal[i]);
                    CHECK(std::abs(m.new_vertex_share(mirrored) - back_to) <= 1); // a step per split at most
                    back_to = m.new_vertex_share(mirrored);
                }
                CHECK(m.new_vertex_share(mirrored) == s0);
            }
    }

    TEST_CASE("a ring walked for connectivity only cannot feed the fan plane or a prediction")
    {
        gen::SphereOptions sphere;
        sphere.frequency = 6;
        ReplayMesh q = quantized_replay_mesh(gen::make_sphere(sphere), 12);
        const Vertex v(0);
        const std::size_t n = q.ring(v, ReplayMesh::RingFor::connectivity).size();
        REQUIRE(n >= 3);
        CHECK_THROWS_AS(q.fan_plane(), std::logic_error);
        ReplayMesh::ShareStep step;
        CHECK_THROWS_AS(q.predict_new(0, 2, KeptVertex::stays, q.position(v), step), std::logic_error);
        q.ring(v);
        CHECK(q.fan_plane().axis >= 0);
        CHECK_NOTHROW(q.predict_new(0, 2, KeptVertex::stays, q.position(v), step));

        // Lossless streams have no fan plane, whatever the ring was for.
        ReplayMesh lossless = quantized_replay_mesh(gen::make_sphere(sphere), 0);
        lossless.ring(v, ReplayMesh::RingFor::connectivity);
        CHECK(lossless.fan_plane().axis == -1);
    }
}
