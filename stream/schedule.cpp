// Copyright meshres developers. MIT licence.
// Wave scheduling of a level span (see schedule.h for why it is exact).

#include "stream/schedule.h"

#include "core/error.h"

#include <algorithm>
#include <limits>
#include <map>
#include <queue>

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
// the log": scan the log forwards. (Not when a vertex split overwrites it:
// measured, the split's neighbours are predicted better when it comes.)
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

struct Folds
{
    std::vector<std::size_t> kept, new_vertex; // per span record: the move a split takes over, or kNoMove
};

// Moves that a vertex split can take over: the kept move of a vertex whose
// previous position write in the stream (the next one in the log) is a
// split that places it, as its kept or new vertex. Clears `keep` for them.
Folds fold_moves(const std::vector<OpRecord>& recs, std::size_t stop, std::size_t from, std::size_t vertices,
                 std::vector<std::uint8_t>& keep)
{
    Folds f{std::vector<std::size_t>(from - stop, kNoMove), std::vector<std::size_t>(from - stop, kNoMove)};
    std::vector<std::size_t> pending(vertices, kNoMove);
    auto at = [&](Vertex v) -> std::size_t& {
        if (v.idx >= pending.size())
            pending.resize(v.idx + 1, kNoMove);
        return pending[v.idx];
    };
    for (std::size_t i = stop; i < from; ++i)
    {
        const OpRecord& r = recs[i];
        if (r.kind == OpKind::move && keep[i - stop])
            at(r.v) = i;
        else if (r.kind == OpKind::collapse) // the stream splits r.a, re-creating r.v
        {
            for (const auto& [v, into] : {std::pair{r.a, &f.kept}, std::pair{r.v, &f.new_vertex}})
                if (std::size_t& m = at(v); m != kNoMove)
                {
                    (*into)[i - stop] = m;
                    keep[m - stop] = 0;
                    m = kNoMove;
                }
        }
    }
    return f;
}

// Interleaves the bits of three 10-bit integers (Morton order).
std::uint32_t spread_bits(std::uint32_t x)
{
    x &= 0x3ff;
    x = (x | (x << 16)) & 0x030000ff;
    x = (x | (x << 8)) & 0x0300f00f;
    x = (x | (x << 4)) & 0x030c30c3;
    x = (x | (x << 2)) & 0x09249249;
    return x;
}

// Tiles of about `size` vertices that are close in space: the live
// vertices of `run` in Morton order of their positions, cut into runs.
std::vector<std::uint32_t> spatial_tiles(const SurfaceMesh& run, std::size_t size)
{
    std::vector<std::uint32_t> tile(run.vertices_size(), 0);
    if (size == 0 || run.n_vertices() <= size)
        return tile;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (std::uint32_t v = 0; v < run.vertices_size(); ++v)
        if (!run.is_deleted(Vertex(v)))
        {
            lo = lo.cwiseMin(run.position(Vertex(v)));
            hi = hi.cwiseMax(run.position(Vertex(v)));
        }
    const Eigen::Vector3f extent = (hi - lo).cwiseMax(Eigen::Vector3f::Constant(1e-30f));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> keyed; // (Morton code, vertex)
    keyed.reserve(run.n_vertices());
    for (std::uint32_t v = 0; v < run.vertices_size(); ++v)
        if (!run.is_deleted(Vertex(v)))
        {
            const Eigen::Vector3f t = (run.position(Vertex(v)) - lo).cwiseQuotient(extent) * 1023.0f;
            std::uint32_t code = 0;
            for (int k = 0; k < 3; ++k)
                code |= spread_bits(std::uint32_t(std::clamp(t[k], 0.0f, 1023.0f))) << k;
            keyed.push_back({code, v});
        }
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t i = 0; i < keyed.size(); ++i)
        tile[keyed[i].second] = std::uint32_t(i / size);
    return tile;
}

} // namespace

