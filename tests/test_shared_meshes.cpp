// The real meshes of ../shared/data at the settings: L0 = 2x the
// input resolution, C_MAX = 0.1% of the bounding-box diagonal. Skipped
// cleanly where the folder is absent.

#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/quality.h"
#include "core/metrics/topology.h"
#include "core/normalize/normalizer.h"
#include "core/repair.h"
#include "tests/test_data.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace meshres;

TEST_SUITE("shared_meshes")
{
    TEST_CASE("normalize the shared meshes at L0 = 2x, C_MAX = 0.1%")
    {
        const char* names[] = {"femur.off",      "fandisk.off",     "cylinder_locally_refined.off",
                               "elephant-with-holes.off", "three_peaks.off", "blobby.off",
                               "knot1.off",      "camel.off",       "anchor_dense.off"};
        int found = 0;
        for (const char* name : names)
        {
            const auto path = test::shared_mesh(name);
            if (!path)
                continue;
            ++found;
            IndexedMesh in = read_mesh(*path);
            repair(in);
            const EdgeLengthStats s0 = edge_length_stats(in);
            const NormalizeOptions o = relative_normalize_options(in, 2.0, 0.001);
            SurfaceMesh m = build_surface_mesh(in);
            const NormalizeReport r = normalize(m, o);
            const IndexedMesh out = m.to_indexed();
            const EdgeLengthStats s1 = edge_length_stats(out);
            const TopologySummary t0 = topology_summary(in), t1 = topology_summary(out);
            HausdorffOptions ho;
            ho.min_samples = 200'000; // dense: this is the independent check of the bound
            const HausdorffResult h = hausdorff(out, in, ho);
            MESSAGE(std::string(name) << ": faces " << in.n_faces() << " -> " << out.n_faces() << ", median " << s1.median
                         << " (L0 " << o.resolution << ", " << 100 * (s1.median - o.resolution) / o.resolution
                         << "%), iqr/median " << s0.relative_spread() << " -> " << s1.relative_spread()
                         << ", hausdorff " << h.distance << " (" << 100 * h.distance / bbox_diagonal(in)
                         << "% of diag), bound " << r.max_accumulated_shape_change << ", C_MAX "
                         << o.max_shape_change);
            CHECK(h.distance <= o.max_shape_change);
            CHECK(r.max_accumulated_shape_change <= o.max_shape_change);
            CHECK(t1.euler == t0.euler);
            CHECK(t1.boundary_loops == t0.boundary_loops);
            CHECK(t1.components == t0.components);
            CHECK(t1.manifold());
            // Every face is kept within 90 degrees of its ancestor's input normal by
            // construction. This independent check (normal at the closest input
            // point to the centroid) flags 4 faces on femur and 3 on camel, each
            // lying between two oppositely oriented input sheets at almost the
            // same distance (camel face 8041: 6.13e-5 to the opposite sheet,
            // 6.2e-5 to its own; femur: CT folds), where "closest" cannot tell
            // which sheet a face approximates. Held to 0.1% of faces.
            const std::size_t flips = count_flipped_faces(out, in);
            MESSAGE(std::string(name) << ": flipped faces by the closest-point metric: " << flips);
            CHECK(flips * 1000 <= out.n_faces());
            CHECK(std::abs(s1.median - o.resolution) < std::abs(s0.median - o.resolution));
            // No edge above L0 + LD/2 is left (the last drain splits them).
            CHECK(s1.max <= (o.resolution + 0.5 * o.spread) * (1 + 1e-6));
            CHECK_FALSE(r.operation_cap_reached);
            // At C_MAX = 0.1% the bound stops most meshes 11-46% short of L0;
            // the unevenly refined cylinder is not held back, and it is the
            // paper's case: measured 4.2% below L0, spread 0.944 -> 0.153.
            if (std::string(name) == "cylinder_locally_refined.off")
            {
                CHECK(std::abs(s1.median - o.resolution) <= 0.1 * o.resolution);
                CHECK(s1.relative_spread() <= 0.25 * s0.relative_spread());
            }
        }
        if (found == 0)
            MESSAGE("skipped: no shared meshes at " << test::shared_data_dir().string());
    }

    TEST_CASE("the unevenly refined cylinder at a narrow band, LD = L0/10")
    {
        // Its coarse edges are over 9 LD above L0 and its fine ones below,
        // so W·C of nearly every candidate is below float's range. When the
        // queue keys lost those values, the splits and collapses went in
        // index order, the first drain stopped at the operation cap (148k
        // splits, 50k collapses) and IQR/median was 0.350 with 211k faces.
        const auto path = test::shared_mesh("cylinder_locally_refined.off");
        if (!path)
        {
            MESSAGE("skipped: no shared meshes at " << test::shared_data_dir().string());
            return;
        }
        IndexedMesh in = read_mesh(*path);
        repair(in);
        NormalizeOptions o = relative_normalize_options(in, 2.0, 0.001);
        o.spread = 0.1 * o.resolution;
        SurfaceMesh m = build_surface_mesh(in);
        const NormalizeReport r = normalize(m, o);
        const IndexedMesh out = m.to_indexed();
        const EdgeLengthStats s = edge_length_stats(out);
        const double h = hausdorff(out, in).distance;
        MESSAGE("faces " << in.n_faces() << " -> " << out.n_faces() << ", median " << s.median / o.resolution
                         << " L0, iqr/median " << s.relative_spread() << ", hausdorff " << h);
        CHECK_FALSE(r.operation_cap_reached);
        CHECK(s.max <= (o.resolution + 0.5 * o.spread) * (1 + 1e-6));
        CHECK(s.relative_spread() <= 0.2); // measured 0.147 (0.149 at LD = L0/2)
        // Collapses may not make an edge above L_MAX = 1.05 L0, which holds
        // the median below L0 in so narrow a band: measured 0.84 L0.
        CHECK(std::abs(s.median - o.resolution) <= 0.2 * o.resolution);
        CHECK(h <= o.max_shape_change);
    }
}
