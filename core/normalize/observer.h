// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// How the normalizer reports the operations it applies, so that an op log
/// (or a viewer, or a test) can follow them without the normalizer knowing
/// it exists — the mutation-callback idea of geometry-central.
/// Callbacks run right after the mesh was changed. Handles of removed
/// elements still identify them (the mesh only marks them deleted).

#include "core/surface_mesh.h"

#include <Eigen/Core>

namespace meshres {

/// An edge (from, to) was split at `position`, creating `new_vertex`.
struct SplitEvent
{
    Edge edge;              ///< the split edge; it now joins `from` and `new_vertex`
    Vertex from, to;        ///< endpoints of halfedge(edge, 0) before the split
    Vertex wing_left;       ///< opposite vertex of the face left of from->to (invalid on a boundary)
    Vertex wing_right;      ///< opposite vertex of the face right of from->to (invalid on a boundary)
    Vertex new_vertex;
    Eigen::Vector3f position;
};

/// Halfedge `removed -> kept` was collapsed; `kept` moved to `new_position`.
struct CollapseEvent
{
    Halfedge halfedge;      ///< removed -> kept, as it was before the collapse
    Vertex removed, kept;
    Vertex wing_left;       ///< third vertex of the face left of removed->kept (invalid on a boundary)
    Vertex wing_right;      ///< third vertex of the face right of it (invalid on a boundary)
    Eigen::Vector3f removed_position, kept_position; ///< before the collapse
    Eigen::Vector3f new_position;
    double shape_change;             ///< bound on the local two-sided distance (length units)
    double accumulated_shape_change; ///< bound on the distance to the input after it (length units)
};

/// Edge (a, b), with faces (a, b, c) and (b, a, d), was flipped into (c, d).
/// Flips are an addition to the paper: they even out valences between
/// rounds of splits and collapses, under the same shape-change bound.
struct FlipEvent
{
    Edge edge;        ///< the flipped edge; halfedge(edge, 0) is now d->c
    Vertex a, b;      ///< endpoints before (halfedge(edge, 0) was a->b)
    Vertex c, d;      ///< endpoints after
    double shape_change;             ///< bound on the local two-sided distance
    double accumulated_shape_change; ///< bound on the distance to the input after it
};

/// Vertex `vertex` moved (tangential relaxation, an addition to the paper).
struct MoveEvent
{
    Vertex vertex;
    Eigen::Vector3f old_position, new_position;
    double shape_change;             ///< bound on the local two-sided distance
    double accumulated_shape_change; ///< bound on the distance to the input after it
};

/// Receives every operation the normalizer applies, in order.
class MeshOpObserver
{
public:
    virtual ~MeshOpObserver() = default;
    virtual void on_split(const SplitEvent& event) = 0;
    virtual void on_collapse(const CollapseEvent& event) = 0;
    virtual void on_flip(const FlipEvent& event) = 0;
    virtual void on_move(const MoveEvent& event) = 0;
};

} // namespace meshres
