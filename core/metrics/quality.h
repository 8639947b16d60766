// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Triangle shape quality (angles) and orientation flips against a reference
/// surface: the sanity checks that accompany edge-length normalization.

#include "core/geometry/bvh.h"
#include "core/indexed_mesh.h"

#include <cstddef>

namespace meshres {

/// Parameters of triangle_quality.
struct QualityOptions
{
    /// Faces whose smallest angle is below this (degrees) count as "small-angle" faces.
    double small_angle_deg = 20.0;
    /// A face is degenerate when twice its area is <= this times its longest
    /// edge squared (i.e. the sine of its largest angle is about this small),
    /// or when it repeats a vertex index. Its angles are then not meaningful.
    double degenerate_relative_area = 1e-12;
};

/// Angle statistics of a mesh's faces, in degrees. Degenerate faces are
/// counted but excluded from every angle statistic and from the fraction.
struct QualityStats
{
    std::size_t faces = 0;            ///< all faces of the mesh
    std::size_t degenerate_faces = 0; ///< zero-area faces (see QualityOptions)
    double min_angle_deg = 0.0;       ///< smallest angle over non-degenerate faces (0 if none)
    double max_angle_deg = 0.0;       ///< largest angle over non-degenerate faces (0 if none)
    double mean_min_angle_deg = 0.0;  ///< mean over non-degenerate faces of their smallest angle
    /// Fraction of non-degenerate faces whose smallest angle is < QualityOptions::small_angle_deg.
    double small_angle_fraction = 0.0;
};

/// Computes QualityStats in double precision, one pass, O(F).
/// \throws InvalidArgument if a face refers to a vertex index >= n_vertices().
QualityStats triangle_quality(const IndexedMesh& mesh, const QualityOptions& options = {});

/// Parameters of count_flipped_faces.
struct FlipOptions
{
    /// A face is flipped when its normal and the reference normal make more
    /// than this angle (degrees, in [0, 180]).
    double max_angle_deg = 90.0;
    /// Worker threads; 0 = hardware concurrency.
    unsigned threads = 0;
};

/// Counts faces of `result` whose orientation disagrees with `reference`.
///
/// For every face of `result` with nonzero area, the closest point of
/// `reference` to its centroid is found (BVH); the face is *flipped* when
/// its normal makes more than `options.max_angle_deg` with the normal of the
/// reference face holding that point. Faces whose closest reference face has
/// zero area are not counted (an exact zero: not QualityOptions' threshold). Where the closest point lies on an edge or
/// vertex shared by several reference faces (e.g. on a sharp crease) one of
/// them is used, so faces near creases sharper than max_angle_deg can be
/// misjudged; with the default 90° only creases sharper than 90° matter.
/// Builds a BVH of `reference` (~60 bytes per reference face).
/// \throws InvalidArgument for out-of-range vertex indices or max_angle_deg outside [0, 180].
std::size_t count_flipped_faces(const IndexedMesh& result, const IndexedMesh& reference,
                                const FlipOptions& options = {});

/// Same, reusing a BVH built over `reference` (its face indices must refer to `reference.triangles`).
std::size_t count_flipped_faces(const IndexedMesh& result, const IndexedMesh& reference,
                                const TriangleBvh& reference_bvh, const FlipOptions& options = {});

} // namespace meshres
