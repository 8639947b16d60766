// Copyright meshres developers. MIT licence.
// Stream writer: the coarsest level as the base, then each level span of
// the op log, read backwards and scheduled (stream/schedule.h), as records
// in the reader's vertex numbering. Each record is coded against, and
// applied to, a ReplayMesh that is exactly what a reader will hold.

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/metrics/edge_stats.h"
#include "stream/base_codec.h"
#include "stream/block_decode.h"
#include "stream/container.h"
#include "stream/records.h"
#include "stream/schedule.h"
#include "stream/stream.h"

#include <algorithm>
#include <tuple>
#include <string>
#include <stdexcept>
#include <cstring>
#include <cmath>

namespace meshres::stream {

namespace {

using detail::BlockHeader;
using detail::ReplayMesh;

struct BlockState
{
    std::uint32_t vertices, faces;
    float resolution, error;
};

// The state after an intermediate block. The resolution is the median of
// a deterministic sample of at most 8192 live edges (evenly strided), so
// that a block costs O(sample) rather than a pass over the whole mesh.
BlockState sampled_state(const SurfaceMesh& m, float error)
{
    std::vector<double> lengths;
    const std::size_t stride = std::max<std::size_t>(1, m.edges_size() / 8192);
    for (std::size_t e = 0; e < m.edges_size(); e += stride)
        if (!m.is_deleted(Edge(std::uint32_t(e))))
            lengths.push_back(m.edge_length(Edge(std::uint32_t(e))));
    const float median = lengths.empty() ? 0.0f : float(edge_length_stats(lengths).median);
    return {std::uint32_t(m.n_vertices()), std::uint32_t(m.n_faces()), median, error};
}

// The state at a level checkpoint, measured on the reader's mesh (in a
// quantized stream its positions are on the grid).
BlockState exact_state(const SurfaceMesh& m, float error)
{
    return {std::uint32_t(m.n_vertices()), std::uint32_t(m.n_faces()), float(edge_length_stats(m).median), error};
}

void bounding_box(const Hierarchy& h, Eigen::Vector3f& lo, Eigen::Vector3f& hi)
{
    // Every position any state has: the input's and every one the op log
    // creates (collapse results and moves reach the base), so that the
    // grid covers them all and snapping never clamps.
    lo = hi = h.input.positions.front();
    auto add = [&](const Eigen::Vector3f& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    };
    for (const auto& p : h.input.positions)
        add(p);
    for (const OpRecord& r : h.log.records())
    {
        const int n = r.kind == OpKind::collapse ? 3 : r.kind == OpKind::move ? 2 : r.kind == OpKind::split ? 1 : 0;
        for (int i = 0; i < n; ++i)
            add(r.p[i]);
    }
    if (!lo.allFinite() || !hi.allFinite())
        throw InvalidArgument("stream: non-finite position");
}

class Encoder
{
public:
    Encoder(const Hierarchy& h, const WriteOptions& opt) : h_(h), opt_(opt) {}

