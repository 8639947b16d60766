// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The mesh a stream reader holds: a SurfaceMesh whose vertex handles are the
/// stream's vertex numbers, the grid coordinates of a quantized stream, and
/// the four record operations with what it takes to undo each. The writer
/// drives the same class, so that it codes every record against exactly the
/// state a reader will have.

#include "core/indexed_mesh.h"
#include "core/surface_mesh.h"
#include "stream/bits.h"
#include "stream/format.h"
#include "stream/quantization.h"
#include "stream/vertex_cells.h"

#include <cstdint>
#include <span>
#include <vector>

namespace meshres::stream::detail {

/// A vertex position as the stream holds it: grid coordinates in a
/// quantized stream, else the float itself. Quantized, `p` is set only where
/// a float is needed (storable()); positions read from the mesh, predicted
/// or decoded carry the grid point alone, and ReplayMesh::set() derives the
/// mesh's float from it.
struct VertexPos
{
    GridPoint q = GridPoint::Zero();
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
};

/// A stored value of `actual` against `predicted`, three per position:
/// zigzag differences of grid coordinates, or XOR of float bits.
void position_residuals(const Quantization& q, const VertexPos& actual, const VertexPos& predicted,
                        std::uint64_t out[3]);
/// Inverse of position_residuals(); false if the result cannot be stored
/// (off the grid, or not finite). \pre in[k] < 2^40.
bool position_from_residuals(const Quantization& q, const VertexPos& predicted, const std::uint64_t in[3],
                             VertexPos& out);
/// The largest bucket of a position residual.
inline unsigned residual_max_bucket(const Quantization& q) { return q.enabled() ? unsigned(q.bits) + 2 : 32; }
/// `p` as a stream stores it.
VertexPos storable_position(const Quantization& q, const Eigen::Vector3f& p);

/// What it takes to undo one applied record (see ReplayMesh::undo).
struct UndoEntry
{
    RecordType type;
    /// split: kept, the two new-vertex shares before it; collapse: removed, into,
    /// wing left, wing right (invalid index: boundary); flip: the new edge
    /// (a, b); move: v
    std::uint32_t a, b, c, d;
    /// The position it replaced: grid coordinates, or float bits.
    std::uint32_t pos[3];
};

/// What a vertex split does to its kept vertex: move it from near the edge
/// midpoint (it undoes an equation-4 collapse: predicted as the mirror image
/// of the new vertex), leave it (it undoes a half-edge collapse,
/// CollapsePlacement::endpoint), or shift it (a half-edge collapse whose
/// vertex the span also relaxed: predicted where it is).
enum class KeptVertex : std::uint8_t
{
    mirrored,
    stays,
    shifted,
};

/// Which vertex splits of a stream say KeptVertex (file header flag bit 1).
enum class SplitPrediction : std::uint8_t
{
    /// None: every kept vertex is KeptVertex::mirrored.
    mirror,
    /// Each one, in a mode byte (a hierarchy of mostly half-edge collapses).
    per_split,
};

/// How a stream's records are coded, from its file header.
struct RecordCoding
{
    SplitPrediction prediction = SplitPrediction::mirror;
    /// Quantized: a mirrored split's kept vertex is predicted by inverting
    /// equation 4 (header flag bit 2), else as the mirror image.
    bool kept_by_equation4 = false;
    /// VertexCells; 0 unless quantized.
    unsigned cell_bits = 0;
    /// A mirrored interior split's right wing is ranked by distance from the
    /// point opposite its left wing (header flag bit 3), else coded by its
    /// offset in the ring.
    bool right_wing_by_opposition = false;
};

/// The tangent plane of a vertex's fan in a quantized stream, for positions
/// whose offset from their prediction lies in it (relaxation moves, a kept
/// vertex that slides, a new vertex an edge away from its kept one): the grid
/// coordinate along the normal's largest axis is predicted from the other
/// two. `axis` < 0: none (a lossless stream, or a fan without area).
struct FanPlane
{
    int axis = -1;
    double slope[3] = {0, 0, 0}; ///< n[k] / n[axis]; |slope| <= 1, 0 at the axis
};

class ReplayMesh
{
public:
    /// Starts from the base mesh. \pre `grid` holds one in-range point per
    /// base vertex when `quantization` is enabled (positions follow from it);
    /// coding.cell_bits is 0 and coding.kept_by_equation4 false unless it is.
    /// \throws InvalidArgument when the base is not a manifold mesh.
    void reset(const IndexedMesh& base, const std::vector<GridPoint>& grid, const Quantization& quantization,
               const RecordCoding& coding);

    /// Room for this many more vertex splits, so that replay does not
    /// reallocate (and copy) the mesh arrays as it grows.
    void reserve(std::size_t splits);

