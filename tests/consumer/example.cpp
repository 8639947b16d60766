// Copyright meshres developers. MIT licence.
// The README's library example, built against an installed meshres by the
// test install_and_consume: an even sampling of a mesh, then a progressive
// stream of it decoded as it arrives and stepped through at random.
// Exits 1, saying why, when a result is not what the library promises.

#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/normalizer.h"
#include "stream/replayer.h"
#include "stream/stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

int main(int argc, char** argv)
{
    using namespace meshres;
    if (argc != 2)
        return std::fprintf(stderr, "usage: meshres_example MESH\n"), 2;
    int failures = 0;
    auto expect = [&](bool ok, const char* what) {
        if (!ok)
            std::fprintf(stderr, "FAILED: %s\n", what), ++failures;
    };
    try
    {
        const IndexedMesh input = read_mesh(argv[1]); // .obj .off .ply .stl .glb .gltf .drc

        // 1. Even sampling (the paper's length normalization): L0 = 2 x the
        //    median edge, LD = L0 / 2, C_MAX = 0.1% of the bounding-box diagonal.
        const NormalizeOptions options = relative_normalize_options(input, 2.0, 0.001);
        SurfaceMesh mesh = build_surface_mesh(input);
        const NormalizeReport report = normalize(mesh, options);
        const IndexedMesh even = mesh.to_indexed();
        const EdgeLengthStats before = edge_length_stats(input), after = edge_length_stats(even);
        const double distance = hausdorff(input, even).distance;
        std::printf("normalize: %zu splits, %zu collapses; median %.4g -> %.4g (L0 %.4g), iqr/median %.3f -> %.3f; "
                    "Hausdorff %.3g (C_MAX %.3g)\n",
                    report.splits, report.collapses, before.median, after.median, options.resolution,
                    before.relative_spread(), after.relative_spread(), distance, options.max_shape_change);
        // The bound is the promise (up to the float32 rounding of split
        // midpoints, normalizer.h); the median reaches L0 only where C_MAX
        // lets collapses through (on fandisk's creases it stops 11% short).
        const double c_max = options.max_shape_change * (1 + 1e-6);
        expect(report.max_accumulated_shape_change <= c_max, "the shape change bound <= C_MAX");
        expect(distance <= c_max, "the measured Hausdorff distance <= C_MAX");

        // 2. A progressive stream: 4 levels (L doubles per level), positions on
        //    a 14-bit grid, records all the way back to the input.
        const Hierarchy hierarchy = build_hierarchy(input, relative_hierarchy_options(input, 0.001, 4));
        stream::WriteOptions write;
        write.quantize_bits = 14;
        const std::string bytes = stream::encode(hierarchy, write);
        std::printf("stream: %zu levels, %zu bytes, %.1f bits per input vertex\n", hierarchy.levels.size(),
                    bytes.size(), 8.0 * double(bytes.size()) / double(input.n_vertices()));

        // 3. Decoded as it arrives, 4 KiB at a time: each whole block is a state.
        stream::Decoder decoder;
        std::size_t states = 0;
        for (std::size_t at = 0; at < bytes.size(); at += 4096)
            if (decoder.feed(bytes.data() + at, std::min<std::size_t>(4096, bytes.size() - at)) > 0)
                ++states;
        decoder.finish();
        std::printf("decoder: %zu states on the way, %zu blocks, finest %zu vertices\n", states,
                    decoder.blocks().size(), decoder.mesh().n_vertices());
        expect(decoder.complete() && decoder.error().empty(), "the whole stream decodes");
        expect(decoder.mesh().n_faces() == input.n_faces(), "the finest state has the input's faces");

        // 4. Random access, both ways: a level, then a resolution at record granularity.
        stream::Replayer replayer(bytes);
        replayer.seek_level(0);
        expect(replayer.mesh().n_faces() == hierarchy.levels[0].faces, "level 0 has the faces the builder made");
        const double target = 2 * hierarchy.levels[0].edges.median;
        replayer.seek_resolution(target);
        std::printf("replayer: resolution %.4g for a target of %.4g, %zu faces\n", replayer.resolution(), target,
                    replayer.mesh().n_faces());
        expect(std::abs(replayer.resolution() - target) <= 0.1 * target, "seek_resolution within 10% of the target");
    }
    catch (const std::exception& e) // InputError, InvalidArgument: what and where
    {
        std::fprintf(stderr, "meshres_example: %s\n", e.what());
        return 1;
    }
    return failures ? 1 : 0;
}
