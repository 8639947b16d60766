// Copyright meshres developers. MIT licence.
// Wave scheduling of a level span (see schedule.h for why it is exact).

#include "stream/schedule.h"

#include <algorithm>

namespace meshres::stream::detail {

namespace {

// What a later record (in stream order) does first to a vertex's position.
enum class Next : std::uint8_t
{
    nothing,
    move,        // a move overwrites it
    removed,     // a collapse removes the vertex
    split_kept,  // a vertex split predicts from it, then overwrites it
};

// Moves worth storing, in log order: a move is dropped when the next thing
// that happens to its vertex in the stream overwrites or removes it. The
// stream runs the log backwards, so "next in the stream" is "previous in
// the log": scan the log forwards.
std::vector<std::uint8_t> moves_to_keep(const std::vector<OpRecord>& recs, std::size_t stop, std::size_t from,
                                        std::size_t vertices)
{
    std::vector<std::uint8_t> keep(from - stop, 1);
    std::vector<Next> next(vertices, Next::nothing);
    auto at = [&](Vertex v) -> Next& {
        if (v.idx >= next.size())
            next.resize(v.idx + 1, Next::nothing);
        return next[v.idx];
    };
    for (std::size_t i = stop; i < from; ++i)
    {
        const OpRecord& r = recs[i];
        switch (r.kind)
        {
        case OpKind::move:
            if (at(r.v) == Next::move || at(r.v) == Next::removed)
                keep[i - stop] = 0;
            else
                at(r.v) = Next::move;
            break;
        case OpKind::split: // the stream collapses r.v
            at(r.v) = Next::removed;
            break;
        case OpKind::collapse: // the stream splits r.a, re-creating r.v
            at(r.a) = Next::split_kept;
            at(r.v) = Next::nothing;
            break;
        case OpKind::flip:
            break;
        }
    }
    return keep;
}

} // namespace

std::vector<ScheduledRecord> schedule_span(const OpLog& log, std::size_t stop, std::size_t from, SurfaceMesh& run)
{
    const auto& recs = log.records();
    const std::vector<std::uint8_t> keep = moves_to_keep(recs, stop, from, run.vertices_size());
    // Latest wave that changed the connectivity around each vertex
    // (written), that read or changed it (touched), and that wrote its
    // position, created or removed it (placed). Connectivity does not depend
    // on positions, so a move conflicts only through `placed`.
    std::vector<std::uint32_t> written(run.vertices_size(), 0), touched(run.vertices_size(), 0),
        placed(run.vertices_size(), 0);
    std::vector<std::uint32_t> reads, writes;
    auto closed_ring = [&](Vertex c, std::vector<std::uint32_t>& out) {
        out.push_back(c.idx);
        run.for_each_outgoing(c, [&](Halfedge h) { out.push_back(run.to_vertex(h).idx); });
    };
    std::vector<ScheduledRecord> out;
    for (std::size_t i = from; i-- > stop;)
    {
        const OpRecord& r = recs[i];
        reads.clear();
        writes.clear();
        // Vertices whose position the record writes, or that it creates or removes.
        Vertex place[2];
        switch (r.kind)
        {
        case OpKind::collapse: // stream: split r.a, new vertex r.v
            reads.push_back(r.a.idx);
            reads.push_back(r.v.idx);
            place[0] = r.a;
            place[1] = r.v;
            break;
        case OpKind::split: // stream: collapse r.v into r.b
            closed_ring(r.v, reads);
            writes = reads;
            place[0] = r.v;
            break;
        case OpKind::flip:
            reads = {r.a.idx, r.b.idx, r.c.idx, r.d.idx};
            writes = reads;
            break;
        case OpKind::move:
            place[0] = r.v;
            break;
        }
        log.revert(run, i, i + 1);
        if (r.kind == OpKind::collapse)
        {
            writes.push_back(r.a.idx);
            closed_ring(r.v, writes); // the new vertex and its ring
        }
        if (r.kind == OpKind::move && !keep[i - stop])
            continue;
        std::size_t need = std::max(place[0].is_valid() ? place[0].idx : 0u, place[1].is_valid() ? place[1].idx : 0u);
        for (const std::uint32_t v : reads)
            need = std::max<std::size_t>(need, v);
        for (const std::uint32_t v : writes)
            need = std::max<std::size_t>(need, v);
        if (need >= written.size())
        {
            written.resize(need + 1, 0);
            touched.resize(need + 1, 0);
            placed.resize(need + 1, 0);
        }
        std::uint32_t wave = 0;
        for (const std::uint32_t v : reads)
            wave = std::max(wave, written[v]);
        for (const std::uint32_t v : writes)
            wave = std::max(wave, touched[v]);
        for (const Vertex v : place)
            if (v.is_valid())
                wave = std::max(wave, placed[v.idx]);
        ++wave;
        for (const std::uint32_t v : writes)
            written[v] = wave;
        for (const std::uint32_t v : reads)
            touched[v] = std::max(touched[v], wave);
        for (const std::uint32_t v : writes)
            touched[v] = std::max(touched[v], wave);
        for (const Vertex v : place)
            if (v.is_valid())
                placed[v.idx] = wave;
        out.push_back({i, wave});
    }
    std::stable_sort(out.begin(), out.end(),
                     [](const ScheduledRecord& a, const ScheduledRecord& b) { return a.wave < b.wave; });
    return out;
}

} // namespace meshres::stream::detail
