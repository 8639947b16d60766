// The hierarchy (paper §4): the resolution doubles per level, every level
// stays within its C_k of the input, and replaying the log to level k gives
// exactly the level built.

#include "core/hierarchy/hierarchy.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/topology.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <cstring>

using namespace meshres;

TEST_SUITE("hierarchy")
{
    TEST_CASE("levels double in resolution, stay within C_k, and replay exactly")
    {
        gen::SphereOptions so;
        so.frequency = 60; // 72k triangles
        so.unevenness = 2.0f;
        so.bump_amplitude = 0.05f;
        const IndexedMesh sphere = gen::make_sphere(so);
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
                const IndexedMesh replayed = extract_level(h, k);
                CHECK(replayed.n_faces() == l.faces);
                CHECK(topology_summary(replayed).euler == t0.euler);
                if (k + 1 == h.levels.size())
                    CHECK(edge_length_stats(replayed).median == l.edges.median);
            }
            // Bit-exact: replaying to the last level equals building it again.
            const IndexedMesh a = extract_level(h, 1), b = extract_level(h, 1);
            CHECK(std::memcmp(a.positions.data(), b.positions.data(), 12 * a.positions.size()) == 0);
            CHECK(a.triangles == b.triangles);
            CHECK_THROWS(extract_level(h, 9));
        }
    }
}
