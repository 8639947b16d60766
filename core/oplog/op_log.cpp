// Copyright meshres developers. MIT licence.
// Redo and undo of the normalizer's operations. Each inverse is the
// operation that exactly undoes it on the mesh as the forward operation left
// it: split <-> collapse of the new vertex into `to`, collapse <-> vertex
// split with the recorded wings, flip <-> flip of the new diagonal, move <->
// move back.

#include "core/oplog/op_log.h"

#include "core/error.h"

#include <string>

namespace meshres {

void OpLog::on_split(const SplitEvent& e)
{
    records_.push_back({OpKind::split, e.new_vertex, e.from, e.to, e.wing_left, e.wing_right, {e.position, {}, {}}});
}

void OpLog::on_collapse(const CollapseEvent& e)
{
    records_.push_back({OpKind::collapse,
                        e.removed,
                        e.kept,
                        {},
                        e.wing_left,
                        e.wing_right,
                        {e.removed_position, e.kept_position, e.new_position}});
}

void OpLog::on_flip(const FlipEvent& e)
{
    records_.push_back({OpKind::flip, {}, e.a, e.b, e.c, e.d, {}});
}

void OpLog::on_move(const MoveEvent& e)
{
    records_.push_back({OpKind::move, e.vertex, {}, {}, {}, {}, {e.old_position, e.new_position, {}}});
}

namespace {

Halfedge require_halfedge(const SurfaceMesh& m, Vertex from, Vertex to, std::size_t i)
{
    const Halfedge h = (from.is_valid() && to.is_valid() && from.idx < m.vertices_size() && to.idx < m.vertices_size())
                           ? m.find_halfedge(from, to)
                           : Halfedge();
    if (!h.is_valid())
        throw InvalidArgument("op log record " + std::to_string(i) + " does not fit the mesh: no edge " +
                              std::to_string(from.idx) + "-" + std::to_string(to.idx));
    return h;
}

// A move's vertex: one the mesh has.
Vertex require_vertex(const SurfaceMesh& m, Vertex v, std::size_t i)
{
    if (!v.is_valid() || v.idx >= m.vertices_size() || m.is_deleted(v))
        throw InvalidArgument("op log record " + std::to_string(i) + " does not fit the mesh: no vertex " +
                              std::to_string(v.idx));
    return v;
}

void require_range(std::size_t first, std::size_t last, std::size_t size)
{
    if (first > last || last > size)
        throw InvalidArgument("op log: records [" + std::to_string(first) + ", " + std::to_string(last) +
                              ") are not in a log of " + std::to_string(size));
}

} // namespace

void OpLog::apply(SurfaceMesh& m, std::size_t first, std::size_t last) const
{
    require_range(first, last, records_.size());
    for (std::size_t i = first; i < last; ++i)
    {
        const OpRecord& r = records_[i];
        switch (r.kind)
        {
        case OpKind::split:
        {
            // Split along the recorded direction so new handles match the run.
            const Halfedge h = require_halfedge(m, r.a, r.b, i);
            const Edge e = SurfaceMesh::edge(h);
            if (SurfaceMesh::halfedge(e, 0) != h)
                throw InvalidArgument("op log record " + std::to_string(i) + ": split direction differs");
            m.split(e, r.p[0]);
            break;
        }
        case OpKind::collapse:
        {
            const Halfedge h = require_halfedge(m, r.v, r.a, i);
            if (!m.is_collapse_ok(h))
                throw InvalidArgument("op log record " + std::to_string(i) + ": collapse not allowed here");
            m.collapse(h);
            m.set_position(r.a, r.p[2]);
            break;
        }
        case OpKind::flip:
        {
            const Edge e = SurfaceMesh::edge(require_halfedge(m, r.a, r.b, i));
            if (!m.is_flip_ok(e))
                throw InvalidArgument("op log record " + std::to_string(i) + ": flip not allowed here");
            m.flip(e);
            break;
        }
        case OpKind::move:
            m.set_position(require_vertex(m, r.v, i), r.p[1]);
            break;
        }
    }
}

void OpLog::revert(SurfaceMesh& m, std::size_t first, std::size_t last) const
{
    require_range(first, last, records_.size());
    for (std::size_t i = last; i-- > first;)
    {
        const OpRecord& r = records_[i];
        switch (r.kind)
        {
        case OpKind::split:
        {
            // The new vertex collapses back into `to`; nobody else moved.
            const Halfedge h = require_halfedge(m, r.v, r.b, i);
            if (!m.is_collapse_ok(h))
                throw InvalidArgument("op log record " + std::to_string(i) + ": cannot undo split");
            m.collapse(h);
            break;
        }
        case OpKind::collapse:
            require_halfedge(m, r.a, r.c.is_valid() ? r.c : r.d, i);
            m.vertex_split(r.a, r.c, r.d, r.p[0], r.v);
            m.set_position(r.a, r.p[1]);
            break;
        case OpKind::flip:
        {
            const Edge e = SurfaceMesh::edge(require_halfedge(m, r.c, r.d, i));
            if (!m.is_flip_ok(e))
                throw InvalidArgument("op log record " + std::to_string(i) + ": cannot undo flip");
            m.flip(e);
            break;
        }
        case OpKind::move:
            m.set_position(require_vertex(m, r.v, i), r.p[0]);
            break;
        }
    }
}

} // namespace meshres
