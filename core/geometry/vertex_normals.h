// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Per-vertex normals from a mesh's own faces, for exporting levels that
/// shade correctly (each level gets normals of its own geometry).

#include "core/indexed_mesh.h"

#include <Eigen/Core>

#include <vector>

namespace meshres {

/// Area-weighted vertex normals: each vertex gets the normalized sum of the
/// (unnormalized) cross products of the faces around it, so a face counts in
/// proportion to its area. Sums are taken in double. A vertex whose sum is
/// zero or not finite (unreferenced, or only degenerate faces around it)
/// gets +Z, so every result has unit length (as glTF requires of NORMAL).
/// Deterministic. Precondition: every index < n_vertices().
/// \throws InvalidArgument for an out-of-range index.
std::vector<Eigen::Vector3f> area_weighted_normals(const IndexedMesh& mesh);

} // namespace meshres
