// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Halfedge triangle mesh with typed handles over structure-of-arrays storage,
/// in the style of pmp-library's SurfaceMesh:
///  - the two halfedges of edge e are 2e and 2e+1, so opposite(h) = h ^ 1;
///  - a vertex stores an outgoing halfedge, and a boundary vertex stores its
///    outgoing *boundary* halfedge (one whose face is invalid);
///  - boundary halfedges are linked by next/prev around each hole.
/// Removal only marks elements deleted, so handles stay valid during a run of
/// local operations; `to_indexed()` compacts.

#include "core/indexed_mesh.h"
#include "core/mesh_arrays.h"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace meshres {

/// Base of the typed handles: a 32-bit index, invalid = 0xffffffff.
template <class Tag>
struct Handle
{
    static constexpr std::uint32_t invalid_index = 0xffffffffu;
    std::uint32_t idx = invalid_index;

    constexpr Handle() = default;
    constexpr explicit Handle(std::uint32_t i) : idx(i) {}
    constexpr bool is_valid() const { return idx != invalid_index; }
    constexpr friend bool operator==(Handle a, Handle b) { return a.idx == b.idx; }
    constexpr friend bool operator!=(Handle a, Handle b) { return a.idx != b.idx; }
    constexpr friend bool operator<(Handle a, Handle b) { return a.idx < b.idx; }
};


using Vertex = Handle<struct VertexTag>;
using Halfedge = Handle<struct HalfedgeTag>;
using Edge = Handle<struct EdgeTag>;
using Face = Handle<struct FaceTag>;

/// A manifold, consistently oriented triangle mesh, possibly with boundary.
class SurfaceMesh
{
public:
    // ---- sizes ------------------------------------------------------------
    /// Sizes of the handle ranges, deleted elements included.
    std::size_t vertices_size() const { return vpos_.size(); }
    std::size_t halfedges_size() const { return n_halfedges_; }
    std::size_t edges_size() const { return n_halfedges_ / 2; }
    std::size_t faces_size() const { return n_faces_; }

    /// Counts of live elements.
    std::size_t n_vertices() const { return vpos_.size() - deleted_vertices_; }
    std::size_t n_edges() const { return edges_size() - deleted_edges_; }
    std::size_t n_faces() const { return n_faces_ - deleted_faces_; }

    // ---- construction -----------------------------------------------------
    void reserve(std::size_t vertices, std::size_t edges, std::size_t faces);
    Vertex add_vertex(const Eigen::Vector3f& p);
    /// Allocates an edge (two halfedges) from a to b; connectivity is the caller's.
    Halfedge new_edge(Vertex a, Vertex b);
    Face new_face();

    // ---- connectivity -----------------------------------------------------
    Vertex to_vertex(Halfedge h) const { return Vertex(hto_[h.idx]); }
    Vertex from_vertex(Halfedge h) const { return Vertex(hto_[h.idx ^ 1u]); }
    Halfedge next(Halfedge h) const { return Halfedge(hnext_[h.idx]); }
    Halfedge prev(Halfedge h) const { return Halfedge(hprev_[h.idx]); }
    static Halfedge opposite(Halfedge h) { return Halfedge(h.idx ^ 1u); }
    static Edge edge(Halfedge h) { return Edge(h.idx >> 1); }
    static Halfedge halfedge(Edge e, unsigned i) { return Halfedge((e.idx << 1) | i); }
    Face face(Halfedge h) const { return Face(hface_[h.idx]); }
    Halfedge halfedge(Vertex v) const { return Halfedge(vhe_[v.idx]); }
    Halfedge halfedge(Face f) const { return Halfedge(fhe_[f.idx]); }
    /// Next outgoing halfedge around from_vertex(h) (clockwise).
    Halfedge cw_rotated(Halfedge h) const { return next(opposite(h)); }
    /// Previous outgoing halfedge around from_vertex(h) (counter-clockwise).
    Halfedge ccw_rotated(Halfedge h) const { return opposite(prev(h)); }
    /// Cache hints, no effect on the mesh: the memory that to_vertex(h) and
    /// cw_rotated(h) read, and that halfedge(v) and position(v) read.
    /// Out-of-range handles are ignored.
    void prefetch_rotation(Halfedge h) const
    {
        if (h.idx < n_halfedges_)
        {
            __builtin_prefetch(hto_.data() + h.idx);
            __builtin_prefetch(hnext_.data() + (h.idx ^ 1u));
        }
    }
    void prefetch_vertex(Vertex v) const
    {
        if (v.idx < vhe_.size())
        {
            __builtin_prefetch(vhe_.data() + v.idx);
            __builtin_prefetch(vpos_.data() + v.idx);
        }
    }

