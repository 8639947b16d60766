// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The base block's mesh (stream/FORMAT.md, "Base payload"): faces in
/// breadth-first order over edge adjacency, a gate bit per edge whose face
/// across is not decoded yet saying whether a new face lies across it, each
/// face's third corner as "new vertex", one of the few vertices it can close
/// against, or a back-reference, and each vertex's position as the residual
/// of a parallelogram prediction, as mesh compression codecs do.

#include "core/indexed_mesh.h"
#include "stream/replay_mesh.h"

#include <string>
#include <vector>

namespace meshres::stream::detail {

/// A base mesh in the reader's numbering, with grid coordinates when quantized.
struct BaseMesh
{
    IndexedMesh mesh;
    std::vector<GridPoint> grid;
};

/// Codes `base`. Returns its kBaseSections sections; `decoded` receives the
/// mesh as a reader will number it, with positions as the stream stores them,
/// and `reader_id[i]` the reader's number of base vertex i.
/// \pre base is a manifold, compact mesh (as SurfaceMesh::to_indexed makes).
/// \throws InvalidArgument if it is not.
std::vector<std::string> encode_base(const IndexedMesh& base, const Quantization& q, BaseMesh& decoded,
                                     std::vector<std::uint32_t>& reader_id);

/// Decodes a base of `vertices` vertices and `faces` faces. Allocates no more
/// than the sections could describe. \returns false with `why` when malformed.
bool decode_base(const std::vector<std::string>& sections, std::uint32_t vertices, std::uint32_t faces,
                 const Quantization& q, BaseMesh& out, std::string& why);

} // namespace meshres::stream::detail
