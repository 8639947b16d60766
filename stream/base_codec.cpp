// Copyright meshres developers. MIT licence.
// Base mesh coding: a breadth-first traversal of the faces that the decoder
// repeats from the gate bits alone, so the writer's order is the reader's.
// Gates the decoded faces imply are not stored, and a face's third corner is
// named among the vertices it can close against (stream/FORMAT.md).

#include "stream/base_codec.h"

#include "core/error.h"
#include "core/surface_mesh.h"
#include "stream/bits.h"

#include <algorithm>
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

// The decoded faces' directed edges (version 9): a gate whose face across is
// already decoded is implied, and a face's third corner is named among the
// few vertices it can close against before a back-reference is needed.
class BaseFront
{
public:
    static constexpr unsigned kKept = 8; ///< boundary neighbours kept per vertex and side

    // Memory grows with what is decoded, never with a declared count.
    BaseFront() : keys_(64, 0) {}
    /// Vertices 0..n−1 may be named.
    void vertices(std::size_t n)
    {
        if (into_.size() < n)
        {
            into_.resize(n);
            from_.resize(n);
            out_.resize(n);
        }
    }
    /// Whether directed edge a -> b is in a face. \pre a was named.
    bool used(std::uint32_t a, std::uint32_t b) const
    {
        const Out& o = out_[a];
        const unsigned inline_n = std::min(o.n, kOutInline);
        for (unsigned i = 0; i < inline_n; ++i)
            if (o.to[i] == b)
                return true;
        return o.n > kOutInline && keys_[find(key(a, b))] != 0;
    }
    /// Adds face (a, b, c) of vertices already named; false when one of its
    /// directed edges is in a face already (not an oriented manifold).
    bool add_face(std::uint32_t a, std::uint32_t b, std::uint32_t c)
    {
        const std::uint32_t v[3] = {a, b, c};
        for (int k = 0; k < 3; ++k)
            if (v[k] >= into_.size() || used(v[k], v[(k + 1) % 3]))
                return false;
        for (int k = 0; k < 3; ++k)
        {
            const std::uint32_t p = v[k], q = v[(k + 1) % 3];
            insert(p, q);
            if (used(q, p)) // the edge is interior now
            {
                drop(into_[p], q);
                drop(from_[q], p);
            }
            else
            {
                keep(into_[q], p);
                keep(from_[p], q);
            }
        }
        return true;
    }
    /// The vertices a new face (y, x, c) across the decoded edge x -> y can
    /// close against: first those with both c -> x and y -> c in faces, then
    /// those with c -> x only, then y -> c only, each in list order.
    void candidates(std::uint32_t x, std::uint32_t y, std::vector<std::uint32_t>& out) const
    {
        out.clear();
        const Kept& a = into_[x];
        const Kept& b = from_[y];
        auto in = [](const Kept& s, std::uint32_t u) {
            for (unsigned i = 0; i < s.n; ++i)
                if (s.v[i] == u)
                    return true;
            return false;
        };
        for (unsigned i = 0; i < a.n; ++i)
            if (in(b, a.v[i]))
                out.push_back(a.v[i]);
        for (unsigned i = 0; i < a.n; ++i)
            if (!in(b, a.v[i]))
                out.push_back(a.v[i]);
        for (unsigned i = 0; i < b.n; ++i)
            if (!in(a, b.v[i]))
                out.push_back(b.v[i]);
    }

private:
    struct Kept
    {
        std::uint32_t v[kKept];
        unsigned n = 0;
    };
    // A vertex's outgoing directed edges: the first kOutInline in place (a
    // scan of one cache line, where a hash lookup per edge was a third of
    // opening a small stream), the rest in the hash set.
    static constexpr unsigned kOutInline = 7;
    struct Out
    {
        std::uint32_t to[kOutInline];
        unsigned n = 0; ///< all of them, inline or not
    };
    void insert(std::uint32_t a, std::uint32_t b)
    {
        Out& o = out_[a];
        if (o.n < kOutInline)
            o.to[o.n] = b;
        else
        {
            if (2 * (edges_ + 1) > keys_.size())
                grow();
            keys_[find(key(a, b))] = key(a, b);
            ++edges_;
        }
        ++o.n;
    }
    static std::uint64_t key(std::uint32_t a, std::uint32_t b) { return ((std::uint64_t(a) << 32) | b) + 1; }
    std::size_t find(std::uint64_t k) const
    {
        // splitmix64's finalizer: vertex numbers are the stream's to choose,
        // so the slot must not follow them.
        std::uint64_t h = k;
        h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
        h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
        h ^= h >> 31;
        const std::size_t mask = keys_.size() - 1;
        for (std::size_t i = std::size_t(h) & mask;; i = (i + 1) & mask)
            if (keys_[i] == k || keys_[i] == 0)
                return i;
    }
    void grow()
    {
        std::vector<std::uint64_t> old(2 * keys_.size(), 0);
        old.swap(keys_);
        for (const std::uint64_t k : old)
            if (k)
                keys_[find(k)] = k;
    }
    static void keep(Kept& s, std::uint32_t u)
    {
        if (s.n < kKept)
            s.v[s.n++] = u;
    }
    static void drop(Kept& s, std::uint32_t u)
    {
        for (unsigned i = 0; i < s.n; ++i)
            if (s.v[i] == u)
            {
                for (unsigned j = i + 1; j < s.n; ++j)
                    s.v[j - 1] = s.v[j];
                --s.n;
                return;
            }
    }
    std::vector<std::uint64_t> keys_; // edges past a vertex's kOutInline: open addressing, 0 = empty, at most half full
    std::size_t edges_ = 0;           // in keys_
    std::vector<Kept> into_, from_; // per vertex: u with u -> v (into) or v -> u (from) on the front
    std::vector<Out> out_;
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

