// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Combinatorial summary of an indexed triangle mesh: counts, boundary loops,
/// connected components, Euler characteristic, manifoldness and genus.
/// Works directly on IndexedMesh (no halfedge structure), so it also
/// describes meshes a halfedge structure could not hold.

#include "core/indexed_mesh.h"

#include <cstddef>

namespace meshres {

/// Topology of an IndexedMesh.
///
/// Conventions:
/// - Only *proper* faces (three distinct vertex indices) take part; faces
///   that repeat an index are counted in `degenerate_faces` and otherwise
///   ignored. Geometrically degenerate (zero-area) faces with distinct
///   indices are proper.
/// - `vertices` counts vertices referenced by a proper face; the others
///   (unreferenced, "isolated") are counted in `isolated_vertices` and are not
///   components.
/// - A *fan* of a vertex v is a maximal set of faces around v connected
///   through edges at v shared by exactly two faces. A manifold vertex has
///   one fan.
/// - A boundary edge is used by exactly one face. Boundary loops are traced
///   by walking, at each vertex, from the boundary edge at one end of a fan
///   to the boundary edge at its other end. This is exactly the boundary of
///   the surface obtained by splitting every non-manifold vertex into one copy
///   per fan (what a halfedge structure stores): a boundary that touches
///   itself at a vertex (figure-eight) is one loop, the two triangles of a
///   bowtie have a loop each. A boundary chain that stops at a non-manifold
///   edge is counted as one loop.
struct TopologySummary
{
    std::size_t vertices = 0;          ///< V: vertices referenced by proper faces
    std::size_t edges = 0;             ///< E: unique undirected edges of proper faces
    std::size_t faces = 0;             ///< F: proper faces
    std::size_t degenerate_faces = 0;  ///< faces repeating a vertex index (ignored elsewhere)
    std::size_t isolated_vertices = 0; ///< positions not referenced by any proper face
    std::size_t boundary_edges = 0;    ///< edges used by exactly one face
    std::size_t boundary_loops = 0;    ///< closed boundary cycles (see the conventions above)
    std::size_t components = 0;        ///< edge-connected face components
    long long euler = 0;               ///< V - E + F
    /// Edges used by more than two faces, or by two faces in the same
    /// direction (an orientation flip between them; the surface may still be
    /// manifold and orientable there, see `inconsistently_oriented_edges`).
    std::size_t nonmanifold_edges = 0;
    /// The part of `nonmanifold_edges` that is two faces using the edge in the same direction.
    std::size_t inconsistently_oriented_edges = 0;
    std::size_t nonmanifold_vertices = 0; ///< vertices with more than one fan
    /// Every component can be oriented consistently (only meaningful when manifold()).
    bool orientable = true;
    /// Sum of the components' genera, g_c = (2 - χ_c - b_c) / 2, when every
    /// component is an orientable 2-manifold (with or without boundary):
    /// no edge with more than two faces, no vertex with several fans, and a
    /// consistent orientation exists. Otherwise -1. 0 for an empty mesh.
    long long genus = -1;

    /// No edge with > 2 faces and no vertex with several fans (orientation not required).
    bool manifold() const { return nonmanifold_edges == inconsistently_oriented_edges && nonmanifold_vertices == 0; }
    bool closed() const { return boundary_edges == 0; }
};

/// Computes the TopologySummary of `mesh` in O(F log F) time and O(F) memory.
/// \throws InvalidArgument if a face refers to a vertex index >= n_vertices().
TopologySummary topology_summary(const IndexedMesh& mesh);

} // namespace meshres