    const SurfaceMesh& mesh() const { return mesh_; }
    const Quantization& quantization() const { return quant_; }
    bool quantized() const { return quant_.enabled(); }
    /// The order records name their first vertex in.
    const VertexCells& cells() const { return cells_; }
    /// The number the next vertex split gives its new vertex.
    std::uint32_t next_id() const { return next_id_; }
    /// Whether `id` names a vertex of the current state.
    bool is_live(std::uint64_t id) const
    {
        return id < next_id_ && !mesh_.is_deleted(Vertex(std::uint32_t(id)));
    }
    /// v's position: quantized, its grid point only (`p` is left zero, as in
    /// predictions: nothing in a quantized record reads floats, and the
    /// mesh's floats are set from the grid by set()); else its float.
    VertexPos position(Vertex v) const
    {
        VertexPos r;
        if (quant_.enabled())
            r.q = GridPoint(grid_[v.idx][0], grid_[v.idx][1], grid_[v.idx][2]);
        else
            r.p = mesh_.position(v);
        return r;
    }

    /// What a ring is computed for: `positions` also gathers what
    /// fan_plane() and predict_new() read (in a quantized stream, the ring's
    /// coordinate sums and fan normal); `connectivity` skips that, for
    /// records that only change connectivity (collapse, flip).
    enum class RingFor : std::uint8_t
    {
        positions,
        connectivity,
    };

    /// The outgoing halfedges of v in clockwise order from a start that
    /// depends only on the connectivity and the vertex numbers: the boundary
    /// halfedge of a boundary vertex, else the one towards the smallest
    /// vertex number. Ring indices in records count in this order. The span
    /// is valid until the next call.
    std::span<const Halfedge> ring(Vertex v, RingFor use = RingFor::positions);

    /// Starts warming the cache for a later ring(v); each
    /// prefetch_ring_step() then loads one step of that walk, which the
    /// previous step prefetched, and prefetches the next. A ring walk is a
    /// chain of dependent loads that miss on a large mesh; spread over the
    /// record before (RecordDecoder), the misses overlap its work. Only a
    /// hint: a wrong or stale vertex costs a few loads, never a result.
    void prefetch_ring(Vertex v);
    void prefetch_ring_step();

    /// What predict_new() tells the split() that follows about a quantized
    /// prediction, for the share it used to step by (FORMAT.md, "New vertex
    /// share"): the prediction and m_go − m_stay. Empty in a lossless stream.
    struct ShareStep
    {
        bool pending = false; ///< a quantized prediction: split() steps a share
        bool edge = false;    ///< the share of a new vertex a whole edge away, else the mirrored one
        std::int64_t predicted[3] = {0, 0, 0};
        double direction[3] = {0, 0, 0};
    };

    /// Splits `kept` (SurfaceMesh::vertex_split) with the wings at ring
    /// indices il and ir of ring(kept) (-1: that side is a boundary), moves
    /// the new vertex and kept to their positions, and steps the share that
    /// `step` names (what predict_new() gave for the prediction the new
    /// vertex was coded against). Returns the new vertex.
    /// \pre the indices are valid for ring(kept) as last computed; a missing
    ///      wing only on a boundary vertex.
    Vertex split(Vertex kept, int il, int ir, const VertexPos& new_pos, const VertexPos& kept_pos,
                 const ShareStep& step, std::vector<UndoEntry>* journal);
    /// Collapses h (from_vertex into to_vertex). \pre mesh().is_collapse_ok(h).
    void collapse(Halfedge h, std::vector<UndoEntry>* journal);
    /// Flips e. \pre mesh().is_flip_ok(e).
    void flip(Edge e, std::vector<UndoEntry>* journal);
    void move(Vertex v, const VertexPos& p, std::vector<UndoEntry>* journal);
    /// Reverts the record that produced `entry`, which must be the last one applied.
    /// \throws InvalidArgument if the mesh is not in the state right after it.
    void undo(const UndoEntry& entry);

    /// Whether vertex splits carry a KeptVertex mode.
    bool split_modes() const { return coding_.prediction == SplitPrediction::per_split; }
    /// What reset() was given (kept_by_equation4 false in a lossless stream).
    const RecordCoding& coding() const { return coding_; }
    /// What a split without a mode byte does to its kept vertex. The
    /// normalizer keeps a boundary endpoint where it is when it collapses an
    /// interior edge (equation 4 applies between interior vertices and along
    /// boundary edges), so such a split is KeptVertex::shifted: kept coded
    /// against where it is. Otherwise mirrored.
    KeptVertex implied_mode(Vertex kept, bool interior_edge) const
    {
        return interior_edge && mesh_.is_boundary(kept) ? KeptVertex::shifted : KeptVertex::mirrored;
    }

