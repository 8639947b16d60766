// Copyright meshres developers. MIT licence.
// Halfedge triangle mesh: local operations and invariant checks.
// The collapse/split bookkeeping follows the halfedge conventions of
// pmp-library (Sieger & Botsch) and OpenMesh; the topology checks are the
// link condition of Dey et al., "Topology preserving edge contraction" (1999).

#include "core/surface_mesh.h"

#include "core/error.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace meshres {

void SurfaceMesh::reserve(std::size_t vertices, std::size_t edges, std::size_t faces)
{
    vpos_.reserve(vertices);
    vhe_.reserve(vertices);
    vdel_.reserve(vertices);
    hto_.reserve(2 * edges);
    hnext_.reserve(2 * edges);
    hprev_.reserve(2 * edges);
    hface_.reserve(2 * edges);
    edel_.reserve(edges);
    fhe_.reserve(faces);
    fdel_.reserve(faces);
}

Vertex SurfaceMesh::add_vertex(const Eigen::Vector3f& p)
{
    vpos_.push_back(p);
    vhe_.push_back(Halfedge::invalid_index);
    vdel_.push_back(0);
    return Vertex(static_cast<std::uint32_t>(vpos_.size() - 1));
}

namespace {

// Elements added per growth of the halfedge and face arrays: a slack of at
// most a few kilobytes per array, within the capacity reserve() set.
constexpr std::size_t kGrowthChunk = 1024;

// Slack elements are written before use (new_edge, new_face), so resize
// leaves them unwritten (detail::MeshArrayAllocator).
template <class T> void grow_to(detail::MeshArray<T>& v, std::size_t n)
{
    if (v.size() < n)
        v.resize(n);
}

} // namespace

void SurfaceMesh::grow_halfedges()
{
    const std::size_t n = std::size_t(n_halfedges_) + kGrowthChunk;
    if (n > Halfedge::invalid_index)
        throw std::length_error("SurfaceMesh: too many halfedges");
    for (auto* a : {&hto_, &hnext_, &hprev_, &hface_})
        grow_to(*a, n);
    grow_to(edel_, n / 2);
}

void SurfaceMesh::grow_faces()
{
    const std::size_t n = std::size_t(n_faces_) + kGrowthChunk;
    if (n > Face::invalid_index)
        throw std::length_error("SurfaceMesh: too many faces");
    grow_to(fhe_, n);
    grow_to(fdel_, n);
}

Halfedge SurfaceMesh::new_edge(Vertex a, Vertex b)
{
    const Halfedge e = new_edge_unlinked(a, b);
    const std::uint32_t h = e.idx;
    hnext_[h] = hnext_[h + 1] = Halfedge::invalid_index;
    hprev_[h] = hprev_[h + 1] = Halfedge::invalid_index;
    hface_[h] = hface_[h + 1] = Face::invalid_index;
    return e;
}

Face SurfaceMesh::new_face()
{
    const std::uint32_t f = n_faces_;
    if (std::size_t(f) + 1 > fhe_.size())
        grow_faces();
    fhe_[f] = Halfedge::invalid_index;
    fdel_[f] = 0;
    n_faces_ = f + 1;
    return Face(f);
}

unsigned SurfaceMesh::valence(Vertex v) const
{
    unsigned n = 0;
    for_each_outgoing(v, [&](Halfedge) { ++n; });
    return n;
}

bool SurfaceMesh::valence_at_most(Vertex v, unsigned k) const
{
    const Halfedge h0 = halfedge(v);
    if (!h0.is_valid())
        return true;
    Halfedge h = h0;
    for (unsigned n = 1; n <= k; ++n) // back at h0 after n steps: valence n
    {
        h = cw_rotated(h);
        if (h == h0)
            return true;
    }
    return false;
}

Halfedge SurfaceMesh::find_halfedge(Vertex a, Vertex b) const
{
    Halfedge h0 = halfedge(a);
    if (!h0.is_valid())
        return {};
    Halfedge h = h0;
    do
    {
        if (to_vertex(h) == b)
            return h;
        h = cw_rotated(h);
    } while (h != h0);
    return {};
}

void SurfaceMesh::face_vertices(Face f, Vertex out[3]) const
{
    Halfedge h = halfedge(f);
    out[0] = to_vertex(h);
    h = next(h);
    out[1] = to_vertex(h);
    h = next(h);
    out[2] = to_vertex(h);
}

