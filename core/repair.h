// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Cleaning an `IndexedMesh` so that a manifold, consistently oriented
/// halfedge mesh can be built from it.
///
/// Postcondition of `repair` (what `SurfaceMesh` construction relies on):
///  - every index < n_vertices(), no face repeats a vertex, no face has zero
///    area (see `RepairOptions::degenerate_area_ratio`), no two faces use the
///    same vertex set;
///  - every undirected edge is used by at most 2 faces and, if by 2, in
///    opposite directions (consistent orientation);
///  - the faces around every vertex form a single fan (connected through
///    edges incident to the vertex);
///  - every vertex is referenced and indices are compact.

#include "core/indexed_mesh.h"

#include <cstddef>
#include <string>
#include <vector>

namespace meshres {

struct RepairOptions
{
    /// When false, a non-manifold edge, a non-manifold vertex or a
    /// non-orientable component is refused with `InputError` instead of
    /// being fixed. Degenerate/duplicate faces, flips and unreferenced
    /// vertices are always fixed.
    bool allow_nonmanifold_fix = true;
    /// A face is degenerate when twice its area is <= this ratio times its
    /// longest edge squared (computed in double), i.e. its height over the
    /// longest edge is below ratio × that edge. Scale-independent; the
    /// default only removes faces that are flat to within float rounding of
    /// exact collinearity. Faces with non-finite positions are degenerate too.
    double degenerate_area_ratio = 1e-12;
    /// File name used in `InputError` messages (may be empty).
    std::string file;
};

/// What `repair` changed. All counts are zero for a mesh that was already clean.
struct RepairReport
{
    std::size_t degenerate_faces = 0;      ///< repeated vertex index or zero area, removed
    std::size_t duplicate_faces = 0;       ///< same vertex set as an earlier face, removed
    std::size_t nonmanifold_edges = 0;     ///< edges that had more than 2 faces
    std::size_t nonmanifold_faces = 0;     ///< faces removed to make those edges manifold
    std::size_t flipped_faces = 0;         ///< faces reversed to agree with their component
    std::size_t cut_edges = 0;             ///< edges cut to make non-orientable parts orientable
    std::size_t split_vertices = 0;        ///< vertex copies added for extra fans
    std::size_t unreferenced_vertices = 0; ///< vertices removed because no face used them

    /// True when any count is non-zero.
    bool changed() const;
    /// One human-readable line per non-zero count, e.g. "removed 3 degenerate faces".
    std::vector<std::string> warnings() const;
};

/// Repairs `mesh` in place; see the file comment for the postcondition. Steps,
/// in order (each counted in the report):
///  1. remove degenerate faces, then exact duplicates (first one kept);
///  2. for every edge with > 2 faces keep the first face (in face order) and
///     the first later face using the edge in the opposite direction (else
///     simply the second face), and remove the others;
///  3. per edge-connected component, breadth-first from its lowest-numbered
///     face (which is never flipped), flip faces to agree with their
///     neighbours; where a component is non-orientable the conflicting edge
///     is cut: the two faces stop being neighbours across it;
///  4. split non-manifold vertices: the fan holding the lowest-numbered face
///     keeps the vertex, every other fan gets a copy appended (a cut edge
///     always separates fans at both its ends, which realises the cut);
///  5. remove unreferenced vertices and compact (order otherwise preserved).
/// Surviving faces keep their relative order and first vertex. Deterministic,
/// O(n) expected time apart from sorting each vertex's small edge list.
/// \throws InvalidArgument  an index >= n_vertices().
/// \throws InputError       `allow_nonmanifold_fix` is false and the mesh has a
///                          non-manifold edge or vertex or is non-orientable,
///                          e.g. "non-manifold edge between vertices 12 and 40"
///                          (indices of the input mesh). `mesh` is then unchanged.
RepairReport repair(IndexedMesh& mesh, const RepairOptions& options = {});

} // namespace meshres
