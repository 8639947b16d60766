// Length normalization: the paper's reproduction cases (§3, Figs 6 and 10),
// the shape-change bound against an independent Hausdorff measurement,
// boundaries, determinism and the observer hook.

#include "core/error.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/quality.h"
#include "core/metrics/topology.h"
#include "core/normalize/edge_queue.h"
#include "core/normalize/normalizer.h"
#include "core/surface_mesh.h"
#include "tests/mesh_compare.h"
#include "tests/test_meshes.h"
#include "tools/generators/generators.h"

#include <Eigen/Geometry>
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>

using namespace meshres;

namespace {

double enclosed_volume(const IndexedMesh& m)
{
    double v = 0;
    for (const auto& t : m.triangles)
    {
        const Eigen::Vector3d a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                              c = m.positions[t[2]].cast<double>();
        v += a.dot(b.cross(c)) / 6.0;
    }
    return v;
}

// Two of the bound test's meshes, which the hybrid test measures too.
IndexedMesh bumpy_sphere()
{
    gen::SphereOptions o;
    o.frequency = 30;
    o.bump_amplitude = 0.15f;
    o.unevenness = 3.0f;
    return gen::make_sphere(o);
}

IndexedMesh terrain()
{
    gen::TerrainOptions o;
    o.size = 65;
    return gen::make_terrain(o);
}

struct Run
{
    IndexedMesh out;
    NormalizeReport report;
};

Run run(const IndexedMesh& in, const NormalizeOptions& o)
{
    SurfaceMesh m = build_surface_mesh(in);
    Run r;
    r.report = normalize(m, o);
    std::string why;
    REQUIRE_MESSAGE(m.is_valid(&why), why);
    r.out = m.to_indexed();
    return r;
}


struct Recorder : MeshOpObserver
{
    std::size_t splits = 0, collapses = 0, flips = 0, moves = 0;
    double max_acc = 0;
    bool positions_ok = true;
    void on_split(const SplitEvent& e) override
    {
        ++splits;
        positions_ok &= e.new_vertex.is_valid() && e.position.allFinite();
    }
    void on_move(const MoveEvent& e) override
    {
        ++moves;
        max_acc = std::max(max_acc, e.accumulated_shape_change);
        positions_ok &= e.new_position.allFinite();
    }
    void on_flip(const FlipEvent& e) override
    {
        ++flips;
        max_acc = std::max(max_acc, e.accumulated_shape_change);
        positions_ok &= e.a != e.c && e.b != e.d;
    }
    void on_collapse(const CollapseEvent& e) override
    {
        ++collapses;
        max_acc = std::max(max_acc, e.accumulated_shape_change);
        positions_ok &= e.removed != e.kept && e.new_position.allFinite();
    }
};

} // namespace

