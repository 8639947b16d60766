// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The order in which the writer stores the records of one level span (the
/// op log from one level back to the next finer one, undone record by
/// record). Only the state at the end of a span must be the builder's, so
/// the writer may
///  - drop a move whose position is overwritten by a later move of the same
///    vertex, or whose vertex a later collapse removes, within the span;
///  - drop a move that directly follows a vertex split placing its vertex,
///    the split writing the moved position instead (ScheduleOptions): a
///    position feeds only predictions until the span ends, and the writer
///    codes against the state the reader has;
///  - reorder records that commute. Two records commute when neither
///    changes a vertex whose neighbourhood the other reads or changes
///    (the sets below), so every order that keeps each such pair in log
///    order reaches the same mesh. Records get the earliest "wave" after
///    every record they conflict with; inside a wave all commute, and the
///    writer sorts them by record type, then by their first vertex's rank
///    (VertexCells), so that the ranks are small deltas.
/// Read and changed sets, in the builder's vertex handles: a vertex split of
/// k with wings l and r reads k, l and r (its neighbours' positions feed the
/// prediction, but the writer codes against whatever they are when the split
/// comes, so they are not a conflict), changes k and the new vertex, and
/// changes the rings of the new vertex's neighbours; a collapse of v reads
/// and changes v's closed ring; a flip its four vertices. A vertex split
/// relabels the faces of one fan of k, those between its wings, and adds two
/// faces at the wings, so its ring changes do not order it against another
/// vertex split: two splits conflict only when the centre or new vertex of
/// one is the centre, new vertex or a wing of the other (splits whose new
/// vertices share a neighbour commute). Likewise a collapse of v merges the
/// faces around v only, so two collapses conflict only when one removes a
/// neighbour of the other's vertex. Against other records the ring changes
/// count as changes. Positions are a separate resource: a split
/// places k and the new vertex, a collapse removes v, a move places its
/// vertex; two records that place the same vertex conflict. Connectivity
/// never depends on positions, so a move conflicts with nothing else.

#include "core/oplog/op_log.h"
#include "core/surface_mesh.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace meshres::stream::detail {

inline constexpr std::size_t kNoMove = std::size_t(-1);

struct ScheduledRecord
{
    std::size_t log_index; ///< the op log record this undoes
    std::uint32_t wave;    ///< records of one wave (a group: consecutive, same number) commute
    /// A vertex split (log collapse) may take over the next move of its kept
    /// or new vertex (ScheduleOptions::fold_moves): the log index of that
    /// move, whose position the split writes instead, or kNoMove.
    std::size_t kept_move = kNoMove, new_move = kNoMove;
};

struct ScheduleOptions
{
    /// Order tile by tile, about this many vertices each (0: by waves only).
    std::size_t tile_vertices = 0;
    /// The tile of each vertex of `run` (by handle), when the caller has
    /// them (the writer's cell ranges, VertexCells); empty: the span's
    /// vertices in Morton order of their positions, cut every
    /// `tile_vertices`. A vertex split's new vertex joins its kept vertex's.
    std::span<const std::uint32_t> tiles;
    /// Let a vertex split write the final position of its kept and new
    /// vertex when the next position write of that vertex in the span is a
    /// move, and drop the move: it saves the move's type and first vertex.
    bool fold_moves = false;
    /// Keep each vertex split that undoes an equation-4 collapse (its kept
    /// vertex moved) after the position writes that precede it in the log
    /// of every neighbour of its kept vertex, so that its predictions read
    /// the ring where the collapse had it: what inverting equation 4 needs
    /// (KeptPrediction::equation4). More order means more waves. Measured at
    /// 14 bits, paper's placement: the shared meshes' levels 0.1-3.9%
    /// smaller, a 100k-triangle sphere's 0.6% larger, the cylinder's 1.8% and
    /// the 1M-triangle sphere's 2.6%; with mirrored kept vertices it costs
    /// 0.2-0.9%, tile by tile 2.2% on the 100k sphere. The writer uses it
    /// for untiled equation-4 streams without cells.
    bool splits_follow_ring_positions = false;
};

/// Schedules the span that undoes log records [stop, from). `run` is the
/// mesh in the builder's handles at the state after record from − 1; it is
/// left at the state before record `stop`. Returns the kept records by wave
/// (stable within a wave: stream order).
///
/// `options.tile_vertices` > 0 orders for locality instead: the span's vertices are
/// cut into tiles of about that many, consecutive in Morton order of their
/// positions, and the records go tile by tile, each tile as far as its
/// records are ready (lowest wave first), so that a reader works on one
/// region (a few hundred kilobytes of mesh for 4096 vertices) at a time
/// instead of sweeping the whole mesh once per wave. Then `wave` numbers
/// groups (runs of one tile and one wave), which commute as waves do.
/// Spans with at most `tile_vertices` vertices come out as without tiles.
/// \throws InvalidArgument if a record does not fit `run`.
std::vector<ScheduledRecord> schedule_span(const OpLog& log, std::size_t stop, std::size_t from, SurfaceMesh& run,
                                           const ScheduleOptions& options = {});

} // namespace meshres::stream::detail
