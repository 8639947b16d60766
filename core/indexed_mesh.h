// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The flat triangle list that every reader produces and every writer consumes.
/// Positions are float32 because every format we read stores float32 and the
/// progressive stream (stream/) must reproduce them bit-exactly.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace meshres {

using Triangle = std::array<std::uint32_t, 3>;

/// An indexed triangle mesh: positions plus counter-clockwise triangles.
/// No connectivity invariants are implied: it may be non-manifold, contain
/// degenerate faces or unreferenced vertices. See `repair.h` and `SurfaceMesh`.
struct IndexedMesh
{
    std::vector<Eigen::Vector3f> positions;
    std::vector<Triangle> triangles;

    std::size_t n_vertices() const { return positions.size(); }
    std::size_t n_faces() const { return triangles.size(); }
};

/// The axis-aligned bounding box of `positions` as (min, max), exact float
/// values per axis, referenced or not. \pre positions is not empty.
inline std::pair<Eigen::Vector3f, Eigen::Vector3f> position_bounds(const std::vector<Eigen::Vector3f>& positions)
{
    Eigen::Vector3f lo = positions.front(), hi = positions.front();
    for (const Eigen::Vector3f& p : positions)
    {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return {lo, hi};
}

} // namespace meshres