double SurfaceMesh::edge_length(Edge e) const
{
    const Halfedge h = halfedge(e, 0);
    return (point(to_vertex(h)) - point(from_vertex(h))).norm();
}

void SurfaceMesh::adjust_outgoing_halfedge(Vertex v)
{
    Halfedge h0 = halfedge(v);
    if (!h0.is_valid() || !has_boundary_) // no boundary halfedge to find: skip the ring walk
        return;
    Halfedge h = h0;
    do
    {
        if (is_boundary(h))
        {
            vhe_[v.idx] = h.idx;
            return;
        }
        h = cw_rotated(h);
    } while (h != h0);
}

bool SurfaceMesh::is_collapse_ok(Halfedge h) const
{
    const Halfedge o = opposite(h);
    const Vertex v0 = to_vertex(o);
    const Vertex v1 = to_vertex(h);
    Vertex vl, vr;

    if (!is_boundary(h))
    {
        const Halfedge h1 = next(h), h2 = next(h1);
        vl = to_vertex(h1);
        // Both other edges of the face on the boundary: the face is an ear
        // whose collapse would leave a dangling edge.
        if (is_boundary(opposite(h1)) && is_boundary(opposite(h2)))
            return false;
        // An interior valence-3 wing would be left with two faces on the
        // same three vertices (a tetrahedron-like cap).
        if (!is_boundary(vl) && valence_at_most(vl, 3))
            return false;
    }
    if (!is_boundary(o))
    {
        const Halfedge o1 = next(o), o2 = next(o1);
        vr = to_vertex(o1);
        if (is_boundary(opposite(o1)) && is_boundary(opposite(o2)))
            return false;
        if (!is_boundary(vr) && valence_at_most(vr, 3))
            return false;
    }
    if (vl == vr) // both invalid (isolated edge) or the same wing
        return false;

    // Merging two boundary vertices through an interior edge would pinch the
    // surface into a non-manifold vertex (or join two boundary loops).
    if (is_boundary(v0) && is_boundary(v1) && !is_boundary(h) && !is_boundary(o))
        return false;

    // Link condition: the only common neighbours of v0 and v1 are the wings.
    // v1's neighbours go into a small array first: comparing numbers beats
    // walking a neighbour's ring for each of v0's (the hot loop of replay).
    constexpr unsigned kSmall = 32;
    std::uint32_t around_v1[kSmall];
    unsigned n1 = 0;
    bool small = true;
    for_each_outgoing(v1, [&](Halfedge hv) {
        if (n1 < kSmall)
            around_v1[n1] = hto_[hv.idx];
        small = small && ++n1 <= kSmall;
    });
    bool ok = true;
    for_each_outgoing(v0, [&](Halfedge hv) {
        const Vertex w = to_vertex(hv);
        if (!ok || w == v1 || w == vl || w == vr)
            return;
        if (small)
            ok = std::find(around_v1, around_v1 + n1, w.idx) == around_v1 + n1;
        else
            ok = !find_halfedge(w, v1).is_valid();
    });
    return ok;
}

void SurfaceMesh::substitute_halfedge(Halfedge keep, Halfedge removed)
{
    const Halfedge ro = opposite(removed);
    const Halfedge rn = next(ro), rp = prev(ro);
    const Face rf = face(ro);
    set_next(rp, keep);
    set_next(keep, rn);
    hface_[keep.idx] = rf.idx;
    if (rf.is_valid() && halfedge(rf) == ro)
        fhe_[rf.idx] = keep.idx;
}