    std::string run()
    {
        if (h_.levels.empty() || h_.input.positions.empty())
            throw InvalidArgument("stream: the hierarchy has no level");
        if (opt_.quantize_bits != 0 &&
            (opt_.quantize_bits < kMinQuantizationBits || opt_.quantize_bits > kMaxQuantizationBits))
            throw InvalidArgument("stream: quantization bits must be between " +
                                  std::to_string(kMinQuantizationBits) + " and " +
                                  std::to_string(kMaxQuantizationBits));
        if (opt_.records_per_block < 1)
            throw InvalidArgument("stream: records_per_block must be at least 1");
        if (opt_.zstd_level < 1 || opt_.zstd_level > 22)
            throw InvalidArgument("stream: zstd_level must be between 1 and 22");
        if (opt_.cell_bits < -1 || opt_.cell_bits > int(detail::VertexCells::kMaxBits))
            throw InvalidArgument("stream: cell_bits must be between -1 and " +
                                  std::to_string(detail::VertexCells::kMaxBits));
        Eigen::Vector3f lo, hi;
        bounding_box(h_, lo, hi);
        detail::FileHeader fh;
        if (opt_.quantize_bits)
        {
            fh.flags = kFlagQuantized;
            if (opt_.kept_prediction == KeptPrediction::equation4)
                fh.flags |= kFlagKeptByEquation4;
            fh.quantization_bits = std::uint8_t(opt_.quantize_bits);
            fh.cell_bits = std::uint8_t(opt_.cell_bits >= 0 ? unsigned(opt_.cell_bits)
                                                            : cell_bits_for(largest_state(), opt_.tile_vertices));
        }
        for (int i = 0; i < 3; ++i)
        {
            fh.bbox_min[i] = lo[i];
            fh.bbox_max[i] = hi[i];
        }
        const bool half_edge = collapses_mostly_keep_a_vertex();
        // Not with split modes: there the mirrored splits are the few whose
        // half-edge collapses would make thin faces, and the ring offset
        // names their right wings in fewer bits (up to 0.26%, hybrid).
        if (opt_.right_wing_by_opposition && !half_edge)
            fh.flags |= kFlagRightWingOpposite;
        if (half_edge)
            fh.flags |= kFlagSplitModes;
        quant_ = fh.quantization();
        // The records' coding follows from the header, as a reader's does.
        coding_ = detail::record_coding(detail::stream_info(fh));
        // Snapping moves every vertex by at most half a step per axis, so every
        // surface point by at most this much: the stored bounds include it.
        snap_error_ = quant_.enabled() ? float(0.5 * std::sqrt(3.0) * quant_.step) : 0.0f;

        base();
        const std::size_t coarsest = h_.levels.size() - 1;
        const std::size_t spans = opt_.down_to_input ? h_.levels.size() : coarsest;
        for (std::size_t t = 1; t <= spans; ++t)
            span(t);

        fh.levels = std::uint32_t(h_.levels.size());
        fh.blocks = blocks_;
        fh.records = records_;
        return detail::serialize(fh) + out_;
    }

private:
    float level_error(std::size_t k) const { return float(h_.levels[k].bound) + snap_error_; }

    // The most vertices any state of the stream has.
    std::size_t largest_state() const
    {
        std::size_t n = h_.input.positions.size();
        for (const HierarchyLevel& l : h_.levels)
            n = std::max(n, l.vertices);
        return n;
    }

    // Cells (VertexCells) pay on meshes that outgrow the cache. On a
    // 500k-vertex sphere they put a wave's records in spatial order: the
    // 14-bit stream 2.9% smaller, replay a quarter faster. Tiles are then
    // runs of whole cells with consecutive ranks: the cylinder's (61k
    // vertices) tiled stream 708,011 -> 642,783 B at the same replay speed,
    // its untiled one 602,795 -> 604,560 B. On the other shared meshes (under
    // 32,768 vertices) they change sizes by -1.0 to +0.3% and cost replay
    // 2-6% (the cell lists kept up to date; tiling does not speed those up),
    // so they keep ranks = vertex numbers. Cells hold about 600 vertices of
    // the largest state on a surface (about 4^bits cells of the grid meet
    // it), at most a quarter tile: 8^3, 16^3 or 32^3 cells give a
    // 1M-triangle sphere's streams within 0.3% of each other, but a tile is
    // made of whole cells.
    static unsigned cell_bits_for(std::size_t vertices, std::size_t tile_vertices)
    {
        if (vertices <= (std::size_t(1) << 15))
            return 0;
        const double per_cell = tile_vertices ? std::min(600.0, double(tile_vertices) / 4) : 600.0;
        unsigned bits = 1;
        while (bits < detail::VertexCells::kMaxBits && double(vertices) / double(1u << (2 * bits)) > per_cell)
            ++bits;
        return bits;
    }

    // Whether most collapses the stream undoes left their kept vertex in
    // place (half-edge collapses): then a split predicts it there, and codes
    // nothing but zero residuals for it. Otherwise it mirrors the new vertex.
    bool collapses_mostly_keep_a_vertex() const
    {
        const std::size_t end = opt_.down_to_input ? 0 : h_.levels.front().op_end;
        std::size_t collapses = 0, kept = 0;
        const auto& recs = h_.log.records();
        for (std::size_t i = end; i < h_.levels.back().op_end; ++i)
            if (recs[i].kind == OpKind::collapse)
            {
                ++collapses;
                kept += recs[i].p[1] == recs[i].p[2];
            }
        return 2 * kept > collapses;
    }