    bool is_boundary(Halfedge h) const { return !face(h).is_valid(); }
    bool is_boundary(Edge e) const { return is_boundary(halfedge(e, 0)) || is_boundary(halfedge(e, 1)); }
    bool is_boundary(Vertex v) const
    {
        Halfedge h = halfedge(v);
        return !(h.is_valid() && (!has_boundary_ || face(h).is_valid()));
    }
    /// Whether the mesh has (or had) a boundary. Operations never open one in
    /// a closed mesh, so a closed mesh skips boundary searches.
    bool has_boundary() const { return has_boundary_; }
    bool is_isolated(Vertex v) const { return !halfedge(v).is_valid(); }

    bool is_deleted(Vertex v) const { return vdel_[v.idx] != 0; }
    bool is_deleted(Edge e) const { return edel_[e.idx] != 0; }
    bool is_deleted(Face f) const { return fdel_[f.idx] != 0; }

    /// Number of edges incident to v.
    unsigned valence(Vertex v) const;
    /// valence(v) <= k, stopping after k + 1 steps around v.
    bool valence_at_most(Vertex v, unsigned k) const;
    /// The halfedge from a to b, or invalid.
    Halfedge find_halfedge(Vertex a, Vertex b) const;
    /// The three vertices of a triangle, in order.
    void face_vertices(Face f, Vertex out[3]) const;

    /// Calls fn(Halfedge) for each outgoing halfedge of v.
    template <class Fn>
    void for_each_outgoing(Vertex v, Fn&& fn) const
    {
        Halfedge h0 = halfedge(v);
        if (!h0.is_valid())
            return;
        Halfedge h = h0;
        do
        {
            fn(h);
            h = cw_rotated(h);
        } while (h != h0);
    }

    // ---- geometry ---------------------------------------------------------
    const Eigen::Vector3f& position(Vertex v) const { return vpos_[v.idx]; }
    void set_position(Vertex v, const Eigen::Vector3f& p) { vpos_[v.idx] = p; }
    Eigen::Vector3d point(Vertex v) const { return vpos_[v.idx].cast<double>(); }
    double edge_length(Edge e) const;
    std::span<const Eigen::Vector3f> positions() const { return vpos_; }

    // ---- local operations -------------------------------------------------
    /// Whether collapsing h (from_vertex(h) into to_vertex(h)) keeps the mesh a
    /// manifold of the same topology: the link condition, no closing of a
    /// hole or bridging of two boundary points through the interior, no
    /// collapse of a triangle component or tetrahedron-like valence-3 wings.
    bool is_collapse_ok(Halfedge h) const;

    /// Collapses h: from_vertex(h) is deleted, to_vertex(h) is kept.
    /// \pre is_collapse_ok(h). The caller sets the kept vertex's position.
    void collapse(Halfedge h);

    /// The inverse of `collapse`: splits `kept` into itself and a new vertex
    /// at `position`, re-creating the faces (new, kept, wing_left) and
    /// (kept, new, wing_right). The new vertex takes over kept's edges that
    /// lie clockwise after wing_right and before wing_left; an invalid wing
    /// means that side is a boundary edge. Applied right after
    /// `collapse(h)` with h's wings, it restores the connectivity exactly
    /// (the new edges and faces get new handles; the vertex gets `reuse`
    /// when that is a deleted vertex, else a new handle, so that undoing a
    /// sequence of collapses can keep every vertex handle).
    /// \pre both wings are neighbours of kept (or invalid, kept then on the
    ///      boundary); at least one is valid.
    /// \throws InvalidArgument when the wings do not bound a fan of kept.
    Vertex vertex_split(Vertex kept, Vertex wing_left, Vertex wing_right, const Eigen::Vector3f& position,
                        Vertex reuse = Vertex());
    /// vertex_split with the wings given as kept's outgoing halfedges
    /// towards them (invalid: that side is a boundary), which saves the two
    /// searches when the caller walked kept's ring already.
    /// \pre to_left, to_right leave kept; at least one is valid.
    /// \throws InvalidArgument, before any change, when a valid one does not
    ///         leave kept; on a corrupt mesh (the wings bound no fan of kept,
    ///         found while re-pointing halfedges), after some changed.
    /// \throws std::length_error when the arrays would exceed 2^32 − 1 elements.
    Vertex vertex_split(Vertex kept, Halfedge to_left, Halfedge to_right, const Eigen::Vector3f& position,
                        Vertex reuse = Vertex());