    BaseFront front;
    std::vector<std::uint32_t> closes; // BaseFront::candidates of the face being coded
    // A reference: 0 a new vertex, 1..n the n candidates, n + d the vertex d
    // numbers back.
    auto code_vertex = [&](Vertex v, const VertexPos& predicted) -> std::uint32_t {
        if (id[v.idx] != Vertex::invalid_index)
        {
            const auto at = std::find(closes.begin(), closes.end(), id[v.idx]);
            put_varint(refs, at != closes.end() ? 1 + std::uint64_t(at - closes.begin())
                                                : closes.size() + (pos.size() - id[v.idx]));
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
        front.vertices(pos.size());
        return id[v.idx];
    };
    auto add_face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        if (!front.add_face(a, b, c))
            throw InvalidArgument("stream: the base mesh is not an oriented manifold");
        out.mesh.triangles.push_back({a, b, c});
    };

    std::vector<std::pair<Halfedge, bool>> queue; // entry halfedge, root
    for (std::uint32_t f0 = 0; f0 < sm.faces_size(); ++f0)
    {
        if (done[f0])
            continue;
        done[f0] = 1;
        const Halfedge h = sm.halfedge(Face(f0));
        const VertexPos start = pos.empty() ? storable_position(q, Eigen::Vector3f::Zero()) : pos.back();
        closes.clear();
        const std::uint32_t i0 = code_vertex(sm.from_vertex(h), start);
        const std::uint32_t i1 = code_vertex(sm.to_vertex(h), pos[i0]);
        const std::uint32_t i2 = code_vertex(sm.to_vertex(sm.next(h)), midpoint(q, pos[i0], pos[i1]));
        add_face(i0, i1, i2);
        queue.assign(1, {h, true});
        for (std::size_t head = 0; head < queue.size(); ++head)
        {
            const auto [entry, root] = queue[head];
            Halfedge g = root ? entry : sm.next(entry);
            for (int k = root ? 0 : 1; k < 3; ++k, g = sm.next(g))
            {
                const std::uint32_t x = id[sm.from_vertex(g).idx], y = id[sm.to_vertex(g).idx];
                if (front.used(y, x))
                    continue; // the face across is decoded: the reader knows there is no gate
                // Otherwise it is not: its edge y -> x would be in the front.
                const Face nf = sm.face(SurfaceMesh::opposite(g));
                const bool gate = nf.is_valid();
                gates.put(gate ? 1 : 0, 1);
                if (!gate)
                    continue;
                done[nf.idx] = 1;
                const std::uint32_t z = id[sm.to_vertex(sm.next(g)).idx];
                const Vertex c = sm.to_vertex(sm.next(SurfaceMesh::opposite(g)));
                front.candidates(x, y, closes);
                const std::uint32_t ic = code_vertex(c, parallelogram(q, pos[x], pos[y], pos[z]));
                add_face(y, x, ic);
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
    BaseFront front;
    std::vector<std::uint32_t> closes;
    auto vertex = [&](const VertexPos& predicted) -> std::uint32_t {
        const std::uint64_t k = refs.varint();
        if (!refs.ok || (k == 0 && pos.size() == vertices))
            return ok = false, 0;
        if (k > 0)
        {
            if (k <= closes.size())
                return closes[k - 1];
            const std::uint64_t back = k - closes.size();
            if (back > pos.size())
                return ok = false, 0;
            return std::uint32_t(pos.size() - back);
        }
        std::uint64_t r[3];
        for (auto& x : r)
            x = get_bucket(residuals, raw, max_bucket);
        VertexPos p;
        if (!residuals.ok || !raw.ok || !position_from_residuals(q, predicted, r, p))
            return ok = false, 0;
        pos.push_back(p);
        front.vertices(pos.size());
        return std::uint32_t(pos.size() - 1);
    };
    auto add_face = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        // A repeated vertex or directed edge: not an oriented manifold.
        if (a == b || b == c || a == c || !front.add_face(a, b, c))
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
            closes.clear();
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
            const std::uint32_t x = f.v[k], y = f.v[(k + 1) % 3], z = f.v[(k + 2) % 3];
            if (front.used(y, x))
                continue; // the face across is decoded already: no gate bit
            const std::uint64_t gate = gates.get(1);
            if (!gates.ok)
                return why = "truncated base gates", false;
            if (!gate)
                continue;
            if (out.mesh.triangles.size() == faces)
                return why = "the base has more faces than it declares", false;
            front.candidates(x, y, closes);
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