void SurfaceMesh::collapse(Halfedge h)
{
    const Halfedge o = opposite(h);
    const Vertex v0 = to_vertex(o);
    const Vertex v1 = to_vertex(h);
    const Face fh = face(h), fo = face(o);
    const Halfedge h1 = next(h), h2 = prev(h);
    const Halfedge o1 = next(o), o2 = prev(o);
    const Vertex vl = fh.is_valid() ? to_vertex(h1) : Vertex();
    const Vertex vr = fo.is_valid() ? to_vertex(o1) : Vertex();

    // Every halfedge that pointed at v0 now points at v1.
    for_each_outgoing(v0, [&](Halfedge hv) { hto_[opposite(hv).idx] = v1.idx; });

    if (fh.is_valid())
    {
        // Face (v0,v1,vl) degenerates: edge (vl,v0) disappears, (v1,vl) takes its place.
        substitute_halfedge(h1, h2);
        fdel_[fh.idx] = 1;
        ++deleted_faces_;
        delete_edge_(edge(h2));
    }
    else
    {
        set_next(prev(h), next(h)); // unlink h from its boundary loop
    }
    if (fo.is_valid())
    {
        // Face (v1,v0,vr) degenerates: edge (v0,vr) disappears, (vr,v1) stays.
        substitute_halfedge(o2, o1);
        fdel_[fo.idx] = 1;
        ++deleted_faces_;
        delete_edge_(edge(o1));
    }
    else
    {
        // Read next/prev now: the substitution above may have relinked them.
        set_next(prev(o), next(o));
    }
    delete_edge_(edge(h));
    vdel_[v0.idx] = 1;
    ++deleted_vertices_;
    vhe_[v0.idx] = Halfedge::invalid_index;

    // Repoint vertices whose outgoing halfedge was deleted, then prefer
    // boundary halfedges as the invariant demands.
    vhe_[v1.idx] = h1.idx; // h1 leaves v1 whether fh was a face or a hole
    adjust_outgoing_halfedge(v1);
    if (vl.is_valid())
    {
        if (is_deleted(edge(halfedge(vl))))
            vhe_[vl.idx] = opposite(h1).idx;
        adjust_outgoing_halfedge(vl);
    }
    if (vr.is_valid())
    {
        if (is_deleted(edge(halfedge(vr))))
            vhe_[vr.idx] = o2.idx;
        adjust_outgoing_halfedge(vr);
    }
}

Vertex SurfaceMesh::vertex_split(Vertex v1, Vertex vl, Vertex vr, const Eigen::Vector3f& p0, Vertex reuse)
{
    const Halfedge hl = vl.is_valid() ? find_halfedge(v1, vl) : Halfedge();
    const Halfedge hr = vr.is_valid() ? find_halfedge(v1, vr) : Halfedge();
    if ((vl.is_valid() && !hl.is_valid()) || (vr.is_valid() && !hr.is_valid()))
        throw InvalidArgument("vertex_split: a wing is not a neighbour of the kept vertex");
    return vertex_split(v1, hl, hr, p0, reuse);
}

