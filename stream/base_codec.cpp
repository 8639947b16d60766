// Copyright meshres developers. MIT licence.
// Base mesh coding: a breadth-first traversal of the faces that the decoder
// repeats from the gate bits alone, so the writer's order is the reader's.

#include "stream/base_codec.h"

#include "core/error.h"
#include "core/surface_mesh.h"
#include "stream/bits.h"

#include <array>

namespace meshres::stream::detail {

namespace {

VertexPos midpoint(const Quantization& q, const VertexPos& a, const VertexPos& b)
{
    VertexPos r;
    if (q.enabled())
    {
        for (int k = 0; k < 3; ++k)
            r.q[k] = (a.q[k] + b.q[k]) >> 1;
        r.p = q.to_position(r.q);
    }
    else
        r.p = (0.5 * (a.p.cast<double>() + b.p.cast<double>())).cast<float>();
    return r;
}

// The fourth corner of the parallelogram on edge (a, b) opposite to o.
VertexPos parallelogram(const Quantization& q, const VertexPos& a, const VertexPos& b, const VertexPos& o)
{
    VertexPos r;
    if (q.enabled())
    {
        r.q = a.q + b.q - o.q;
        r.p = q.to_position(r.q);
    }
    else
        r.p = (a.p.cast<double>() + b.p.cast<double>() - o.p.cast<double>()).cast<float>();
    return r;
}

// A face in traversal order: corners from its entry edge (0 -> 1), which is
// shared with the face that discovered it; a root face has no entry edge.
struct QueuedFace
{
    std::array<std::uint32_t, 3> v;
    bool root;
};

} // namespace

std::vector<std::string> encode_base(const IndexedMesh& base, const Quantization& q, BaseMesh& out,
                                     std::vector<std::uint32_t>& id)
{
    const SurfaceMesh sm = build_surface_mesh(base);
    id.assign(sm.vertices_size(), Vertex::invalid_index);
    std::vector<std::uint8_t> done(sm.faces_size(), 0);
    std::vector<VertexPos> pos;
    BitWriter gates, raw;
    std::string refs, residuals;
    out = {};

    auto code_vertex = [&](Vertex v, const VertexPos& predicted) -> std::uint32_t {
        if (id[v.idx] != Vertex::invalid_index)
        {
            put_varint(refs, pos.size() - id[v.idx]);
            return id[v.idx];
        }
        put_varint(refs, 0);
        id[v.idx] = std::uint32_t(pos.size());
        const VertexPos a = storable_position(q, sm.position(v));
        std::uint64_t r[3];
        position_residuals(q, a, predicted, r);
        for (const std::uint64_t x : r)
            put_bucket(residuals, raw, x);
        pos.push_back(a);
        return id[v.idx];
    };

    std::vector<std::pair<Halfedge, bool>> queue; // entry halfedge, root
    for (std::uint32_t f0 = 0; f0 < sm.faces_size(); ++f0)
    {
        if (done[f0])
            continue;
        done[f0] = 1;
        const Halfedge h = sm.halfedge(Face(f0));
        const VertexPos start = pos.empty() ? storable_position(q, Eigen::Vector3f::Zero()) : pos.back();
        const std::uint32_t i0 = code_vertex(sm.from_vertex(h), start);
        const std::uint32_t i1 = code_vertex(sm.to_vertex(h), pos[i0]);
        const std::uint32_t i2 = code_vertex(sm.to_vertex(sm.next(h)), midpoint(q, pos[i0], pos[i1]));
        out.mesh.triangles.push_back({i0, i1, i2});
        queue.assign(1, {h, true});
        for (std::size_t head = 0; head < queue.size(); ++head)
        {
            const auto [entry, root] = queue[head];
            Halfedge g = root ? entry : sm.next(entry);
            for (int k = root ? 0 : 1; k < 3; ++k, g = sm.next(g))
            {
                const Face nf = sm.face(SurfaceMesh::opposite(g));
                const bool gate = nf.is_valid() && !done[nf.idx];
                gates.put(gate ? 1 : 0, 1);
                if (!gate)
                    continue;
                done[nf.idx] = 1;
                const std::uint32_t x = id[sm.from_vertex(g).idx], y = id[sm.to_vertex(g).idx];
                const std::uint32_t z = id[sm.to_vertex(sm.next(g)).idx];
                const Vertex c = sm.to_vertex(sm.next(SurfaceMesh::opposite(g)));
                const std::uint32_t ic = code_vertex(c, parallelogram(q, pos[x], pos[y], pos[z]));
                out.mesh.triangles.push_back({y, x, ic});
                queue.push_back({SurfaceMesh::opposite(g), false});
            }
        }
    }
    if (out.mesh.triangles.size() != base.n_faces() || pos.size() != base.n_vertices())
        throw InvalidArgument("stream: the base mesh has unreferenced vertices");
    for (const VertexPos& p : pos)
    {
        out.mesh.positions.push_back(p.p);
        out.grid.push_back(p.q);
    }
    std::vector<std::string> s(kBaseSections);
    s[kSecGates] = gates.take();
    s[kSecRefs] = std::move(refs);
    s[kSecBasePos] = std::move(residuals);
    s[kSecBaseRaw] = raw.take();
    return s;
}

bool decode_base(const std::vector<std::string>& s, std::uint32_t vertices, std::uint32_t faces,
                 const Quantization& q, BaseMesh& out, std::string& why)
{
    if (s.size() != kBaseSections)
        return why = "unexpected base section count", false;
    // Every face past a root costs a gate bit, a root three references and
    // every vertex a reference: refuse counts the sections cannot hold.
    const std::uint64_t gate_bits = 8ull * s[kSecGates].size(), ref_bytes = s[kSecRefs].size();
    if (faces == 0 || faces > gate_bits + ref_bytes || vertices > ref_bytes || vertices > 3ull * faces)
        return why = "base counts do not match its size", false;
    auto cursor = [&](unsigned i) {
        const auto* p = reinterpret_cast<const std::uint8_t*>(s[i].data());
        return ByteCursor{p, p + s[i].size(), true};
    };
    ByteCursor refs = cursor(kSecRefs), residuals = cursor(kSecBasePos);
    BitReader gates(reinterpret_cast<const std::uint8_t*>(s[kSecGates].data()), s[kSecGates].size());
    BitReader raw(reinterpret_cast<const std::uint8_t*>(s[kSecBaseRaw].data()), s[kSecBaseRaw].size());
    const unsigned max_bucket = residual_max_bucket(q);
    std::vector<VertexPos> pos;
    pos.reserve(vertices);
    out = {};
    out.mesh.triangles.reserve(faces);

    bool ok = true;
    auto vertex = [&](const VertexPos& predicted) -> std::uint32_t {
        const std::uint64_t k = refs.varint();
        if (!refs.ok || k > pos.size() || (k == 0 && pos.size() == vertices))
            return ok = false, 0;
        if (k > 0)
            return std::uint32_t(pos.size() - k);
        std::uint64_t r[3];
        for (auto& x : r)
            x = get_bucket(residuals, raw, max_bucket);
        VertexPos p;
        if (!residuals.ok || !raw.ok || !position_from_residuals(q, predicted, r, p))
            return ok = false, 0;
        pos.push_back(p);
        return std::uint32_t(pos.size() - 1);
    };
    auto add_face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if (a == b || b == c || a == c)
            ok = false;
        out.mesh.triangles.push_back({a, b, c});
    };

