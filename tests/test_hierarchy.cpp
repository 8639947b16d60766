// The hierarchy (paper §4): the resolution doubles per level, every level
// stays within its C_k of the input, and replaying the log to level k gives
// exactly the level built.

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/topology.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

using namespace meshres;

namespace {

// An unevenly tessellated bumpy sphere: 20·frequency² triangles.
IndexedMesh bumpy_sphere(int frequency)
{
    gen::SphereOptions so;
    so.frequency = frequency;
    so.unevenness = 2.0f;
    so.bump_amplitude = 0.05f;
    return gen::make_sphere(so);
}

} // namespace

TEST_SUITE("hierarchy")
{
    TEST_CASE("levels double in resolution, stay within C_k, and replay exactly")
    {
        const IndexedMesh sphere = bumpy_sphere(60); // 72k triangles
        HierarchyOptions o = relative_hierarchy_options(sphere, 0.001, 4);
        // The paper's equation-4 placement, half-edge collapses, and hybrid.
        for (const CollapsePlacement placement :
             {CollapsePlacement::plane_projection, CollapsePlacement::endpoint, CollapsePlacement::hybrid})
        {
            CAPTURE(int(placement));
            o.normalize.collapse.placement = placement;
            const Hierarchy h = build_hierarchy(sphere, o);
            REQUIRE(h.levels.size() == 4);
            if (placement != CollapsePlacement::plane_projection)
            {
                // Most collapses leave their kept vertex where it was; the
                // others fall back to equation (4).
                std::size_t collapses = 0, moved = 0;
                for (const OpRecord& r : h.log.records())
                    if (r.kind == OpKind::collapse)
                    {
                        ++collapses;
                        moved += r.p[1] != r.p[2];
                    }
                MESSAGE("placement " << int(placement) << ": " << moved << " of " << collapses
                                     << " collapses moved the kept vertex");
                CHECK(collapses > sphere.n_vertices() / 2);
                CHECK(moved < collapses / (placement == CollapsePlacement::endpoint ? 5 : 2));
            }
            const TopologySummary t0 = topology_summary(sphere);
            for (std::size_t k = 0; k < h.levels.size(); ++k)
            {
                const HierarchyLevel& l = h.levels[k];
                MESSAGE("level " << k << ": " << l.faces << " faces, median " << l.edges.median << " (target "
                                 << l.resolution_target << "), iqr/median " << l.edges.relative_spread() << ", hausdorff "
                                 << l.hausdorff << " <= bound " << l.bound << " <= C_k " << l.max_shape_change);
                CHECK(l.hausdorff <= l.max_shape_change);
                CHECK(l.bound <= l.max_shape_change);
                if (k > 0)
                {
                    // The paper's §4 check: the median doubles per level, within
                    // 10%. This needs C_k to grow as 4^k (HierarchyOptions).
                    const double ratio = l.edges.median / h.levels[k - 1].edges.median;
                    MESSAGE("  median ratio to level " << k - 1 << ": " << ratio);
                    CHECK(ratio >= 1.8);
                    CHECK(ratio <= 2.2);
                    CHECK(l.faces < h.levels[k - 1].faces);
                }
                else
                {
                    CHECK(std::abs(l.edges.median - l.resolution_target) <= 0.1 * l.resolution_target);
                }
                // Replaying the log to level k gives the mesh the builder
                // measured: its counts, and every order statistic of its edge
                // lengths to the bit (a moved vertex or another face would
                // change some length).
                const IndexedMesh replayed = extract_level(h, k);
                CHECK(replayed.n_faces() == l.faces);
                CHECK(replayed.n_vertices() == l.vertices);
                CHECK(topology_summary(replayed).euler == t0.euler);
                const EdgeLengthStats e = edge_length_stats(replayed);
                CHECK(e.count == l.edges.count);
                CHECK(e.min == l.edges.min);
                CHECK(e.q1 == l.edges.q1);
                CHECK(e.median == l.edges.median);
                CHECK(e.q3 == l.edges.q3);
                CHECK(e.max == l.edges.max);
                // The mean sums in edge order, which renumbering changes.
                CHECK(std::abs(e.mean - l.edges.mean) <= 1e-12 * l.edges.mean);
            }
            CHECK_THROWS(extract_level(h, 9));
        }
    }

    TEST_CASE("a level stopped at the operation cap is an error, not a finer next level")
    {
        // Refining to a tenth of the input's resolution takes far more than
        // 1,000 operations; level 1 would then refine again.
        const IndexedMesh sphere = bumpy_sphere(12);
        HierarchyOptions o = relative_hierarchy_options(sphere, 0.001, 3);
        o.resolution = 0.1 * edge_length_stats(sphere).median;
        o.spread = 0.5 * o.resolution;
        o.normalize.max_operations = 1000;
        o.measure_hausdorff = false;
        try
        {
            build_hierarchy(sphere, o);
            FAIL("expected InvalidArgument");
        }
        catch (const InvalidArgument& e)
        {
            CHECK(std::string(e.what()).find("level 0: the normalizer stopped at its operation cap") !=
                  std::string::npos);
        }
    }

    TEST_CASE("invalid hierarchy options are refused before any level")
    {
        const IndexedMesh sphere = bumpy_sphere(8);
        const HierarchyOptions good = relative_hierarchy_options(sphere, 0.001, 2);
        HierarchyOptions o = good;
        for (const double growth : {0.0, -4.0, std::nan(""), double(INFINITY)})
        {
            o.shape_change_growth = growth;
            CHECK_THROWS_AS(build_hierarchy(sphere, o), InvalidArgument);
        }
        o = good;
        o.max_levels = 0;
        CHECK_THROWS_AS(build_hierarchy(sphere, o), InvalidArgument);
        o = good;
        o.normalize.relax_budget = 2; // a level's own options, as normalize() checks them
        CHECK_THROWS_AS(build_hierarchy(sphere, o), InvalidArgument);
    }

    TEST_CASE("coarse levels take their own rounds; level 0 does not depend on them")
    {
        const IndexedMesh sphere = bumpy_sphere(40); // 32k triangles
        HierarchyOptions o = relative_hierarchy_options(sphere, 0.001, 3);
        o.measure_hausdorff = false;
        o.coarse_rounds = 5;
        const Hierarchy five = build_hierarchy(sphere, o);
        o.coarse_rounds = 1;
        const Hierarchy one = build_hierarchy(sphere, o);
        REQUIRE(five.levels.size() == 3);
        REQUIRE(one.levels.size() == 3);
        // Flips and relaxation moves after level 0, by setting.
        auto between_rounds = [](const Hierarchy& h) {
            std::size_t n = 0;
            for (std::size_t i = h.levels[0].op_end; i < h.log.size(); ++i)
                n += h.log.records()[i].kind == OpKind::flip || h.log.records()[i].kind == OpKind::move;
            return n;
        };
        const std::size_t coarse_five = five.log.size() - five.levels[0].op_end,
                          coarse_one = one.log.size() - one.levels[0].op_end;
        MESSAGE("operations after level 0: " << coarse_five << " with 5 rounds (" << between_rounds(five)
                                             << " flips and moves), " << coarse_one << " with 1");
        CHECK(between_rounds(one) == 0);
        CHECK(between_rounds(five) > coarse_five / 10);
        CHECK(coarse_one < coarse_five);
        // Level 0 is the same mesh, bit for bit.
        CHECK(one.levels[0].op_end == five.levels[0].op_end);
        const IndexedMesh a = extract_level(one, 0), b = extract_level(five, 0);
        REQUIRE(a.positions.size() == b.positions.size());
        CHECK(std::memcmp(a.positions.data(), b.positions.data(), 12 * a.positions.size()) == 0);
        CHECK(a.triangles == b.triangles);
        // The paper's algorithm alone keeps coarse levels about as even and
        // still doubles the median.
        for (std::size_t k = 1; k < 3; ++k)
        {
            const double s1 = one.levels[k].edges.relative_spread(), s5 = five.levels[k].edges.relative_spread();
            const double r = one.levels[k].edges.median / one.levels[k - 1].edges.median;
            MESSAGE("level " << k << ": iqr/median " << s1 << " (1 round) against " << s5
                             << " (5), median ratio " << r);
            CHECK(s1 <= 1.25 * s5);
            CHECK(r >= 1.8);
            CHECK(r <= 2.2);
            CHECK(one.levels[k].bound <= one.levels[k].max_shape_change);
        }
    }
}