Vertex SurfaceMesh::vertex_split(Vertex v1, Halfedge hl, Halfedge hr, const Eigen::Vector3f& p0, Vertex reuse)
{
    const Vertex vl = hl.is_valid() ? to_vertex(hl) : Vertex();
    const Vertex vr = hr.is_valid() ? to_vertex(hr) : Vertex();
    // The split keeps every hole, so only a wing on the boundary may need a
    // new outgoing boundary halfedge (walking an interior wing's ring for
    // one costs cache misses on large meshes).
    // A closed mesh has no boundary wing: no load of the wings' halfedges.
    const bool boundary_wing[2] = {has_boundary_ && vl.is_valid() && is_boundary(vl),
                                   has_boundary_ && vr.is_valid() && is_boundary(vr)};
    const Halfedge hb = halfedge(v1); // the boundary halfedge when a wing is missing
    // Only a boundary kept vertex passes a boundary gap to v0 or keeps one:
    // the split of an interior vertex leaves both interior, and skips the
    // two ring walks that look for a boundary halfedge.
    const bool kept_on_boundary = is_boundary(v1);
    // The halfedges that move to the new vertex: clockwise after hr (or from
    // the boundary gap) up to hl (or the boundary gap), exclusive.
    const Halfedge start = vr.is_valid() ? cw_rotated(hr) : hb;
    const Halfedge stop = vl.is_valid() ? hl : hb;
    if (!start.is_valid() || !stop.is_valid() || from_vertex(start) != v1 || from_vertex(stop) != v1)
        throw InvalidArgument("vertex_split: a wing is not a neighbour of the kept vertex");
    // Both leave v1, so the clockwise walk from start meets stop within v1's
    // valence. The walk re-points the halfedges it passes at v0 (whose
    // number is known before it exists): one loop, not a list and a second.
    const bool reusing = reuse.is_valid() && reuse.idx < vpos_.size() && vdel_[reuse.idx];
    const std::uint32_t v0_idx = reusing ? reuse.idx : std::uint32_t(vpos_.size());
    std::size_t moved = 0;
    for (Halfedge h = start; h != stop; h = cw_rotated(h))
    {
        hto_[opposite(h).idx] = v0_idx;
        if (++moved > halfedges_size()) // only a corrupt mesh gets here
            throw InvalidArgument("vertex_split: the wings do not bound a fan of the kept vertex");
    }

    Vertex v0;
    if (reusing)
    {
        v0 = reuse;
        vdel_[v0.idx] = 0;
        --deleted_vertices_;
        vpos_[v0.idx] = p0;
    }
    else
    {
        v0 = add_vertex(p0);
    }
    // Every next, prev and face of the new halfedges is set below.
    const Halfedge e0 = new_edge_unlinked(v0, v1); // v0->v1
    Halfedge a_left;

    if (vl.is_valid())
    {
        // Face of hl (x_k, v1, vl) becomes (x_k, v0, vl) through a new edge
        // v0->vl; hl joins the re-created face (v0, v1, vl).
        const Halfedge a = new_edge_unlinked(v0, vl);
        a_left = a;
        const Face fl = face(hl);
        set_next(prev(hl), a);
        set_next(a, next(hl));
        hface_[a.idx] = fl.idx;
        // fl is a hole when v1-vl is a boundary edge. Naming a, which is
        // in fl, is a store: testing whether fl named hl loaded a cache line
        // that large meshes miss.
        if (fl.is_valid())
            fhe_[fl.idx] = a.idx;
        const Face f = new_face();
        set_next(e0, hl);
        set_next(hl, opposite(a));
        set_next(opposite(a), e0);
        hface_[e0.idx] = hface_[hl.idx] = hface_[opposite(a).idx] = f.idx;
        fhe_[f.idx] = e0.idx;
    }
    else
    {
        // v0->v1 is a boundary halfedge, entered from the moved boundary edge.
        set_next(prev(hb), e0);
        set_next(e0, hb);
        hface_[e0.idx] = Face::invalid_index;
    }
    const Halfedge ohr = hr.is_valid() ? opposite(hr) : Halfedge();
    if (vr.is_valid())
    {
        // Face of vr->v1 (vr, v1, x_1) becomes (vr, v0, x_1) through a new
        // edge vr->v0; vr->v1 joins the re-created face (v1, v0, vr).
        const Halfedge b = new_edge_unlinked(vr, v0);
        const Face fr = face(ohr);
        set_next(prev(ohr), b);
        set_next(b, next(ohr));
        hface_[b.idx] = fr.idx;
        if (fr.is_valid())
            fhe_[fr.idx] = b.idx;
        const Face f = new_face();
        const Halfedge oe0 = opposite(e0);
        set_next(oe0, opposite(b));
        set_next(opposite(b), ohr);
        set_next(ohr, oe0);
        hface_[oe0.idx] = hface_[opposite(b).idx] = hface_[ohr.idx] = f.idx;
        fhe_[f.idx] = oe0.idx;
    }
    else
    {
        // v1->v0 is a boundary halfedge, followed by the boundary halfedge
        // that now leaves v0: the first moved one, or, when v0 was a corner
        // with no other neighbour, the new edge v0->vl.
        const Halfedge oe0 = opposite(e0);
        const Halfedge after = moved == 0 ? a_left : hb;
        set_next(prev(after), oe0);
        set_next(oe0, after);
        hface_[oe0.idx] = Face::invalid_index;
    }

    vhe_[v0.idx] = e0.idx;
    vhe_[v1.idx] = opposite(e0).idx;
    if (kept_on_boundary)
    {
        adjust_outgoing_halfedge(v0);
        adjust_outgoing_halfedge(v1);
    }
    if (boundary_wing[0])
        adjust_outgoing_halfedge(vl);
    if (boundary_wing[1])
        adjust_outgoing_halfedge(vr);
    return v0;
}

