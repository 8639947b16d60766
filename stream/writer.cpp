// Copyright meshres developers. MIT licence.
// Stream writer: turns the hierarchy's op log, read backwards, into
// refinement records in the reader's vertex numbering, checking each by
// applying it to a simulated reader mesh.

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/metrics/edge_stats.h"
#include "stream/format.h"
#include "stream/stream.h"

#include <xxhash.h>
#include <zstd.h>

#include <cstring>

namespace meshres::stream {

namespace {

void put_u8(std::string& s, std::uint8_t v) { s.push_back(char(v)); }
void put_u16(std::string& s, std::uint16_t v) { s.append(reinterpret_cast<const char*>(&v), 2); }
void put_u32(std::string& s, std::uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_u64(std::string& s, std::uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }
void put_f32(std::string& s, float v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_varint(std::string& s, std::uint64_t v)
{
    while (v >= 0x80)
    {
        s.push_back(char(0x80 | (v & 0x7f)));
        v >>= 7;
    }
    s.push_back(char(v));
}
void put_pos(std::string& s, const Eigen::Vector3f& p)
{
    for (int i = 0; i < 3; ++i)
        put_f32(s, p[i]);
}
// A position as its bits XOR those of a nearby position: the sign, exponent
// and high mantissa bits mostly cancel, which zstd then squeezes. Lossless.
void put_pos_xor(std::string& s, const Eigen::Vector3f& p, const Eigen::Vector3f& predictor)
{
    for (int i = 0; i < 3; ++i)
    {
        std::uint32_t a, b;
        std::memcpy(&a, &p[i], 4);
        std::memcpy(&b, &predictor[i], 4);
        put_u32(s, a ^ b);
    }
}

struct BlockState
{
    std::uint32_t vertices, faces;
    float resolution, error;
};

void append_block(std::string& out, BlockKind kind, bool ends_level, std::uint16_t level, const std::string& raw,
                  std::uint32_t items, std::uint32_t items2, const BlockState& after, int zstd_level)
{
    if (raw.size() > kMaxBlockBytes)
        throw InvalidArgument("stream block larger than the format allows");
    std::string packed(ZSTD_compressBound(raw.size()), '\0');
    const std::size_t n = ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), zstd_level);
    if (ZSTD_isError(n))
        throw InvalidArgument(std::string("zstd: ") + ZSTD_getErrorName(n));
    packed.resize(n);
    std::string h;
    h.append(kBlockMagic, 4);
    put_u8(h, std::uint8_t(kind));
    put_u8(h, ends_level ? kBlockEndsLevel : 0);
    put_u16(h, level);
    put_u32(h, std::uint32_t(packed.size()));
    put_u32(h, std::uint32_t(raw.size()));
    put_u32(h, items);
    put_u32(h, items2);
    put_u32(h, after.vertices);
    put_u32(h, after.faces);
    put_f32(h, after.resolution);
    put_f32(h, after.error);
    XXH64_state_t* st = XXH64_createState();
    XXH64_reset(st, 0);
    XXH64_update(st, h.data(), h.size());
    XXH64_update(st, packed.data(), packed.size());
    put_u64(h, XXH64_digest(st));
    XXH64_freeState(st);
    out += h;
    out += packed;
}

// The state after an intermediate block. The resolution is the median of
// a deterministic sample of at most 8192 live edges (evenly strided), so
// that a block costs O(sample) rather than a pass over the whole mesh;
// level checkpoints carry the exact figures from the hierarchy.
BlockState state_of(const SurfaceMesh& m, float error)
{
    std::vector<double> lengths;
    const std::size_t stride = std::max<std::size_t>(1, m.edges_size() / 8192);
    for (std::size_t e = 0; e < m.edges_size(); e += stride)
        if (!m.is_deleted(Edge(std::uint32_t(e))))
            lengths.push_back(m.edge_length(Edge(std::uint32_t(e))));
    const float median = lengths.empty() ? 0.0f : float(edge_length_stats(lengths).median);
    std::uint32_t vertices = 0;
    for (std::uint32_t v = 0; v < m.vertices_size(); ++v)
        vertices += !m.is_deleted(Vertex(v)) && !m.is_isolated(Vertex(v));
    return {vertices, std::uint32_t(m.n_faces()), median, error};
}

BlockState exact_state(const SurfaceMesh& m)
{
    const IndexedMesh x = m.to_indexed();
    return {std::uint32_t(x.n_vertices()), std::uint32_t(x.n_faces()), float(edge_length_stats(x).median), 0.0f};
}

} // namespace

std::string encode(const Hierarchy& h, const WriteOptions& opt)
{
    if (h.levels.empty())
        throw InvalidArgument("stream: the hierarchy has no level");
    const OpLog& log = h.log;
    const auto& recs = log.records();
    const std::size_t coarsest = h.levels.size() - 1;

    // The coarsest level, in run handles, and its compact numbering.
    SurfaceMesh run = build_surface_mesh(h.input);
    log.apply(run, 0, h.levels[coarsest].op_end);
    const IndexedMesh base = run.to_indexed();
    std::vector<std::uint32_t> to_reader(run.vertices_size(), Vertex::invalid_index);
    for (std::uint32_t v = 0, next = 0; v < run.vertices_size(); ++v)
        if (!run.is_deleted(Vertex(v)) && !run.is_isolated(Vertex(v)))
            to_reader[v] = next++;
    SurfaceMesh reader = build_surface_mesh(base);

    std::string out;
    std::uint32_t blocks = 1;

    // Base block.
    {
        std::string raw;
        raw.reserve(base.n_vertices() * 12 + base.n_faces() * 12);
        for (const auto& p : base.positions)
            put_pos(raw, p);
        for (const auto& t : base.triangles)
            for (int k = 0; k < 3; ++k)
                put_u32(raw, t[k]);
        const HierarchyLevel& l = h.levels[coarsest];
        append_block(out, BlockKind::base, true, std::uint16_t(coarsest), raw, std::uint32_t(base.n_vertices()),
                     std::uint32_t(base.n_faces()), {std::uint32_t(l.vertices), std::uint32_t(l.faces),
                                                     float(l.edges.median), float(l.bound)},
                     opt.zstd_level);
    }

    auto rid = [&](Vertex v) -> std::uint32_t {
        if (!v.is_valid())
            return Vertex::invalid_index;
        if (v.idx >= to_reader.size() || to_reader[v.idx] == Vertex::invalid_index)
            throw InvalidArgument("stream: the op log refers to a vertex the reader does not have");
        return to_reader[v.idx];
    };

    // Refinement: the log backwards, level by level, then down to the input.
    std::uint64_t total_records = 0;
    float error = float(h.levels[coarsest].bound);
    const std::size_t last_target = opt.down_to_input ? h.levels.size() : h.levels.size() - 1;
    for (std::size_t t = 1; t <= last_target; ++t)
    {
        // Target state: level (coarsest - t), or the input when t == levels.
        const bool to_input = t == h.levels.size();
        const std::size_t stop = to_input ? 0 : h.levels[coarsest - t].op_end;
        const std::size_t from = h.levels[coarsest - t + 1].op_end;
        std::string raw;
        std::uint32_t count = 0;
        auto flush = [&](bool ends_level) {
            const BlockState after =
                ends_level ? (to_input ? exact_state(reader)
                                       : BlockState{std::uint32_t(h.levels[coarsest - t].vertices),
                                                    std::uint32_t(h.levels[coarsest - t].faces),
                                                    float(h.levels[coarsest - t].edges.median),
                                                    float(h.levels[coarsest - t].bound)})
                           : state_of(reader, error);
            append_block(out, BlockKind::refinement, ends_level,
                         to_input ? kInputLevel : std::uint16_t(coarsest - t), raw, count, 0, after, opt.zstd_level);
            ++blocks;
            total_records += count;
            raw.clear();
            count = 0;
        };
        for (std::size_t i = from; i-- > stop;)
        {
            const OpRecord& r = recs[i];
            switch (r.kind)
            {
            case OpKind::collapse:
            {
                const std::uint32_t kept = rid(r.a), wl = rid(r.c), wr = rid(r.d);
                put_u8(raw, std::uint8_t(RecordType::vertex_split));
                put_varint(raw, kept);
                put_varint(raw, r.c.is_valid() ? std::uint64_t(wl) + 1 : 0);
                put_varint(raw, r.d.is_valid() ? std::uint64_t(wr) + 1 : 0);
                const Eigen::Vector3f predictor = reader.position(Vertex(kept));
                put_pos_xor(raw, r.p[0], predictor);
                put_pos_xor(raw, r.p[1], predictor);
                const Vertex nv = reader.vertex_split(Vertex(kept), r.c.is_valid() ? Vertex(wl) : Vertex(),
                                                      r.d.is_valid() ? Vertex(wr) : Vertex(), r.p[0]);
                reader.set_position(Vertex(kept), r.p[1]);
                if (r.v.idx >= to_reader.size())
                    to_reader.resize(r.v.idx + 1, Vertex::invalid_index);
                to_reader[r.v.idx] = nv.idx;
                break;
            }
            case OpKind::split:
            {
                const std::uint32_t removed = rid(r.v), into = rid(r.b);
                put_u8(raw, std::uint8_t(RecordType::edge_collapse));
                put_varint(raw, removed);
                put_varint(raw, into);
                const Halfedge he = reader.find_halfedge(Vertex(removed), Vertex(into));
                if (!he.is_valid() || !reader.is_collapse_ok(he))
                    throw InvalidArgument("stream: cannot undo a split");
                reader.collapse(he);
                to_reader[r.v.idx] = Vertex::invalid_index;
                break;
            }
            case OpKind::flip:
            {
                const std::uint32_t c = rid(r.c), d = rid(r.d);
                put_u8(raw, std::uint8_t(RecordType::flip));
                put_varint(raw, c);
                put_varint(raw, d);
                const Halfedge he = reader.find_halfedge(Vertex(c), Vertex(d));
                if (!he.is_valid() || !reader.is_flip_ok(SurfaceMesh::edge(he)))
                    throw InvalidArgument("stream: cannot undo a flip");
                reader.flip(SurfaceMesh::edge(he));
                break;
            }
            case OpKind::move:
            {
                const std::uint32_t v = rid(r.v);
                put_u8(raw, std::uint8_t(RecordType::move));
                put_varint(raw, v);
                put_pos_xor(raw, r.p[0], reader.position(Vertex(v)));
                reader.set_position(Vertex(v), r.p[0]);
                break;
            }
            }
            ++count;
            if (count == opt.records_per_block && i > stop)
                flush(false);
        }
        flush(true);
        if (!to_input)
            error = float(h.levels[coarsest - t].bound);
    }

    // File header, prepended.
    std::string head;
    head.append(kFileMagic, 4);
    put_u16(head, kVersion);
    put_u16(head, 0);
    put_u32(head, std::uint32_t(h.levels.size()));
    put_u32(head, blocks);
    put_u64(head, total_records);
    Eigen::Vector3f lo = h.input.positions.front(), hi = lo;
    for (const auto& p : h.input.positions)
    {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    put_pos(head, lo);
    put_pos(head, hi);
    put_u64(head, XXH64(head.data(), head.size(), 0));
    return head + out;
}

void write(const std::filesystem::path& path, const Hierarchy& hierarchy, const WriteOptions& options)
{
    const std::string bytes = encode(hierarchy, options);
    write_file_atomically(path, bytes);
}

} // namespace meshres::stream