std::vector<ScheduledRecord> schedule_span(const OpLog& log, std::size_t stop, std::size_t from, SurfaceMesh& run,
                                           const ScheduleOptions& options)
{
    const auto& recs = log.records();
    const std::size_t tile_vertices = options.tile_vertices;
    std::vector<std::uint8_t> keep = moves_to_keep(recs, stop, from, run.vertices_size());
    Folds folds;
    if (options.fold_moves)
        folds = fold_moves(recs, stop, from, run.vertices_size(), keep);
    auto scheduled = [&](std::size_t log_index, std::uint32_t wave) {
        ScheduledRecord s{log_index, wave};
        if (options.fold_moves)
        {
            s.kept_move = folds.kept[log_index - stop];
            s.new_move = folds.new_vertex[log_index - stop];
        }
        return s;
    };
    std::vector<std::uint32_t> tile_of = options.tiles.empty()
                                             ? spatial_tiles(run, tile_vertices)
                                             : std::vector<std::uint32_t>(options.tiles.begin(), options.tiles.end());
    // A record follows every record it conflicts with; its wave is one more
    // than the latest of them. Per vertex, in stream order:
    //  - the last record that rewired its neighbourhood (last_write), and
    //    the last such record that is not a vertex split (last_other_write);
    //  - since then, the latest waves of the vertex splits that read it as a
    //    wing, of the vertex splits that only changed its ring (a neighbour
    //    of their new vertex), and of the collapses that did (a neighbour of
    //    the vertex they remove: cring). Every other vertex a record reads it
    //    also changes (a split's centre and new vertex, a flip's four), so
    //    wings are the only reads kept apart;
    //  - the last record that wrote its position, created or removed it
    //    (last_place). Connectivity does not depend on positions, so a move
    //    conflicts only through last_place. With
    //    splits_follow_ring_positions a vertex split also follows the
    //    last_place of every neighbour of its kept vertex, so that it sees
    //    them where its collapse saw them (moves later in the log may still
    //    come before it: keeping those after it too cost the 100k-triangle
    //    sphere 2.2% and saved the shared meshes under 0.5%).
    // A vertex split only relabels the faces of one fan of its centre, those
    // between its wings, and adds two faces at the wings, so two splits
    // commute unless the centre or new vertex of one is the centre, new
    // vertex or a wing of the other: the ring changes of a split never order
    // it against another split. A collapse only merges the faces around the
    // vertex it removes, so two collapses commute unless one removes a
    // neighbour of the other's vertex (they share faces); what each checks
    // (link condition, wing valences) stays as it was in either order. Any
    // other pair keeps the closed-ring rule. Waves need only the latest
    // waves; the explicit conflict graph (lists, preds) only ordering by
    // tiles.
    constexpr std::uint32_t none = std::uint32_t(-1);
    const bool tiled = tile_vertices > 0 && run.n_vertices() > tile_vertices;
    if (tile_of.size() < run.vertices_size())
        tile_of.resize(run.vertices_size(), 0);
    struct VertexState
    {
        std::uint32_t last_write = none, last_other_write = none, last_place = none;
        std::uint32_t wing_read_wave = 0, ring_wave = 0, cring_wave = 0;
    };
    struct VertexLists // since last_write, for tiles
    {
        std::vector<std::uint32_t> wing_readers, ring_writers, cring_writers;
    };
    std::vector<VertexState> state(run.vertices_size());
    std::vector<VertexLists> lists(tiled ? run.vertices_size() : 0);
    std::vector<std::uint32_t> wings, writes, ring, cring, reads;
    struct Node
    {
        std::size_t log_index;
        std::uint32_t wave, tile;
    };
    std::vector<Node> nodes;
    std::vector<std::uint32_t> pred_start{0}, preds; // predecessors of node j: preds[pred_start[j], pred_start[j+1])
    std::vector<std::uint32_t> mine;
    for (std::size_t i = from; i-- > stop;)
    {
        const OpRecord& r = recs[i];
        wings.clear();
        writes.clear();
        ring.clear();
        cring.clear();
        reads.clear();
        // Vertices whose position the record writes, or that it creates or removes.
        Vertex place[2];
        Vertex center;
        const bool split = r.kind == OpKind::collapse; // stream: split r.a, new vertex r.v
        switch (r.kind)
        {
        case OpKind::collapse:
            writes = {r.a.idx, r.v.idx};
            for (const Vertex w : {r.c, r.d})
                if (w.is_valid())
                    wings.push_back(w.idx);
            place[0] = r.a;
            place[1] = r.v;
            center = r.a;
            break;
        case OpKind::split: // stream: collapse r.v into r.b
            writes = {r.v.idx};
            run.for_each_outgoing(r.v, [&](Halfedge h) { cring.push_back(run.to_vertex(h).idx); });
            place[0] = r.v;
            center = r.v;
            break;
        case OpKind::flip:
            writes = {r.a.idx, r.b.idx, r.c.idx, r.d.idx};
            center = r.c;
            break;
        case OpKind::move:
            place[0] = r.v;
            center = r.v;
            break;
        }
        log.revert(run, i, i + 1);
        if (split) // the new vertex's other neighbours
        {
            run.for_each_outgoing(r.v, [&](Halfedge h) {
                const std::uint32_t w = run.to_vertex(h).idx;
                if (w != r.a.idx)
                    ring.push_back(w);
            });
            // (Equation 4 moved the kept vertex; a half-edge collapse did not,
            // and its split predicts nothing from where the ring is.)
            if (options.splits_follow_ring_positions && r.p[1] != r.p[2])
            {
                // Its predictions read the positions of the kept vertex's
                // whole ring before it: equation 4's star.
                reads = ring;
                run.for_each_outgoing(r.a, [&](Halfedge h) {
                    const std::uint32_t w = run.to_vertex(h).idx;
                    if (w != r.v.idx)
                        reads.push_back(w);
                });
            }
        }
        if (r.kind == OpKind::move && !keep[i - stop])
            continue;
        std::size_t need = std::max(place[0].is_valid() ? place[0].idx : 0u, place[1].is_valid() ? place[1].idx : 0u);
        for (const auto* set : {&wings, &writes, &ring, &cring, &reads})
            for (const std::uint32_t v : *set)
                need = std::max<std::size_t>(need, v);
        if (need >= state.size())
        {
            state.resize(need + 1);
            if (tiled)
                lists.resize(need + 1);
            tile_of.resize(need + 1, 0);
        }
        if (split)
            tile_of[r.v.idx] = tile_of[r.a.idx]; // a new vertex lives where it splits off
        const std::uint32_t j = std::uint32_t(nodes.size());
        // Every conflict raises the wave and, with tiles, is a predecessor:
        // a record (after), or the accesses of some kinds to v since its
        // last write (after_accesses: their latest wave, or their records).
        std::uint32_t wave = 0;
        mine.clear();
        auto after = [&](std::uint32_t node) {
            if (node == none)
                return;
            wave = std::max(wave, nodes[node].wave);
            if (tiled)
                mine.push_back(node);
        };
        enum Access : unsigned
        {
            wing_reads = 1,
            split_rings = 2,
            collapse_rings = 4,
        };
        auto after_accesses = [&](std::uint32_t v, unsigned kinds) {
            const VertexState& st = state[v];
            const std::pair<std::uint32_t, const std::vector<std::uint32_t>*> of[] = {
                {st.wing_read_wave, tiled ? &lists[v].wing_readers : nullptr},
                {st.ring_wave, tiled ? &lists[v].ring_writers : nullptr},
                {st.cring_wave, tiled ? &lists[v].cring_writers : nullptr},
            };
            for (unsigned k = 0; k < 3; ++k)
                if (kinds & (1u << k))
                {
                    wave = std::max(wave, of[k].first);
                    if (tiled)
                        mine.insert(mine.end(), of[k].second->begin(), of[k].second->end());
                }
        };
        // The rules of the comment above, by what the record does to v.
        const unsigned others_rings = split ? collapse_rings : split_rings | collapse_rings;
        for (const std::uint32_t v : wings)
        {
            after(state[v].last_write);
            after_accesses(v, others_rings);
        }
        for (const std::uint32_t v : writes)
        {
            after(state[v].last_write);
            after_accesses(v, wing_reads | others_rings);
        }
        for (const std::uint32_t v : ring) // a split's ring changes
        {
            after(state[v].last_other_write);
            after_accesses(v, collapse_rings);
        }
        for (const std::uint32_t v : cring) // a collapse's ring changes
        {
            after(state[v].last_write);
            after_accesses(v, wing_reads | split_rings);
        }
        for (const Vertex v : place)
            if (v.is_valid())
                after(state[v.idx].last_place);
        for (const std::uint32_t v : reads) // options.splits_follow_ring_positions
            after(state[v].last_place);
        if (tiled)
        {
            std::sort(mine.begin(), mine.end());
            mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
            preds.insert(preds.end(), mine.begin(), mine.end());
            pred_start.push_back(std::uint32_t(preds.size()));
        }
        // A write resets what later records must check through it: they all
        // follow it. A split's write keeps the ring changes: later splits do
        // not check them, so they need not follow it.
        for (const std::uint32_t v : writes)
        {
            VertexState& st = state[v];
            st.last_write = j;
            st.wing_read_wave = 0;
            if (tiled)
                lists[v].wing_readers.clear();
            if (split)
                continue;
            st.last_other_write = j;
            st.ring_wave = st.cring_wave = 0;
            if (tiled)
            {
                lists[v].ring_writers.clear();
                lists[v].cring_writers.clear();
            }
        }
        for (const std::uint32_t v : wings)
        {
            state[v].wing_read_wave = std::max(state[v].wing_read_wave, wave + 1);
            if (tiled)
                lists[v].wing_readers.push_back(j);
        }
        for (const std::uint32_t v : ring)
        {
            state[v].ring_wave = std::max(state[v].ring_wave, wave + 1);
            if (tiled)
                lists[v].ring_writers.push_back(j);
        }
        for (const std::uint32_t v : cring)
        {
            state[v].cring_wave = std::max(state[v].cring_wave, wave + 1);
            if (tiled)
                lists[v].cring_writers.push_back(j);
        }
        for (const Vertex v : place)
            if (v.is_valid())
                state[v.idx].last_place = j;
        nodes.push_back({i, wave + 1, tile_of[center.idx]});
    }

    // Order: every record after its predecessors; within that, stay in one
    // tile as long as it has records ready (lowest wave first), so that the
    // reader works on one region of the mesh at a time instead of sweeping
    // the whole mesh once per wave. A group is a run of one tile and one
    // wave: its records commute (a wave holds no two records that conflict).
    const std::size_t n = nodes.size();
    std::vector<ScheduledRecord> out;
    out.reserve(n);
    if (!tiled) // one tile: the order is the wave order
    {
        for (const Node& node : nodes)
            out.push_back(scheduled(node.log_index, node.wave));
        std::stable_sort(out.begin(), out.end(),
                         [](const ScheduledRecord& a, const ScheduledRecord& b) { return a.wave < b.wave; });
        return out;
    }
    std::vector<std::uint32_t> pending(n), succ_start(n + 1, 0), succ(preds.size());
    for (std::size_t j = 0; j < n; ++j)
    {
        pending[j] = pred_start[j + 1] - pred_start[j];
        for (std::uint32_t k = pred_start[j]; k < pred_start[j + 1]; ++k)
            ++succ_start[preds[k] + 1];
    }
    for (std::size_t j = 0; j < n; ++j)
        succ_start[j + 1] += succ_start[j];
    {
        std::vector<std::uint32_t> fill(succ_start.begin(), succ_start.end() - 1);
        for (std::size_t j = 0; j < n; ++j)
            for (std::uint32_t k = pred_start[j]; k < pred_start[j + 1]; ++k)
                succ[fill[preds[k]]++] = std::uint32_t(j);
    }
    using Ready = std::pair<std::uint32_t, std::uint32_t>; // (wave, node): the earliest first
    std::map<std::uint32_t, std::priority_queue<Ready, std::vector<Ready>, std::greater<Ready>>> ready;
    for (std::size_t j = 0; j < n; ++j)
        if (pending[j] == 0)
            ready[nodes[j].tile].push({nodes[j].wave, std::uint32_t(j)});
    std::uint32_t group = 0, group_tile = 0, group_wave = 0, at = 0;
    while (!ready.empty())
    {
        auto it = ready.lower_bound(at);
        if (it == ready.end())
            it = ready.begin();
        at = it->first;
        while (!it->second.empty())
        {
            const auto [wave, j] = it->second.top();
            it->second.pop();
            if (out.empty() || wave != group_wave || at != group_tile)
            {
                ++group;
                group_wave = wave;
                group_tile = at;
            }
            out.push_back(scheduled(nodes[j].log_index, group));
            for (std::uint32_t k = succ_start[j]; k < succ_start[j + 1]; ++k)
            {
                const std::uint32_t s = succ[k];
                if (--pending[s] == 0)
                    ready[nodes[s].tile].push({nodes[s].wave, s}); // may be this tile: `it` stays valid
            }
        }
        ready.erase(it);
        ++at;
    }
    if (out.size() != n)
        throw InvalidArgument("stream: the records of a span do not form an order"); // cannot happen
    return out;
}

} // namespace meshres::stream::detail