Halfedge SurfaceMesh::split(Edge e, const Eigen::Vector3f& p)
{
    // Before: h = a->b with face (a,b,c); o = b->a with face (b,a,d).
    const Halfedge h = halfedge(e, 0), o = halfedge(e, 1);
    const Vertex b = to_vertex(h);
    const Face fh = face(h), fo = face(o);
    const Halfedge h1 = next(h), h2 = prev(h);
    const Halfedge o1 = next(o), o2 = prev(o);
    const bool b_pointed_at_o = halfedge(b) == o;

    const Vertex m = add_vertex(p);
    const Halfedge t = new_edge(m, b); // t = m->b, t^1 = b->m
    const Halfedge tb = opposite(t);
    hto_[h.idx] = m.idx; // h becomes a->m, o becomes m->a

    if (fh.is_valid())
    {
        const Vertex c = to_vertex(h1);
        const Halfedge s = new_edge(m, c); // s = m->c
        const Halfedge sb = opposite(s);
        const Face g = new_face();
        // f: a->m, m->c, c->a
        set_next(h, s);
        set_next(s, h2);
        hface_[s.idx] = fh.idx;
        fhe_[fh.idx] = h.idx;
        // g: m->b, b->c, c->m
        set_next(t, h1);
        set_next(h1, sb);
        set_next(sb, t);
        hface_[t.idx] = hface_[h1.idx] = hface_[sb.idx] = g.idx;
        fhe_[g.idx] = t.idx;
    }
    else
    {
        // boundary: ... -> a->m (h) -> m->b (t) -> b->...
        set_next(t, h1);
        set_next(h, t);
    }

    if (fo.is_valid())
    {
        const Vertex d = to_vertex(o1);
        const Halfedge r = new_edge(d, m); // r = d->m
        const Halfedge rb = opposite(r);
        const Face g = new_face();
        // fo: m->a, a->d, d->m
        set_next(o, o1);
        set_next(o1, r);
        set_next(r, o);
        hface_[r.idx] = fo.idx;
        fhe_[fo.idx] = o.idx;
        // g: b->m, m->d, d->b
        set_next(tb, rb);
        set_next(rb, o2);
        set_next(o2, tb);
        hface_[tb.idx] = hface_[rb.idx] = g.idx;
        hface_[o2.idx] = g.idx;
        fhe_[g.idx] = tb.idx;
    }
    else
    {
        // boundary: ... -> b->m (tb) -> m->a (o) -> a->...
        set_next(o2, tb);
        set_next(tb, o);
    }

    vhe_[m.idx] = t.idx;
    adjust_outgoing_halfedge(m);
    if (b_pointed_at_o)
        vhe_[b.idx] = tb.idx; // o no longer leaves b
    return t;
}

bool SurfaceMesh::is_flip_ok(Edge e) const
{
    const Halfedge h = halfedge(e, 0), o = halfedge(e, 1);
    if (is_boundary(h) || is_boundary(o))
        return false;
    const Vertex a = from_vertex(h), b = to_vertex(h);
    const Vertex c = to_vertex(next(h)), d = to_vertex(next(o));
    if (c == d || find_halfedge(c, d).is_valid())
        return false;
    for (const Vertex v : {a, b})
        if (valence_at_most(v, is_boundary(v) ? 2u : 3u))
            return false;
    return true;
}

void SurfaceMesh::flip(Edge e)
{
    const Halfedge h = halfedge(e, 0), o = halfedge(e, 1);
    const Halfedge h1 = next(h), h2 = next(h1); // b->c, c->a
    const Halfedge o1 = next(o), o2 = next(o1); // a->d, d->b
    const Vertex a = from_vertex(h), b = to_vertex(h);
    const Vertex c = to_vertex(h1), d = to_vertex(o1);
    const Face fh = face(h), fo = face(o);

    hto_[h.idx] = c.idx; // h: d->c
    hto_[o.idx] = d.idx; // o: c->d
    // fh = (a, d, c): a->d, d->c, c->a
    set_next(o1, h);
    set_next(h, h2);
    set_next(h2, o1);
    hface_[o1.idx] = fh.idx;
    fhe_[fh.idx] = h.idx;
    // fo = (d, b, c): d->b, b->c, c->d
    set_next(o2, h1);
    set_next(h1, o);
    set_next(o, o2);
    hface_[h1.idx] = fo.idx;
    fhe_[fo.idx] = o.idx;

    if (halfedge(a) == h)
        vhe_[a.idx] = o1.idx;
    if (halfedge(b) == o)
        vhe_[b.idx] = h1.idx;
}

