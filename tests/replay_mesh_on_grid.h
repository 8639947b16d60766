// Copyright meshres developers. MIT licence.
#pragma once
// Reader meshes for tests of the pieces below the stream (test_replay_mesh,
// test_records): a base mesh as a reader starts from it.

#include "core/indexed_mesh.h"
#include "stream/replay_mesh.h"

#include <vector>

namespace meshres::stream::detail {

// The base mesh snapped to the grid of `q` (none when disabled), as a reader
// starts from it.
inline ReplayMesh replay_mesh_on_grid(const IndexedMesh& in, const Quantization& q, SplitPrediction prediction,
                                      bool kept_by_equation4 = true)
{
    IndexedMesh base = in;
    std::vector<GridPoint> grid;
    for (Eigen::Vector3f& p : base.positions)
    {
        if (q.enabled())
            grid.push_back(q.to_grid(p));
        p = q.snap(p);
    }
    ReplayMesh m;
    m.reset(base, grid, q, RecordCoding{prediction, kept_by_equation4 && q.enabled(), q.enabled() ? 4u : 0u});
    return m;
}

// The same on a `bits`-bit grid over the mesh's bounding box (lossless for 0).
inline ReplayMesh quantized_replay_mesh(const IndexedMesh& in, int bits,
                                        SplitPrediction prediction = SplitPrediction::per_split)
{
    const auto [lo, hi] = position_bounds(in.positions);
    const Quantization q = bits > 0 ? Quantization::over_box(bits, lo, hi) : Quantization{};
    return replay_mesh_on_grid(in, q, prediction);
}

} // namespace meshres::stream::detail