    /// Splits edge e at point p: one new vertex, and two new faces (one on a
    /// boundary edge). The new vertex's outgoing halfedge is returned,
    /// pointing at to_vertex of halfedge(e,0) before the split.
    Halfedge split(Edge e, const Eigen::Vector3f& p);

    /// Whether flipping interior edge e keeps the mesh manifold: the new
    /// diagonal does not exist yet and neither endpoint drops below valence
    /// 3 (2 on the boundary).
    bool is_flip_ok(Edge e) const;

    /// Flips e = (a, b) with faces (a, b, c) and (b, a, d) into (c, d):
    /// the faces become (a, d, c) and (d, b, c); halfedge(e, 0) becomes d->c.
    /// \pre is_flip_ok(e).
    void flip(Edge e);

    /// Live mesh as a compact indexed mesh; vertex and face order follow
    /// handle order, isolated vertices are dropped.
    IndexedMesh to_indexed() const;

    /// Verifies every connectivity invariant; returns false and fills `why`
    /// on the first violation. Linear time; for tests and debug checks.
    bool is_valid(std::string* why = nullptr) const;

private:
    /// new_edge() without the invalid next, prev and face, for a caller that
    /// sets all six (vertex_split: they were written twice).
    Halfedge new_edge_unlinked(Vertex a, Vertex b)
    {
        const std::uint32_t h = n_halfedges_;
        if (std::size_t(h) + 2 > hto_.size())
            grow_halfedges();
        hto_[h] = b.idx;
        hto_[h + 1] = a.idx;
        edel_[h >> 1] = 0;
        n_halfedges_ = h + 2;
        return Halfedge(h);
    }
    void set_next(Halfedge h, Halfedge n)
    {
        hnext_[h.idx] = n.idx;
        hprev_[n.idx] = h.idx;
    }
    void adjust_outgoing_halfedge(Vertex v);
    /// Replaces, in its face loop, opposite(removed) by keep; used when a
    /// triangle degenerates into a two-edge loop during collapse.
    void substitute_halfedge(Halfedge keep, Halfedge removed);
    void delete_edge_(Edge e)
    {
        edel_[e.idx] = 1;
        ++deleted_edges_;
    }

    detail::MeshArray<Eigen::Vector3f> vpos_;
    detail::MeshArray<std::uint32_t> vhe_;
    // Halfedge, edge and face arrays hold at least n_halfedges_ (n_halfedges_ / 2,
    // n_faces_) elements and grow a chunk at a time (grow_halfedges,
    // grow_faces), so that a new edge is a few stores rather than eleven
    // push_backs: vertex splits are the reader's hottest operation.
    detail::MeshArray<std::uint32_t> hto_, hnext_, hprev_, hface_;
    detail::MeshArray<std::uint32_t> fhe_;
    detail::MeshArray<std::uint8_t> vdel_;
    detail::MeshArray<std::uint8_t> edel_, fdel_;
    std::uint32_t n_halfedges_ = 0, n_faces_ = 0;
    void grow_halfedges();
    void grow_faces();
    std::size_t deleted_vertices_ = 0, deleted_edges_ = 0, deleted_faces_ = 0;
    bool has_boundary_ = false; // set by build_surface_mesh; holes close, but never open

    friend SurfaceMesh build_surface_mesh(const IndexedMesh&);
};

/// Builds the halfedge mesh from an indexed mesh.
/// \pre the mesh satisfies the postcondition of `repair()`: every edge is used
///      by at most two faces with opposite orientation, every vertex's faces
///      form one fan, no face repeats a vertex.
/// \throws InvalidArgument naming the first violation (out-of-range index,
///         a face repeating a vertex, non-manifold edge or vertex,
///         inconsistent orientation, more elements than 32-bit handles hold).
/// Deterministic: handles follow the input order (edges by sorted vertex pair).
SurfaceMesh build_surface_mesh(const IndexedMesh& mesh);

} // namespace meshres