IndexedMesh SurfaceMesh::to_indexed() const
{
    IndexedMesh out;
    std::vector<std::uint32_t> remap(vpos_.size(), Vertex::invalid_index);
    out.positions.reserve(n_vertices());
    for (std::uint32_t i = 0; i < vpos_.size(); ++i)
    {
        if (vdel_[i] || vhe_[i] == Halfedge::invalid_index)
            continue;
        remap[i] = static_cast<std::uint32_t>(out.positions.size());
        out.positions.push_back(vpos_[i]);
    }
    out.triangles.reserve(n_faces());
    for (std::uint32_t f = 0; f < n_faces_; ++f)
    {
        if (fdel_[f])
            continue;
        Vertex v[3];
        face_vertices(Face(f), v);
        out.triangles.push_back({remap[v[0].idx], remap[v[1].idx], remap[v[2].idx]});
    }
    return out;
}

bool SurfaceMesh::is_valid(std::string* why) const
{
    auto fail = [&](const std::string& s) {
        if (why)
            *why = s;
        return false;
    };
    for (std::uint32_t hi = 0; hi < n_halfedges_; ++hi)
    {
        if (edel_[hi >> 1])
            continue;
        const Halfedge h(hi);
        const Halfedge n = next(h);
        if (!n.is_valid() || n.idx >= n_halfedges_ || edel_[n.idx >> 1])
            return fail("halfedge " + std::to_string(hi) + " has a bad next");
        if (prev(n) != h)
            return fail("halfedge " + std::to_string(hi) + ": prev(next) mismatch");
        if (from_vertex(n) != to_vertex(h))
            return fail("halfedge " + std::to_string(hi) + ": next does not start at to_vertex");
        if (is_deleted(to_vertex(h)))
            return fail("halfedge " + std::to_string(hi) + " points at a deleted vertex");
        if (face(h) != face(n))
            return fail("halfedge " + std::to_string(hi) + ": face differs from next's");
        if (face(h).is_valid())
        {
            if (is_deleted(face(h)))
                return fail("halfedge " + std::to_string(hi) + " in a deleted face");
            if (next(next(next(h))) != h)
                return fail("face of halfedge " + std::to_string(hi) + " is not a triangle");
        }
        if (to_vertex(h) == from_vertex(h))
            return fail("halfedge " + std::to_string(hi) + " is a loop");
    }
    std::vector<unsigned> out_degree(vpos_.size(), 0);
    for (std::uint32_t hi = 0; hi < n_halfedges_; ++hi)
        if (!edel_[hi >> 1])
            ++out_degree[hto_[hi ^ 1u]];
    for (std::uint32_t vi = 0; vi < vpos_.size(); ++vi)
    {
        const Vertex v(vi);
        if (vdel_[vi] || is_isolated(v))
            continue;
        const Halfedge h = halfedge(v);
        if (edel_[h.idx >> 1] || from_vertex(h) != v)
            return fail("vertex " + std::to_string(vi) + " has a bad outgoing halfedge");
        unsigned around = 0, boundary = 0;
        std::string dup;
        for_each_outgoing(v, [&](Halfedge hv) {
            ++around;
            boundary += is_boundary(hv) ? 1 : 0;
        });
        if (around != out_degree[vi])
            return fail("vertex " + std::to_string(vi) + " is non-manifold (several fans)");
        if (boundary > 1)
            return fail("vertex " + std::to_string(vi) + " has several boundary gaps");
        if (boundary == 1 && !is_boundary(h))
            return fail("boundary vertex " + std::to_string(vi) + " does not store its boundary halfedge");
        std::vector<std::uint32_t> nbrs;
        for_each_outgoing(v, [&](Halfedge hv) { nbrs.push_back(to_vertex(hv).idx); });
        std::sort(nbrs.begin(), nbrs.end());
        if (std::adjacent_find(nbrs.begin(), nbrs.end()) != nbrs.end())
            return fail("vertex " + std::to_string(vi) + " has a duplicate edge");
    }
    for (std::uint32_t fi = 0; fi < n_faces_; ++fi)
    {
        if (fdel_[fi])
            continue;
        const Halfedge h = halfedge(Face(fi));
        if (edel_[h.idx >> 1] || face(h) != Face(fi))
            return fail("face " + std::to_string(fi) + " has a bad halfedge");
    }
    return true;
}

} // namespace meshres