    /// The prediction of a vertex split's new vertex, from the ring indices of
    /// the wings in the ring last computed (the split's kept vertex k), with k
    /// taken to be at `kept_at` (where it is, or its new place when shifted):
    /// k plus a share of the difference between the mean of the neighbours
    /// that move to the new vertex and the mean of those that stay when k is
    /// mirrored; else (the new vertex is a whole edge away) the mean of k plus
    /// a share of that difference and the centroid of the new vertex's future
    /// ring. The shares are 3/16 and 1/4 in a lossless stream; quantized,
    /// new_vertex_share(mirrored or not), which split() adapts by `step`.
    VertexPos predict_new(int il, int ir, KeptVertex mode, const VertexPos& kept_at, ShareStep& step) const;
    /// The share of a quantized split's new-vertex prediction, in 1/1024
    /// (FORMAT.md, "New vertex share"): of a mirrored split, or of a split
    /// whose new vertex is a whole edge away.
    std::int32_t new_vertex_share(bool mirrored = true) const { return mirrored ? share_ : edge_share_; }
    static constexpr std::int32_t kShareStart = 192, kShareMin = 128, kShareMax = 256;
    static constexpr std::int32_t kEdgeShareStart = 256, kEdgeShareMin = 128, kEdgeShareMax = 512;
    /// The prediction of kept's position after a split: (stays, shifted)
    /// where it is; (mirrored) the mirror image of the new vertex through
    /// kept's current position c. Quantized with coding().kept_by_equation4:
    /// the kept endpoint g for which equation 4 (on a boundary edge, its
    /// closest point of the edge) would have placed the collapse at c, found
    /// by fixed-point steps (FORMAT.md), its residuals then coded without
    /// the fan plane (kept_plane()). Quantized without it: with both wings,
    /// the mirror image shifted along the fan's normal. il and ir are the
    /// wings' indices in the ring last computed (−1: that side is a
    /// boundary).
    /// In a quantized stream both predictions hold grid coordinates only
    /// (`p` is zero): residuals and decoded positions follow from `q`.
    VertexPos predict_kept(Vertex kept, const VertexPos& new_pos, KeptVertex mode, const FanPlane& plane, int il,
                           int ir) const;
    /// The plane kept's residuals are coded against: none when
    /// predict_kept() inverted equation 4 (its prediction is then good on
    /// every axis), else `plane`.
    FanPlane kept_plane(const FanPlane& plane, KeptVertex mode) const
    {
        return coding_.kept_by_equation4 && mode == KeptVertex::mirrored ? FanPlane{} : plane;
    }

    /// The vertex numbers of the ring last computed, in ring order.
    std::span<const std::uint32_t> ring_ids() const { return {ring_ids_.data() + ring_off_, ring_n_}; }
    /// A vertex's grid coordinates. \pre quantized(), and v a vertex number given out.
    const std::array<std::int32_t, 3>& grid_point(Vertex v) const { return grid_[v.idx]; }

    /// The plane of the fan of the vertex whose ring was last computed. Its
    /// normal is the sum of the cross products of consecutive ring vertices
    /// about that vertex (the fan's faces; a boundary vertex's gap skipped),
    /// exact in 64-bit integer arithmetic on grid coordinates (modulo 2^64),
    /// gathered by ring().
    /// \throws std::logic_error if the last ring was computed for connectivity only.
    FanPlane fan_plane() const;

    /// position_residuals() against `predicted`, except that with a plane
    /// the plane's axis coordinate is predicted as the height of the plane
    /// through `anchor` above the point's other two coordinates (rounded to
    /// the grid, clamped to it), and stored last (stored_order in the .cpp).
    void residuals(const VertexPos& actual, const VertexPos& predicted, const FanPlane& plane,
                   const VertexPos& anchor, std::uint64_t out[3]) const;
    /// Inverse of residuals(); false if the result cannot be stored.
    bool from_residuals(const VertexPos& predicted, const std::uint64_t in[3], const FanPlane& plane,
                        const VertexPos& anchor, VertexPos& out) const;
    unsigned residual_max_bucket() const { return detail::residual_max_bucket(quant_); }
    VertexPos storable(const Eigen::Vector3f& p) const { return storable_position(quant_, p); }

private:
    void set(Vertex v, const VertexPos& p);
    void save(UndoEntry& e, Vertex v) const;
    VertexPos saved(const UndoEntry& e) const;

    SurfaceMesh mesh_;
    Quantization quant_;
    RecordCoding coding_;
    meshres::detail::MeshArray<std::array<std::int32_t, 3>> grid_;
    std::uint32_t next_id_ = 0;
    VertexCells cells_;
    std::vector<Halfedge> ring_;          // the last ring(): ring_n_ entries from ring_off_
    std::vector<std::uint32_t> ring_ids_; // to_vertex of ring_, same order
    std::size_t ring_n_ = 0, ring_off_ = 0;
    std::int64_t ring_sum_[3] = {0, 0, 0};     // quantized: the last ring's grid coordinate sums
    std::uint64_t ring_normal_[3] = {0, 0, 0}; // and its Newell normal (fan_plane)
    bool ring_sums_ = false;                   // whether they belong to the last ring
    mutable std::vector<float> placement_scratch_; // predict_kept(): the kept vertex's fan
    // prefetch_ring(): the vertex, then its first halfedge and the one the walk is at
    Vertex prefetch_v_;
    Halfedge prefetch_first_, prefetch_at_;
    int prefetch_steps_ = 0; // left to take; 0: idle
    std::int32_t share_ = kShareStart, edge_share_ = kEdgeShareStart; // the adaptive shares
};

} // namespace meshres::stream::detail
