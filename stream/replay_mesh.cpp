// Copyright meshres developers. MIT licence.
// The reader's mesh: record operations, their inverses and the position
// predictors. Everything here is a function of the connectivity, the vertex
// numbers and the stored positions only (never of halfedge handles, which
// differ after an undo and redo), so writer and reader agree.

#include "stream/replay_mesh.h"

#include "core/error.h"

#include <algorithm>
#include <cstring>

namespace meshres::stream::detail {

namespace {

std::int64_t floor_div(std::int64_t a, std::int64_t b) // b > 0
{
    const std::int64_t q = a / b;
    return q - ((a % b != 0) && (a < 0));
}

std::uint32_t float_bits(float f)
{
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

float bits_float(std::uint32_t u)
{
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

} // namespace

VertexPos storable_position(const Quantization& q, const Eigen::Vector3f& p)
{
    VertexPos r;
    if (q.enabled())
    {
        r.q = q.to_grid(p);
        r.p = q.to_position(r.q);
    }
    else
        r.p = p;
    return r;
}

void position_residuals(const Quantization& q, const VertexPos& actual, const VertexPos& predicted,
                        std::uint64_t out[3])
{
    for (int k = 0; k < 3; ++k)
        out[k] = q.enabled() ? zigzag(actual.q[k] - predicted.q[k])
                             : std::uint64_t(float_bits(actual.p[k]) ^ float_bits(predicted.p[k]));
}

bool position_from_residuals(const Quantization& q, const VertexPos& predicted, const std::uint64_t in[3],
                             VertexPos& out)
{
    if (q.enabled())
    {
        // Predictions and residuals are bounded by 2^40: no overflow.
        if (predicted.q.cwiseAbs().maxCoeff() > (std::int64_t(1) << 40))
            return false;
        for (int k = 0; k < 3; ++k)
            out.q[k] = predicted.q[k] + unzigzag(in[k]);
        if (!q.in_range(out.q))
            return false;
        out.p = q.to_position(out.q);
        return true;
    }
    for (int k = 0; k < 3; ++k)
        out.p[k] = bits_float(float_bits(predicted.p[k]) ^ std::uint32_t(in[k]));
    return out.p.allFinite();
}

void ReplayMesh::reset(const IndexedMesh& base, const std::vector<GridPoint>& grid, const Quantization& q)
{
    quant_ = q;
    mesh_ = build_surface_mesh(base);
    next_id_ = std::uint32_t(mesh_.vertices_size());
    grid_.clear();
    if (quant_.enabled())
    {
        grid_.resize(grid.size());
        for (std::size_t i = 0; i < grid.size(); ++i)
            for (int k = 0; k < 3; ++k)
                grid_[i][k] = std::int32_t(grid[i][k]);
    }
}

VertexPos ReplayMesh::position(Vertex v) const
{
    VertexPos r;
    r.p = mesh_.position(v);
    if (quant_.enabled())
        r.q = GridPoint(grid_[v.idx][0], grid_[v.idx][1], grid_[v.idx][2]);
    return r;
}

bool ReplayMesh::is_storable(const VertexPos& p) const
{
    return quant_.enabled() ? quant_.in_range(p.q) : p.p.allFinite();
}

void ReplayMesh::set(Vertex v, const VertexPos& p)
{
    mesh_.set_position(v, p.p);
    if (quant_.enabled())
    {
        if (v.idx >= grid_.size())
            grid_.resize(v.idx + 1);
        for (int k = 0; k < 3; ++k)
            grid_[v.idx][k] = std::int32_t(p.q[k]);
    }
}

void ReplayMesh::save(UndoEntry& e, Vertex v) const
{
    for (int k = 0; k < 3; ++k)
        e.pos[k] = quant_.enabled() ? std::uint32_t(grid_[v.idx][k]) : float_bits(mesh_.position(v)[k]);
}

VertexPos ReplayMesh::saved(const UndoEntry& e) const
{
    VertexPos r;
    if (quant_.enabled())
    {
        r.q = GridPoint(std::int32_t(e.pos[0]), std::int32_t(e.pos[1]), std::int32_t(e.pos[2]));
        r.p = quant_.to_position(r.q);
    }
    else
        r.p = Eigen::Vector3f(bits_float(e.pos[0]), bits_float(e.pos[1]), bits_float(e.pos[2]));
    return r;
}

std::span<const Halfedge> ReplayMesh::ring(Vertex v)
{
    ring_.clear();
    const Halfedge h0 = mesh_.halfedge(v);
    if (!h0.is_valid())
        return {};
    std::size_t start = 0;
    std::uint32_t smallest = Vertex::invalid_index;
    Halfedge h = h0;
    do
    {
        const std::uint32_t w = mesh_.to_vertex(h).idx;
        if (w < smallest)
        {
            smallest = w;
            start = ring_.size();
        }
        ring_.push_back(h);
        h = mesh_.cw_rotated(h);
    } while (h != h0 && ring_.size() <= mesh_.halfedges_size());
    // A boundary vertex stores its boundary halfedge: that is the start.
    if (!mesh_.is_boundary(v) && start != 0)
        std::rotate(ring_.begin(), ring_.begin() + std::ptrdiff_t(start), ring_.end());
    return ring_;
}

VertexPos ReplayMesh::predict_new(Vertex kept, int il, int ir) const
{
    const int n = int(ring_.size());
    // Which ring indices move to the new vertex (see SurfaceMesh::vertex_split).
    auto moves = [&](int i) {
        if (il >= 0 && ir >= 0)
        {
            const int d = (i - ir + n) % n;
            return d > 0 && d < (il - ir + n) % n;
        }
        if (ir < 0)
            return i < il;
        return i > ir;
    };
    const VertexPos c = position(kept);
    VertexPos r;
    if (quant_.enabled())
    {
        GridPoint sum[2] = {GridPoint::Zero(), GridPoint::Zero()};
        std::int64_t count[2] = {0, 0};
        for (int i = 0; i < n; ++i)
        {
            if (i == il || i == ir)
                continue;
            const int side = moves(i) ? 1 : 0;
            const auto& g = grid_[mesh_.to_vertex(ring_[std::size_t(i)]).idx];
            sum[side] += GridPoint(g[0], g[1], g[2]);
            ++count[side];
        }
        for (int k = 0; k < 3; ++k)
        {
            const std::int64_t stay = count[0] ? floor_div(sum[0][k], count[0]) : c.q[k];
            const std::int64_t go = count[1] ? floor_div(sum[1][k], count[1]) : c.q[k];
            r.q[k] = c.q[k] + floor_div(3 * (go - stay), 16);
        }
        r.p = quant_.to_position(r.q);
        return r;
    }
    Eigen::Vector3d sum[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    int count[2] = {0, 0};
    for (int i = 0; i < n; ++i)
    {
        if (i == il || i == ir)
            continue;
        const int side = moves(i) ? 1 : 0;
        sum[side] += mesh_.point(mesh_.to_vertex(ring_[std::size_t(i)]));
        ++count[side];
    }
    const Eigen::Vector3d p = c.p.cast<double>();
    const Eigen::Vector3d stay = count[0] ? Eigen::Vector3d(sum[0] / count[0]) : p;
    const Eigen::Vector3d go = count[1] ? Eigen::Vector3d(sum[1] / count[1]) : p;
    r.p = (p + 0.1875 * (go - stay)).cast<float>();
    return r;
}

VertexPos ReplayMesh::predict_kept(Vertex kept, const VertexPos& new_pos) const
{
    const VertexPos c = position(kept);
    VertexPos r;
    if (quant_.enabled())
    {
        r.q = 2 * c.q - new_pos.q;
        r.p = quant_.to_position(r.q);
    }
    else
        r.p = (2.0 * c.p.cast<double>() - new_pos.p.cast<double>()).cast<float>();
    return r;
}

Vertex ReplayMesh::split(Vertex kept, int il, int ir, const VertexPos& new_pos, const VertexPos& kept_pos,
                         std::vector<UndoEntry>* journal)
{
    const Vertex wl = il >= 0 ? mesh_.to_vertex(ring_[std::size_t(il)]) : Vertex();
    const Vertex wr = ir >= 0 ? mesh_.to_vertex(ring_[std::size_t(ir)]) : Vertex();
    UndoEntry e{RecordType::vertex_split, kept.idx, 0, 0, 0, {}};
    save(e, kept);
    // A vertex number freed by undoing this split is taken again.
    const Vertex reuse = next_id_ < mesh_.vertices_size() ? Vertex(next_id_) : Vertex();
    const Vertex nv = mesh_.vertex_split(kept, wl, wr, new_pos.p, reuse);
    if (journal)
        journal->push_back(e);
    ++next_id_;
    set(nv, new_pos);
    set(kept, kept_pos);
    return nv;
}

void ReplayMesh::collapse(Halfedge h, std::vector<UndoEntry>* journal)
{
    const Vertex removed = mesh_.from_vertex(h);
    if (journal)
    {
        const Vertex wl = mesh_.is_boundary(h) ? Vertex() : mesh_.to_vertex(mesh_.next(h));
        const Halfedge o = SurfaceMesh::opposite(h);
        const Vertex wr = mesh_.is_boundary(o) ? Vertex() : mesh_.to_vertex(mesh_.next(o));
        // The collapse keeps `into` where it is: only the removed vertex's
        // position comes back on undo.
        UndoEntry e{RecordType::edge_collapse, removed.idx, mesh_.to_vertex(h).idx, wl.idx, wr.idx, {}};
        save(e, removed);
        journal->push_back(e);
    }
    mesh_.collapse(h);
}

void ReplayMesh::flip(Edge e, std::vector<UndoEntry>* journal)
{
    mesh_.flip(e);
    if (journal)
    {
        const Halfedge h = SurfaceMesh::halfedge(e, 0);
        journal->push_back(UndoEntry{RecordType::flip, mesh_.from_vertex(h).idx, mesh_.to_vertex(h).idx, 0, 0, {}});
    }
}

void ReplayMesh::move(Vertex v, const VertexPos& p, std::vector<UndoEntry>* journal)
{
    if (journal)
    {
        UndoEntry e{RecordType::move, v.idx, 0, 0, 0, {}};
        save(e, v);
        journal->push_back(e);
    }
    set(v, p);
}

void ReplayMesh::undo(const UndoEntry& e)
{
    auto fail = [] { throw InvalidArgument("stream: cannot undo a record: the mesh is not in the state after it"); };
    switch (e.type)
    {
    case RecordType::vertex_split:
    {
        if (next_id_ == 0)
            fail();
        const Vertex nv(next_id_ - 1), kept(e.a);
        const Halfedge h = mesh_.find_halfedge(nv, kept);
        if (!h.is_valid() || !mesh_.is_collapse_ok(h))
            fail();
        mesh_.collapse(h);
        --next_id_;
        set(kept, saved(e));
        break;
    }
    case RecordType::edge_collapse:
    {
        const Vertex removed(e.a), into(e.b), wl(e.c), wr(e.d);
        if (e.a >= mesh_.vertices_size() || !mesh_.is_deleted(removed) || !is_live(e.b) ||
            (wl.is_valid() && !is_live(e.c)) || (wr.is_valid() && !is_live(e.d)))
            fail();
        const VertexPos p = saved(e);
        mesh_.vertex_split(into, wl, wr, p.p, removed); // SurfaceMesh::vertex_split checks the wings
        set(removed, p);
        break;
    }
    case RecordType::flip:
    {
        const Halfedge h = mesh_.find_halfedge(Vertex(e.a), Vertex(e.b));
        if (!h.is_valid() || !mesh_.is_flip_ok(SurfaceMesh::edge(h)))
            fail();
        mesh_.flip(SurfaceMesh::edge(h));
        break;
    }
    case RecordType::move:
        set(Vertex(e.a), saved(e));
        break;
    }
}

} // namespace meshres::stream::detail