TEST_SUITE("normalizer")
{
    TEST_CASE("edge-length weight is the Gaussian of equation 6 with its square")
    {
        CHECK(edge_length_weight(1.0, 1.0, 0.5) == doctest::Approx(1.0));
        CHECK(edge_length_weight(1.5, 1.0, 0.5) == doctest::Approx(std::exp(-1.0)));
        CHECK(edge_length_weight(0.5, 1.0, 0.5) == doctest::Approx(std::exp(-1.0))); // symmetric: squared
    }

    TEST_CASE("invalid options are refused")
    {
        SurfaceMesh m = build_surface_mesh(gen::make_cube({}));
        NormalizeOptions o;
        o.resolution = 0;
        o.spread = 1;
        CHECK_THROWS(normalize(m, o));
        o.resolution = 1;
        o.spread = -1;
        CHECK_THROWS(normalize(m, o));
        o.spread = 1;
        o.max_shape_change = std::nan("");
        CHECK_THROWS(normalize(m, o));
        o.max_shape_change = 0.01;
        for (const double angle : {-1.0, 61.0, std::nan("")})
        {
            o.collapse.hybrid_min_angle_deg = angle;
            CHECK_THROWS_AS(normalize(m, o), InvalidArgument);
        }
        o.collapse.hybrid_min_angle_deg = 20;
        for (const double budget : {-0.1, 1.5, std::nan("")}) // above 1 the bound C_MAX would not hold
        {
            o.relax_budget = budget;
            CHECK_THROWS_AS(normalize(m, o), InvalidArgument);
        }
        o.relax_budget = 1;
        for (const double tolerance : {-0.01, std::nan(""), double(INFINITY)})
        {
            o.order_tolerance = tolerance;
            CHECK_THROWS_AS(normalize(m, o), InvalidArgument);
        }
        o.order_tolerance = 0.01;
        o.spread = 2 * o.resolution; // L_MIN = 0: nothing could collapse
        CHECK_THROWS_AS(normalize(m, o), InvalidArgument);
    }

    TEST_CASE("splits count their float32 rounding: far from the origin the bound still holds")
    {
        // A tilted 6x6 grid at georeferenced coordinates (UTM-like, near
        // 4e6), refined with C_MAX = 0: only splits. Their midpoints are
        // rounded to float32 (steps of 0.25-0.5 there), which the bound must
        // count; it reported 0 against a measured distance of 0.086 before.
        for (const double y0 : {0.0, 1e3, 4.1e6})
        {
            CAPTURE(y0);
            IndexedMesh grid;
            const int n = 6;
            for (int j = 0; j <= n; ++j)
                for (int i = 0; i <= n; ++i)
                {
                    const double x = 10.0 * i + 0.37 * j, y = 10.0 * j;
                    grid.positions.push_back(Eigen::Vector3f(float(5.1e5 + x), float(y0 + y), float(3 * x + 2 * y)));
                }
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i)
                {
                    const std::uint32_t a = std::uint32_t(j * (n + 1) + i), b = a + 1, c = a + n + 1, d = c + 1;
                    grid.triangles.push_back({a, b, d});
                    grid.triangles.push_back({a, d, c});
                }
            NormalizeOptions o;
            o.resolution = 4;
            o.spread = 2;
            o.max_shape_change = 0;
            o.rounds = 1;
            o.relax = false;
            const Run r = run(grid, o);
            REQUIRE(r.report.splits > 1000);
            const double measured = hausdorff(r.out, grid).distance;
            MESSAGE("y0 " << y0 << ": " << r.report.splits << " splits, bound " << r.report.max_accumulated_shape_change
                          << ", measured " << measured);
            CHECK(measured <= r.report.max_accumulated_shape_change);
            CHECK(r.report.max_accumulated_shape_change <= 1e-6 * (y0 + 5.2e5)); // roundings, not more
        }
    }

    TEST_CASE("paper §3 / Figure 10: a 20x20-per-face cube reduces to <= 26 vertices and stays a cube")
    {
        gen::CubeOptions co;
        co.n = 20;
        const IndexedMesh cube = gen::make_cube(co);
        NormalizeOptions o;
        o.resolution = 4;
        o.spread = 2;
        o.max_shape_change = 1e-6;
        o.rounds = 1; // the paper's algorithm alone
        const Run r = run(cube, o);
        const TopologySummary t = topology_summary(r.out);
        MESSAGE("cube: " << cube.n_vertices() << " -> " << t.vertices << " vertices, " << r.report.collapses
                         << " collapses");
        CHECK(t.vertices <= 26);
        CHECK(t.euler == 2);
        CHECK(t.closed());
        const HausdorffResult h = hausdorff(r.out, cube);
        MESSAGE("cube: two-sided Hausdorff " << h.distance);
        CHECK(h.distance <= 1e-6);
    }

    TEST_CASE("paper Figure 6: equation-4 placement loses less volume than midpoint placement")
    {
        gen::SphereOptions so;
        so.frequency = 40;
        so.unevenness = 2.0f;
        const IndexedMesh sphere = gen::make_sphere(so);
        const double v0 = enclosed_volume(sphere);
        NormalizeOptions o = relative_normalize_options(sphere, 3.0, 0.01);
        o.rounds = 1; // the paper's algorithm alone
        const Run plane = run(sphere, o);
        o.collapse.placement = CollapsePlacement::midpoint;
        const Run mid = run(sphere, o);
        const double loss_plane = std::abs(enclosed_volume(plane.out) - v0) / v0;
        const double loss_mid = std::abs(enclosed_volume(mid.out) - v0) / v0;
        MESSAGE("volume change: plane projection " << loss_plane << ", midpoint " << loss_mid << " ("
                                                    << plane.report.collapses << " / " << mid.report.collapses
                                                    << " collapses)");
        CHECK(plane.report.collapses > sphere.n_vertices() / 4);
        CHECK(loss_plane < loss_mid);
    }

    TEST_CASE("the accumulated bound holds for every placement: independent Hausdorff <= bound <= C_MAX")
    {
        struct Case
        {
            std::string name;
            IndexedMesh mesh;
        };
        gen::CubeOptions uneven;
        uneven.uneven = true;
        uneven.n = 16;
        gen::RangeImageOptions range;
        range.width = 96;
        range.height = 72;
        const Case cases[] = {{"bumpy sphere", bumpy_sphere()},
                              {"uneven cube", gen::make_cube(uneven)},
                              {"terrain", terrain()},
                              {"range image", gen::make_range_image(range)}};
        for (const auto& c : cases)
            for (const CollapsePlacement placement :
                 {CollapsePlacement::plane_projection, CollapsePlacement::endpoint, CollapsePlacement::hybrid})
            for (const double cmax : {0.001, 0.005})
            {
                CAPTURE(int(placement));
                NormalizeOptions o = relative_normalize_options(c.mesh, 2.0, cmax);
                o.collapse.placement = placement;
                const Run r = run(c.mesh, o);
                const HausdorffResult h = hausdorff(r.out, c.mesh);
                const TopologySummary t0 = topology_summary(c.mesh), t1 = topology_summary(r.out);
                const EdgeLengthStats s0 = edge_length_stats(c.mesh), s1 = edge_length_stats(r.out);
                MESSAGE(c.name << " C_MAX=" << o.max_shape_change << ": hausdorff " << h.distance << ", bound "
                               << r.report.max_accumulated_shape_change << ", median " << s0.median << " -> "
                               << s1.median << " (L0 " << o.resolution << ")");
                CHECK(r.report.max_accumulated_shape_change <= o.max_shape_change);
                CHECK(h.distance <= r.report.max_accumulated_shape_change * 1.0001 + 1e-7 * bbox_diagonal(c.mesh));
                CHECK(t1.euler == t0.euler);
                CHECK(t1.boundary_loops == t0.boundary_loops);
                CHECK(t1.components == t0.components);
                CHECK(count_flipped_faces(r.out, c.mesh) == 0);
                CHECK(triangle_quality(r.out).degenerate_faces == 0);
                CHECK(std::abs(s1.median - o.resolution) < std::abs(s0.median - o.resolution));
                // The last drain splits every edge above L0 + LD/2 (a split
                // changes no shape), so none is left; the cap was not reached.
                CHECK(s1.max <= (o.resolution + 0.5 * o.spread) * (1 + 1e-6));
                CHECK_FALSE(r.report.operation_cap_reached);
                // Where C_MAX does not bind (not the terrain, whose ridges
                // hold its median 10-37% below L0), the median comes within
                // 15% of L0 (measured 3-11% below it) and the spread
                // (IQR/median) falls by a fifth at least (measured 26-73%).
                if (c.name != "terrain")
                {
                    CHECK(std::abs(s1.median - o.resolution) <= 0.15 * o.resolution);
                    CHECK(s1.relative_spread() <= 0.8 * s0.relative_spread());
                }
            }
    }

    TEST_CASE("queue keys keep the order of W·C below float's range")
    {
        const float tiny = std::numeric_limits<float>::min();
        // Within float's range the key is the paper's W·C and W, as floats.
        const EdgeKey k = EdgeKey::make(-2.0, 0.01, 7);
        CHECK(k.primary == float(std::exp(-2.0) * 0.01));
        CHECK(k.secondary == float(std::exp(-2.0)));
        CHECK(k.product() == double(k.primary));
        // Below it (W·C under 1.2e-38), ordered by C, then by W, all below
        // any key in range and above C = 0, and taken as 0 by product().
        const EdgeKey zero = EdgeKey::make(-2.0, 0.0, 1);
        const EdgeKey in_range = EdgeKey::make(-80.0, 1.0, 2); // W·C = 1.8e-35
        CHECK(in_range.primary >= tiny);
        for (const double log_w : {-90.0, -200.0, -1000.0, -1e5})
        {
            CAPTURE(log_w);
            const EdgeKey small_c = EdgeKey::make(log_w, 1e-6, 3), large_c = EdgeKey::make(log_w, 1e-3, 4);
            const EdgeKey further = EdgeKey::make(log_w * 1.01, 1e-3, 5);
            CHECK(small_c < large_c);
            CHECK(further < large_c);
            CHECK(zero < small_c);
            CHECK(large_c < in_range);
            CHECK(large_c.product() == 0.0);
            // C = 0: ordered by W, furthest from L0 first.
            CHECK(EdgeKey::make(log_w * 1.01, 0.0, 9) < EdgeKey::make(log_w, 0.0, 8));
        }
        // Ties fall to the edge index.
        CHECK(EdgeKey::make(-300.0, 1e-3, 1) < EdgeKey::make(-300.0, 1e-3, 2));
        // A logarithm below float's range (LD = 1e-30: log W = -1e60) is held
        // at the lowest float, still above C = 0 and below the rest (clang's
        // UBSan checks the conversion).
        const EdgeKey lowest = EdgeKey::make(-1e60, 1e-3, 1);
        CHECK(lowest.primary == std::numeric_limits<float>::lowest());
        CHECK(lowest.secondary == std::numeric_limits<float>::lowest());
        CHECK(zero < lowest);
        CHECK(lowest < EdgeKey::make(-1e5, 1e-3, 0));
        CHECK(EdgeKey::make(-INFINITY, 1e-3, 1).primary == std::numeric_limits<float>::lowest());
    }

    TEST_CASE("refining far below the input's resolution reaches L0 (the drain's cap grows with the output)")
    {
        // A 192-triangle cube at a tenth of its median edge: about 24k faces,
        // over 8 times its 288 edges in operations. When the cap counted the
        // starting edges only, it stopped with a median of 1.77 L0 and edges
        // of 2.2 L_MAX.
        gen::CubeOptions c;
        c.n = 4;
        const IndexedMesh cube = gen::make_cube(c);
        const NormalizeOptions o = relative_normalize_options(cube, 0.1, 0.001);
        const Run r = run(cube, o);
        const EdgeLengthStats s = edge_length_stats(r.out);
        MESSAGE("faces " << cube.n_faces() << " -> " << r.out.n_faces() << ", median " << s.median / o.resolution
                         << " L0");
        CHECK_FALSE(r.report.operation_cap_reached);
        CHECK(s.max <= (o.resolution + 0.5 * o.spread) * (1 + 1e-6));
        CHECK(std::abs(s.median - o.resolution) <= 0.15 * o.resolution); // measured 0.884 L0
    }

    TEST_CASE("a target far below the mesh's resolution is refused before any operation")
    {
        // Splits would pile up in the same fans (fandisk at L0 = 1e-9 ran for
        // minutes); up to kMaxRefinement below the median is allowed.
        const IndexedMesh sphere = bumpy_sphere();
        const double median = edge_length_stats(sphere).median;
        SurfaceMesh m = build_surface_mesh(sphere);
        NormalizeOptions o = relative_normalize_options(sphere, 1.0, 0.001);
        for (const double l0 : {1e-300, 1e-9 * median, median / (1.25 * kMaxRefinement)})
        {
            CAPTURE(l0);
            o.resolution = l0;
            o.spread = 0.5 * l0;
            try
            {
                normalize(m, o);
                FAIL("expected InvalidArgument");
            }
            catch (const InvalidArgument& e)
            {
                CHECK(std::string(e.what()).find("refine in steps") != std::string::npos);
            }
        }
        CHECK(test::canonical(m.to_indexed()) == test::canonical(sphere)); // untouched
        CHECK(m.n_faces() == sphere.n_faces());
    }

    TEST_CASE("a target whose area asks for over 256 times the faces is refused, whatever the median says")
    {
        // A 10x10 grid of squares of side 0.01 (200 faces) and, apart, one
        // square of side 1 (2 faces): the median edge is 0.01, so L0 = 0.001
        // is within kMaxRefinement of it, but the big square alone would
        // take about 2.3 million faces, 11,000 times the 202 there are.
        IndexedMesh mesh = test::grid(10, 10, 0.1, 0.1);
        const std::uint32_t b = std::uint32_t(mesh.positions.size());
        for (const auto& p : {Eigen::Vector3f(2, 0, 0), Eigen::Vector3f(3, 0, 0), Eigen::Vector3f(3, 1, 0),
                              Eigen::Vector3f(2, 1, 0)})
            mesh.positions.push_back(p);
        mesh.triangles.push_back({b, b + 1, b + 2});
        mesh.triangles.push_back({b, b + 2, b + 3});
        SurfaceMesh m = build_surface_mesh(mesh);
        NormalizeOptions o;
        o.resolution = 0.001;
        o.spread = 0.0005;
        o.max_shape_change = 0.001;
        try
        {
            normalize(m, o);
            FAIL("expected InvalidArgument");
        }
        catch (const InvalidArgument& e)
        {
            MESSAGE(std::string(e.what()));
            CHECK(std::string(e.what()).find("faces of the mesh's area") != std::string::npos);
        }
        CHECK(m.n_faces() == mesh.n_faces()); // untouched
        // Ten times coarser, the same mesh is accepted: its area asks for about
        // 23,000 faces (measured output 33,030).
        o.resolution = 0.01;
        o.spread = 0.005;
        const NormalizeReport r = normalize(m, o);
        CHECK_FALSE(r.operation_cap_reached);
        CHECK(m.n_faces() > 10000);
    }

    TEST_CASE("a narrower band LD gives a more even result (the paper's spread control)")
    {
        gen::CubeOptions uneven;
        uneven.uneven = true;
        uneven.n = 16;
        const std::pair<std::string, IndexedMesh> cases[] = {{"bumpy sphere", bumpy_sphere()},
                                                             {"uneven cube", gen::make_cube(uneven)}};
        for (const auto& c : cases)
        {
            const std::string& name = c.first; // not a structured binding: CAPTURE's lambda needs clang 16 for those
            const IndexedMesh& mesh = c.second;
            CAPTURE(name);
            double spread[4] = {0, 0, 0, 0};
            const double bands[4] = {1.0, 0.5, 0.2, 0.05}; // LD / L0
            for (int i = 0; i < 4; ++i)
            {
                NormalizeOptions o = relative_normalize_options(mesh, 2.0, 0.005);
                o.spread = bands[i] * o.resolution;
                const Run r = run(mesh, o);
                const EdgeLengthStats s = edge_length_stats(r.out);
                spread[i] = s.relative_spread();
                CHECK(s.max <= (o.resolution + 0.5 * o.spread) * (1 + 1e-6));
            }
            // Measured IQR/median, LD = L0, L0/2, L0/5, L0/20: bumpy sphere
            // 0.264, 0.184, 0.184, 0.176; uneven cube 0.235, 0.205, 0.204,
            // 0.196. At L0/20 the weight W of most short edges is below
            // float's range; when the queue keys lost it (before EdgeKey
            // kept their logarithm), those collapses went in index order and
            // the bumpy sphere measured 0.215.
            MESSAGE(name << ": IQR/median " << spread[0] << ", " << spread[1] << ", " << spread[2] << ", "
                         << spread[3]);
            CHECK(spread[1] <= 0.9 * spread[0]);
            CHECK(spread[2] <= 1.02 * spread[1]);
            CHECK(spread[3] <= 1.02 * spread[2]);
        }
    }

    TEST_CASE("hybrid placement: mostly half-edge collapses, without endpoint's thin faces")
    {
        // The share of output faces with an angle under 20 degrees, and of
        // collapses that left their kept vertex where it was.
        struct Kept : MeshOpObserver
        {
            std::size_t collapses = 0, kept = 0;
            void on_split(const SplitEvent&) override {}
            void on_collapse(const CollapseEvent& e) override
            {
                ++collapses;
                kept += e.new_position == e.kept_position;
            }
            void on_flip(const FlipEvent&) override {}
            void on_move(const MoveEvent&) override {}
        };
        struct Outcome
        {
            double thin = 0, kept = 0;
        };
        const std::pair<std::string, IndexedMesh> cases[] = {{"bumpy sphere", bumpy_sphere()}, {"terrain", terrain()}};
        for (const auto& [name, mesh] : cases)
        {
            auto outcome = [&, &mesh = mesh](CollapsePlacement placement) {
                NormalizeOptions o = relative_normalize_options(mesh, 2.0, 0.002);
                o.collapse.placement = placement;
                Kept k;
                o.observer = &k;
                const Run r = run(mesh, o);
                REQUIRE(k.collapses > 0);
                return Outcome{triangle_quality(r.out).small_angle_fraction, double(k.kept) / double(k.collapses)};
            };
            const Outcome plane = outcome(CollapsePlacement::plane_projection),
                          endpoint = outcome(CollapsePlacement::endpoint),
                          hybrid = outcome(CollapsePlacement::hybrid);
            MESSAGE(name << ": faces with an angle under 20 deg: plane " << plane.thin << ", endpoint " << endpoint.thin
                         << ", hybrid " << hybrid.thin << "; collapses keeping a vertex: plane " << plane.kept
                         << ", endpoint " << endpoint.kept << ", hybrid " << hybrid.kept);
            // Measured: the bumpy sphere 0 / 0.19% / 0.08% thin faces and 0 /
            // 79% / 72% collapses keeping a vertex; the terrain 0.18% / 4.1% /
            // 0.93% and 4% / 96% / 60%.
            CHECK(hybrid.kept >= 0.5);
            CHECK(hybrid.thin <= 0.6 * endpoint.thin);
            CHECK(hybrid.thin <= plane.thin + 0.01);
        }
    }

    TEST_CASE("flat regions collapse for free and boundaries keep their shape")
    {
        // A finely, unevenly tessellated flat square with a hole: every
        // collapse in the plane costs nothing, and the outline must survive.
        gen::RangeImageOptions ro;
        ro.width = 64;
        ro.height = 48;
        const IndexedMesh range = gen::make_range_image(ro);
        const NormalizeOptions o = relative_normalize_options(range, 3.0, 1e-4);
        const Run r = run(range, o);
        const HausdorffResult h = hausdorff(r.out, range);
        CHECK(h.distance <= o.max_shape_change);
        CHECK(topology_summary(r.out).boundary_loops == topology_summary(range).boundary_loops);
    }

    TEST_CASE("determinism: the same input and options give bit-identical output")
    {
        gen::SphereOptions so;
        so.frequency = 24;
        so.unevenness = 3.0f;
        so.bump_amplitude = 0.1f;
        const IndexedMesh s = gen::make_sphere(so);
        const NormalizeOptions o = relative_normalize_options(s, 2.0, 0.002);
        const Run a = run(s, o), b = run(s, o);
        REQUIRE(a.out.positions.size() == b.out.positions.size());
        CHECK(std::memcmp(a.out.positions.data(), b.out.positions.data(), a.out.positions.size() * 12) == 0);
        CHECK(a.out.triangles == b.out.triangles);
    }

    TEST_CASE("observer sees every operation")
    {
        gen::SphereOptions so;
        so.frequency = 20;
        so.unevenness = 3.0f;
        const IndexedMesh s = gen::make_sphere(so);
        NormalizeOptions o = relative_normalize_options(s, 2.0, 0.005);
        Recorder rec;
        o.observer = &rec;
        const Run r = run(s, o);
        CHECK(rec.splits == r.report.splits);
        CHECK(rec.collapses == r.report.collapses);
        CHECK(rec.flips == r.report.flips);
        CHECK(rec.moves == r.report.moves);
        CHECK(rec.collapses > 0);
        CHECK(rec.positions_ok);
        CHECK(rec.max_acc == doctest::Approx(r.report.max_accumulated_shape_change));
    }
}
