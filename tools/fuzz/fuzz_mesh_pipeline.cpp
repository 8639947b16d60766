// Copyright meshres developers. MIT licence.
// libFuzzer target: arbitrary bytes through a reader (the first byte picks
// the format, the collapse placement and the target), repair, the halfedge builder and,
// for small meshes, the normalizer with its invariant check. The only
// acceptable failures are InputError and InvalidArgument; anything else (a
// crash, a sanitizer report, another exception, an invalid mesh) is a bug.
//
//   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DMESHRES_BUILD_FUZZERS=ON
//   ninja -C build-fuzz fuzz_mesh_pipeline && build-fuzz/fuzz_mesh_pipeline -max_total_time=60 corpus/

#include "core/error.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/normalize/normalizer.h"
#include "core/repair.h"

#include <cstdint>
#include <iterator>
#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>

using namespace meshres;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    if (size < 1)
        return 0;
    static const MeshFormat formats[] = {MeshFormat::obj,  MeshFormat::off, MeshFormat::ply, MeshFormat::stl,
                                         MeshFormat::gltf, MeshFormat::glb, MeshFormat::drc};
    const MeshFormat format = formats[data[0] % std::size(formats)];
    const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
    try
    {
        IndexedMesh mesh = read_mesh_from_memory(bytes, format, "fuzz");
        repair(mesh);
        if (mesh.triangles.empty() || mesh.triangles.size() > 2000)
            return 0;
        SurfaceMesh m = build_surface_mesh(mesh);
        const EdgeLengthStats s = edge_length_stats(mesh);
        if (!(s.median > 0) || !std::isfinite(s.median))
            return 0;
        NormalizeOptions o;
        // The first byte also picks the collapse placement.
        static const CollapsePlacement placements[] = {CollapsePlacement::plane_projection, CollapsePlacement::midpoint,
                                                       CollapsePlacement::endpoint, CollapsePlacement::hybrid};
        o.collapse.placement = placements[(data[0] / std::size(formats)) % std::size(placements)];
        // ... and the target: coarsening with a wide band (the most
        // operations per input triangle), a narrow band (queue keys below
        // float's range), refinement (the drain's cap grows with the
        // output), and a band of almost nothing (every edge out of it).
        struct Target
        {
            double resolution_factor, band;
        };
        static const Target targets[] = {{2.0, 1.0}, {2.0, 0.05}, {0.25, 0.5}, {2.0, 1e-30}};
        const Target t = targets[(data[0] / (std::size(formats) * std::size(placements))) % std::size(targets)];
        o.resolution = t.resolution_factor * s.median;
        o.spread = t.band * o.resolution;
        o.max_shape_change = 0.5 * s.median;
        normalize(m, o);
        if (!m.is_valid())
            std::abort();
    }
    catch (const InputError&)
    {
    }
    catch (const InvalidArgument&)
    {
    }
    return 0;
}