    void block(BlockKind kind, bool ends_level, std::uint16_t level, const std::vector<std::string>& sections,
               std::uint32_t items, std::uint32_t items2, const BlockState& after)
    {
        BlockHeader b;
        b.kind = kind;
        b.flags = ends_level ? kBlockEndsLevel : 0;
        b.level = level;
        const std::string payload = detail::pack_sections(b.kind, sections, opt_.zstd_level, b.raw_size);
        b.items = items;
        b.items2 = items2;
        b.vertices = after.vertices;
        b.faces = after.faces;
        b.resolution = after.resolution;
        b.error = after.error;
        out_ += detail::serialize_block(b, payload);
        ++blocks_;
    }

    void base()
    {
        const std::size_t coarsest = h_.levels.size() - 1;
        run_ = build_surface_mesh(h_.input);
        h_.log.apply(run_, 0, h_.levels[coarsest].op_end);
        const IndexedMesh base = run_.to_indexed();
        std::vector<std::uint32_t> compact(run_.vertices_size(), Vertex::invalid_index);
        for (std::uint32_t v = 0, next = 0; v < run_.vertices_size(); ++v)
            if (!run_.is_deleted(Vertex(v)) && !run_.is_isolated(Vertex(v)))
                compact[v] = next++;
        detail::BaseMesh decoded;
        std::vector<std::uint32_t> reader_id;
        const auto sections = detail::encode_base(base, quant_, decoded, reader_id);
        to_reader_.assign(run_.vertices_size(), Vertex::invalid_index);
        for (std::uint32_t v = 0; v < run_.vertices_size(); ++v)
            if (compact[v] != Vertex::invalid_index)
                to_reader_[v] = reader_id[compact[v]];
        reader_.reset(decoded.mesh, decoded.grid, quant_, coding_);
        block(BlockKind::base, true, std::uint16_t(coarsest), sections, std::uint32_t(decoded.mesh.n_vertices()),
              std::uint32_t(decoded.mesh.n_faces()), exact_state(reader_.mesh(), level_error(coarsest)));
    }

    Vertex rid(Vertex v) const
    {
        if (!v.is_valid())
            return v;
        if (v.idx >= to_reader_.size() || to_reader_[v.idx] == Vertex::invalid_index)
            throw InvalidArgument("stream: the op log refers to a vertex the reader does not have");
        return Vertex(to_reader_[v.idx]);
    }

    Vertex center(const OpRecord& r) const
    {
        switch (r.kind)
        {
        case OpKind::collapse:
            return rid(r.a);
        case OpKind::split:
            return rid(r.v);
        case OpKind::flip:
            return rid(r.c);
        case OpKind::move:
            return rid(r.v);
        }
        return {};
    }

    void emit(const detail::ScheduledRecord& s)
    {
        const auto& recs = h_.log.records();
        const OpRecord& r = recs[s.log_index];
        switch (r.kind)
        {
        case OpKind::collapse:
        {
            const Vertex nv = Vertex(reader_.next_id());
            // A move the split takes over: the stream's move restores p[0].
            const Eigen::Vector3f& new_pos = s.new_move != detail::kNoMove ? recs[s.new_move].p[0] : r.p[0];
            const Eigen::Vector3f& kept_pos = s.kept_move != detail::kNoMove ? recs[s.kept_move].p[0] : r.p[1];
            const Vertex kept = rid(r.a);
            const bool swapped = enc_.split(reader_, kept, rid(r.c), rid(r.d), new_pos, kept_pos);
            if (r.v.idx >= to_reader_.size())
                to_reader_.resize(r.v.idx + 1, Vertex::invalid_index);
            // Swapped: the reader's kept vertex is the builder's removed one.
            to_reader_[r.v.idx] = swapped ? kept.idx : nv.idx;
            to_reader_[r.a.idx] = swapped ? nv.idx : kept.idx;
            break;
        }
        case OpKind::split:
            enc_.collapse(reader_, rid(r.v), rid(r.b));
            to_reader_[r.v.idx] = Vertex::invalid_index;
            break;
        case OpKind::flip:
            enc_.flip(reader_, rid(r.c), rid(r.d));
            break;
        case OpKind::move:
            enc_.move(reader_, rid(r.v), r.p[0]);
            break;
        }
    }