    std::vector<QueuedFace> queue;
    std::size_t head = 0;
    while (ok && (out.mesh.triangles.size() < faces || head < queue.size()))
    {
        if (head == queue.size())
        {
            queue.clear();
            head = 0;
            const VertexPos start = pos.empty() ? storable_position(q, Eigen::Vector3f::Zero()) : pos.back();
            const std::uint32_t i0 = vertex(start);
            const std::uint32_t i1 = ok ? vertex(pos[i0]) : 0;
            const std::uint32_t i2 = ok ? vertex(midpoint(q, pos[i0], pos[i1])) : 0;
            if (!ok)
                break;
            add_face(i0, i1, i2);
            queue.push_back({{i0, i1, i2}, true});
            continue;
        }
        const QueuedFace f = queue[head++];
        for (int k = f.root ? 0 : 1; k < 3 && ok; ++k)
        {
            const std::uint64_t gate = gates.get(1);
            if (!gates.ok)
                return why = "truncated base gates", false;
            if (!gate)
                continue;
            if (out.mesh.triangles.size() == faces)
                return why = "the base has more faces than it declares", false;
            const std::uint32_t x = f.v[k], y = f.v[(k + 1) % 3], z = f.v[(k + 2) % 3];
            const std::uint32_t c = vertex(parallelogram(q, pos[x], pos[y], pos[z]));
            if (!ok)
                break;
            add_face(y, x, c);
            queue.push_back({{y, x, c}, false});
        }
    }
    if (!ok || pos.size() != vertices || !refs.at_end() || !residuals.at_end())
        return why = "corrupt base mesh", false;
    for (const VertexPos& p : pos)
    {
        out.mesh.positions.push_back(p.p);
        out.grid.push_back(p.q);
    }
    return true;
}

} // namespace meshres::stream::detail
