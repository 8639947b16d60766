// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The invertible operation log: every split, collapse, flip and move the
/// normalizer applies, recorded through the observer hook, so that the run
/// can be replayed on the input (bit-exact) or undone on the result (back
/// to the input's positions bit-exactly and its connectivity up to
/// renumbering of edges and faces). This is the hierarchy's raw material:
/// the progressive stream (stream/) stores these records coarse to fine.
///
/// Records refer to vertices only: vertex handles are stable during a run
/// (the mesh never compacts) and `SurfaceMesh::vertex_split` can reuse a
/// removed vertex's handle, so undo and redo keep them.

#include "core/normalize/observer.h"
#include "core/surface_mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace meshres {

enum class OpKind : std::uint8_t
{
    split,    ///< edge (a, b) split at p[0], creating vertex v; wings c (left), d (right)
    collapse, ///< v (at p[0]) collapsed into a (which was at p[1], is now at p[2]); wings c, d
    flip,     ///< edge (a, b), with opposite vertices c (left) and d (right), flipped into (c, d)
    move,     ///< v moved from p[0] to p[1]
};

/// One operation. Invalid wings mean the edge was on the boundary there.
struct OpRecord
{
    OpKind kind;
    Vertex v, a, b, c, d;      ///< as OpKind says for each kind (unused ones invalid)
    Eigen::Vector3f p[3];      ///< positions in mesh units, as OpKind says (unused ones zero)
};

/// Records the normalizer's operations (attach as NormalizeOptions::observer).
class OpLog : public MeshOpObserver
{
public:
    void on_split(const SplitEvent& e) override;
    void on_collapse(const CollapseEvent& e) override;
    void on_flip(const FlipEvent& e) override;
    void on_move(const MoveEvent& e) override;

    const std::vector<OpRecord>& records() const { return records_; }
    std::size_t size() const { return records_.size(); }

    /// Replays records [first, last) on `mesh`, which must be in the state
    /// right before record `first` (e.g. `build_surface_mesh(input)` for 0).
    /// \throws InvalidArgument if a record does not fit the mesh (checked
    ///         before it changes anything), or first > last or last > size().
    void apply(SurfaceMesh& mesh, std::size_t first, std::size_t last) const;

    /// Undoes records [first, last) in reverse order on `mesh`, which must be
    /// in the state right after record `last - 1`.
    /// \throws InvalidArgument as apply().
    void revert(SurfaceMesh& mesh, std::size_t first, std::size_t last) const;

private:
    std::vector<OpRecord> records_;
};

} // namespace meshres