    // Undoes log records [stop, from): the span that reaches the level
    // coarsest − t (or the input when t == levels).
    void span(std::size_t t)
    {
        const std::size_t coarsest = h_.levels.size() - 1;
        const bool to_input = t == h_.levels.size();
        const std::size_t stop = to_input ? 0 : h_.levels[coarsest - t].op_end;
        const std::size_t from = h_.levels[coarsest - t + 1].op_end;
        const std::uint16_t level = to_input ? kInputLevel : std::uint16_t(coarsest - t);
        const float before_error = level_error(coarsest - t + 1);
        const float after_error = to_input ? snap_error_ : level_error(coarsest - t);
        const auto& recs = h_.log.records();

        detail::ScheduleOptions so;
        so.tile_vertices = opt_.tile_vertices;
        // Fold a relaxation move into the split that placed its vertex, with
        // either kind of split prediction: it saves the move's type and first
        // vertex (paper's placement, 14-bit levels alone: cylinder -3.2%,
        // fandisk -0.7%; other shared meshes have no such moves).
        so.fold_moves = true;
        // Equation 4 inverted needs each split's ring where its collapse had
        // it (paper's placement, 14-bit levels alone: 0.1-3.9% smaller on the
        // shared meshes). Where cells name vertices (above 32,768) the extra
        // order cost more than it saved: the cylinder +1.8%, the 1M-triangle
        // sphere +2.6%, tile by tile a 100k-triangle sphere +2.2%.
        so.splits_follow_ring_positions = coding_.kept_by_equation4 && opt_.tile_vertices == 0 && coding_.cell_bits == 0;
        const std::vector<std::uint32_t> tiles = cell_tiles();
        so.tiles = tiles;
        std::vector<detail::ScheduledRecord> order = detail::schedule_span(h_.log, stop, from, run_, so);
        auto flush = [&](bool ends_level) {
            const std::uint32_t n = enc_.count();
            const BlockState after =
                ends_level ? exact_state(reader_.mesh(), after_error) : sampled_state(reader_.mesh(), before_error);
            block(BlockKind::refinement, ends_level, level, enc_.take(), n, 0, after);
            records_ += n;
        };
        // Inside a wave the records commute: sort them by type, then by the
        // rank of their first vertex (known when the wave starts: the splits
        // of a wave only add vertices at the ends of cells, which keeps the
        // order of those before).
        std::vector<std::pair<std::uint64_t, std::size_t>> wave; // (sort key, index into order)
        std::size_t emitted = 0;
        for (std::size_t i = 0; i < order.size();)
        {
            std::size_t j = i;
            wave.clear();
            for (; j < order.size() && order[j].wave == order[i].wave; ++j)
            {
                const OpRecord& r = recs[order[j].log_index];
                wave.push_back({(std::uint64_t(r.kind) << 32) | reader_.cells().rank(center(r).idx), j});
            }
            std::sort(wave.begin(), wave.end());
            for (const auto& [key, index] : wave)
            {
                emit(order[index]);
                ++emitted;
                if (enc_.count() == opt_.records_per_block && emitted < order.size())
                    flush(false);
            }
            i = j;
        }
        flush(true);
        check_level(level);
    }

    // With cells, tiles are runs of whole cells in their order, about
    // tile_vertices live vertices each, so that a tile's vertices have
    // consecutive ranks and its records' gaps stay small. Per builder handle
    // (empty: no cells, or no tiles).
    std::vector<std::uint32_t> cell_tiles() const
    {
        const detail::VertexCells& cells = reader_.cells();
        if (opt_.tile_vertices == 0 || cells.cell_bits() == 0)
            return {};
        std::vector<std::uint32_t> tile_of_cell(cells.cells());
        std::uint32_t tile = 0;
        std::size_t live = 0;
        for (std::size_t c = 0; c < cells.cells(); ++c)
        {
            tile_of_cell[c] = tile;
            for (const std::uint32_t v : cells.members(c))
                live += !reader_.mesh().is_deleted(Vertex(v));
            if (live >= opt_.tile_vertices)
                ++tile, live = 0;
        }
        std::vector<std::uint32_t> tiles(run_.vertices_size(), 0);
        for (std::uint32_t v = 0; v < run_.vertices_size() && v < to_reader_.size(); ++v)
            if (to_reader_[v] != Vertex::invalid_index)
                tiles[v] = tile_of_cell[cells.cell(to_reader_[v])];
        return tiles;
    }

