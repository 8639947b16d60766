// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The index check shared by the metrics that take an IndexedMesh. Internal:
/// not part of the public API.

#include "core/error.h"
#include "core/indexed_mesh.h"

#include <string>

namespace meshres::detail {

/// \throws InvalidArgument naming `what`, the face and the vertex when a
/// triangle refers to a vertex >= n_vertices().
inline void check_indices(const IndexedMesh& mesh, const char* what)
{
    const std::size_t nv = mesh.positions.size();
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        for (const std::uint32_t v : mesh.triangles[f])
            if (v >= nv)
                throw InvalidArgument(std::string(what) + ": face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(v) + " but there are only " + std::to_string(nv));
}

} // namespace meshres::detail