    // The reader's state at the end of a span must be the builder's: the
    // writer reorders records (schedule.h), which is only right if they
    // commute. Linear in the mesh: vertex positions through the handle map,
    // faces as an order-free hash of their reader numbers. A wrong order
    // then fails the build instead of storing levels that are not the
    // builder's.
    void check_level(std::uint16_t level) const
    {
        const SurfaceMesh& got = reader_.mesh();
        auto fail = [&](const char* what) {
            throw std::logic_error(std::string("stream writer: ") + what + " at the end of " +
                                   (level == kInputLevel ? std::string("the input") : "level " + std::to_string(level)) +
                                   " differ from the hierarchy's (a bug in record scheduling)");
        };
        std::size_t vertices = 0;
        for (std::uint32_t v = 0; v < run_.vertices_size(); ++v)
        {
            if (run_.is_deleted(Vertex(v)) || run_.is_isolated(Vertex(v)))
                continue;
            ++vertices;
            const Vertex r = v < to_reader_.size() ? Vertex(to_reader_[v]) : Vertex();
            if (!r.is_valid() || r.idx >= got.vertices_size() || got.is_deleted(r))
                fail("the vertices");
            const detail::VertexPos want = reader_.storable(run_.position(Vertex(v))), have = reader_.position(r);
            if (reader_.quantized() ? want.q != have.q : std::memcmp(want.p.data(), have.p.data(), 12) != 0)
                fail("the positions");
        }
        std::size_t reader_vertices = 0;
        for (std::uint32_t v = 0; v < got.vertices_size(); ++v)
            reader_vertices += !got.is_deleted(Vertex(v)) && !got.is_isolated(Vertex(v));
        if (reader_vertices != vertices || got.n_faces() != run_.n_faces())
            fail("the counts");
        // Sum and xor of a 64-bit mix of each face's vertices, rotated to
        // start at the smallest.
        auto face_hash = [](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
            while (a > b || a > c)
                std::tie(a, b, c) = std::make_tuple(b, c, a);
            std::uint64_t x = (std::uint64_t(a) << 42) ^ (std::uint64_t(b) << 21) ^ c;
            x ^= x >> 31;
            x *= 0x7fb5d329728ea185ull;
            x ^= x >> 27;
            x *= 0x81dadef4bc2dd44dull;
            return x ^ (x >> 33);
        };
        auto faces_of = [&](const SurfaceMesh& m, bool map) {
            std::uint64_t sum = 0, xr = 0;
            for (std::uint32_t f = 0; f < m.faces_size(); ++f)
            {
                if (m.is_deleted(Face(f)))
                    continue;
                Vertex t[3];
                m.face_vertices(Face(f), t);
                std::uint32_t id[3];
                for (int k = 0; k < 3; ++k)
                    id[k] = map ? to_reader_[t[k].idx] : t[k].idx;
                const std::uint64_t hsh = face_hash(id[0], id[1], id[2]);
                sum += hsh;
                xr ^= hsh;
            }
            return std::make_pair(sum, xr);
        };
        if (faces_of(run_, true) != faces_of(got, false))
            fail("the faces");
    }

    const Hierarchy& h_;
    const WriteOptions& opt_;
    Quantization quant_;
    detail::RecordCoding coding_; // from the file header (detail::record_coding)
    float snap_error_ = 0;
    SurfaceMesh run_;                      // builder handles, for scheduling
    std::vector<std::uint32_t> to_reader_; // builder handle -> reader number
    ReplayMesh reader_;
    detail::RecordEncoder enc_;
    std::string out_;
    std::uint32_t blocks_ = 0;
    std::uint64_t records_ = 0;
};

} // namespace

std::string encode(const Hierarchy& h, const WriteOptions& opt)
{
    return Encoder(h, opt).run();
}

void write(const std::filesystem::path& path, const Hierarchy& hierarchy, const WriteOptions& options)
{
    const std::string bytes = encode(hierarchy, options);
    write_file_atomically(path, bytes);
}

} // namespace meshres::stream
