// The writer's record order inside a level span (stream/schedule.h): every
// wave (a group, tile by tile) holds records that commute, so applying a
// wave's records in any order reaches the same state as the log order; and a
// vertex split that takes over its vertex's next move reaches it too.

#include "core/hierarchy/hierarchy.h"
#include "core/surface_mesh.h"
#include "stream/schedule.h"
#include "core/io/mesh_io.h"
#include "core/repair.h"
#include "tests/mesh_compare.h"
#include "tests/test_data.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <vector>

using namespace meshres;

namespace {

// Same live vertices at the same positions (bit patterns), same faces.
void check_same_state(const SurfaceMesh& a, const SurfaceMesh& b)
{
    REQUIRE(a.vertices_size() == b.vertices_size());
    std::size_t differ = 0;
    for (std::uint32_t v = 0; v < a.vertices_size(); ++v)
    {
        const Vertex h(v);
        if (a.is_deleted(h) != b.is_deleted(h))
            ++differ;
        else if (!a.is_deleted(h) && std::memcmp(a.position(h).data(), b.position(h).data(), 12) != 0)
            ++differ;
    }
    CHECK(differ == 0);
    CHECK(test::canonical(a.to_indexed()) == test::canonical(b.to_indexed()));
    CHECK(a.is_valid());
}

struct SpanCheck
{
    std::size_t records = 0, groups = 0, splits = 0, collapses = 0;
    /// Vertex splits of one group whose new vertex shares a neighbour with
    /// that of an earlier split of the group, and collapses whose removed
    /// vertex shares one with an earlier collapse's: the pairs the ring
    /// rules let commute.
    std::size_t sharing_splits = 0, sharing_collapses = 0;
};

// Schedules the span [stop, from) on `run`, then replays its groups from
// `before` with the records of each group shuffled, and compares.
SpanCheck check_span(const Hierarchy& h, std::size_t stop, std::size_t from, SurfaceMesh& run,
                     std::size_t tile_vertices, std::mt19937_64& rng)
{
    const SurfaceMesh before = run;
    stream::detail::ScheduleOptions so;
    so.tile_vertices = tile_vertices;
    const auto order = stream::detail::schedule_span(h.log, stop, from, run, so);
    SpanCheck out;
    out.records = order.size();
    for (int trial = 0; trial < 3; ++trial)
    {
        SurfaceMesh m = before;
        std::vector<std::uint32_t> owner(m.vertices_size() + 2 * (from - stop), std::uint32_t(-1));
        std::vector<std::uint32_t> owner_c(owner.size(), std::uint32_t(-1));
        std::size_t sharing = 0, sharing_c = 0, groups = 0, splits = 0, collapses = 0;
        for (std::size_t i = 0; i < order.size();)
        {
            std::size_t j = i;
            while (j < order.size() && order[j].wave == order[i].wave)
                ++j;
            std::vector<std::size_t> group;
            for (std::size_t k = i; k < j; ++k)
                group.push_back(order[k].log_index);
            if (trial == 1)
                std::reverse(group.begin(), group.end());
            else if (trial == 2)
                std::shuffle(group.begin(), group.end(), rng);
            std::vector<std::uint32_t> marked, marked_c;
            for (const std::size_t li : group)
            {
                const OpRecord& r = h.log.records()[li];
                if (r.kind == OpKind::split) // a stream collapse of r.v: its neighbours before
                {
                    ++collapses;
                    bool shares = false;
                    m.for_each_outgoing(r.v, [&](Halfedge he) {
                        const std::uint32_t w = m.to_vertex(he).idx;
                        if (w >= owner_c.size())
                            return;
                        shares |= owner_c[w] != std::uint32_t(-1) && owner_c[w] != r.v.idx;
                        owner_c[w] = r.v.idx;
                        marked_c.push_back(w);
                    });
                    sharing_c += shares;
                }
                REQUIRE_NOTHROW(h.log.revert(m, li, li + 1));
                if (r.kind != OpKind::collapse) // a stream vertex split
                    continue;
                ++splits;
                bool shares = false;
                m.for_each_outgoing(r.v, [&](Halfedge he) {
                    const std::uint32_t w = m.to_vertex(he).idx;
                    if (w >= owner.size() || w == r.a.idx)
                        return;
                    if (owner[w] != std::uint32_t(-1) && owner[w] != r.v.idx)
                        shares = true;
                    owner[w] = r.v.idx;
                    marked.push_back(w);
                });
                sharing += shares;
            }
            for (const std::uint32_t w : marked)
                owner[w] = std::uint32_t(-1);
            for (const std::uint32_t w : marked_c)
                owner_c[w] = std::uint32_t(-1);
            ++groups;
            i = j;
        }
        check_same_state(m, run);
        out.groups = groups;
        out.splits = splits;
        out.collapses = collapses;
        out.sharing_splits = sharing;
        out.sharing_collapses = sharing_c;
    }
    return out;
}

// Calls span(t, stop, from) for every span of h in the writer's order (coarse
// to fine, then level 0 back to the input: log records [stop, from) undone),
// with `run` at the state the span starts from; span leaves it at the next.
template <class F> void for_each_span(const Hierarchy& h, SurfaceMesh& run, F&& span)
{
    run = build_surface_mesh(h.input);
    const std::size_t coarsest = h.levels.size() - 1;
    h.log.apply(run, 0, h.levels[coarsest].op_end);
    for (std::size_t t = 1; t <= h.levels.size(); ++t)
    {
        const bool to_input = t == h.levels.size();
        const std::size_t stop = to_input ? 0 : h.levels[coarsest - t].op_end;
        const std::size_t from = h.levels[coarsest - t + 1].op_end;
        CAPTURE(t);
        span(t, stop, from);
    }
}

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("the records of a wave commute: any order inside each wave reaches the span's state")
    {
        gen::SphereOptions so;
        so.frequency = 24;
        so.unevenness = 3.0f;
        so.bump_amplitude = 0.1f;
        gen::TerrainOptions to;
        to.size = 48;
        // Edges 30 times longer on one side than on the other: the coarse
        // side is split towards L0, so the span back to the input is mostly
        // collapses there.
        gen::SphereOptions uo;
        uo.frequency = 24;
        uo.unevenness = 30.0f;
        std::size_t sharing_collapses = 0;
        for (const IndexedMesh& input : {gen::make_sphere(so), gen::make_terrain(to), gen::make_sphere(uo)})
        {
            HierarchyOptions o = relative_hierarchy_options(input, 0.002, 3);
            o.measure_hausdorff = false;
            const Hierarchy h = build_hierarchy(input, o);
            REQUIRE(h.levels.size() >= 2);
            for (const std::size_t tile : {std::size_t(0), std::size_t(64)})
            {
                CAPTURE(tile);
                std::mt19937_64 rng(7);
                SurfaceMesh run;
                std::size_t sharing = 0;
                for_each_span(h, run, [&](std::size_t t, std::size_t stop, std::size_t from) {
                    const SpanCheck c = check_span(h, stop, from, run, tile, rng);
                    MESSAGE("span " << t << ", tiles of " << tile << ": " << c.records << " records in " << c.groups
                                    << " groups, " << c.splits << " vertex splits (" << c.sharing_splits
                                    << " share a neighbour with an earlier split of their group), " << c.collapses
                                    << " collapses (" << c.sharing_collapses << ")");
                    CHECK(c.groups < c.records);
                    sharing += c.sharing_splits;
                    sharing_collapses += c.sharing_collapses;
                });
                // The ring-write rule is exercised: splits whose new vertices
                // share a neighbour do land in one wave.
                CHECK(sharing > 0);
            }
        }
        // And so do collapses of vertices with a common neighbour.
        CHECK(sharing_collapses > 0);
    }

    TEST_CASE("splits_follow_ring_positions: a split that undoes equation 4 sees its ring as the collapse did")
    {
        // Inverting equation 4 reads the kept vertex's whole ring. Count the
        // stream vertex splits whose kept vertex moved (equation 4) and that
        // find a neighbour somewhere else than the log order puts it: moves
        // of neighbours that the wave order lets pass them.
        IndexedMesh input = read_mesh(test::samples_dir() / "fandisk.off");
        repair(input);
        HierarchyOptions o = relative_hierarchy_options(input, 0.001, 4);
        o.measure_hausdorff = false;
        const Hierarchy h = build_hierarchy(input, o);
        const auto& recs = h.log.records();
        auto moved_kept = [&](const OpRecord& r) { return r.kind == OpKind::collapse && r.p[1] != r.p[2]; };
        // Each such split's ring positions, in log order.
        auto ring_of = [](const SurfaceMesh& m, Vertex kept) {
            std::vector<std::pair<std::uint32_t, Eigen::Vector3f>> ring;
            m.for_each_outgoing(kept, [&](Halfedge he) {
                const Vertex w = m.to_vertex(he);
                ring.push_back({w.idx, m.position(w)});
            });
            return ring;
        };
        std::size_t splits = 0, misplaced[2] = {0, 0};
        SurfaceMesh run;
        for_each_span(h, run, [&](std::size_t, std::size_t stop, std::size_t from) {
            std::vector<std::vector<std::pair<std::uint32_t, Eigen::Vector3f>>> logged(from - stop);
            SurfaceMesh in_log = run;
            for (std::size_t li = from; li-- > stop;)
            {
                if (moved_kept(recs[li]))
                    logged[li - stop] = ring_of(in_log, recs[li].a);
                h.log.revert(in_log, li, li + 1);
            }
            SurfaceMesh next;
            for (const bool follow : {false, true})
            {
                SurfaceMesh scheduled_run = run;
                stream::detail::ScheduleOptions so;
                so.splits_follow_ring_positions = follow;
                const auto order = stream::detail::schedule_span(h.log, stop, from, scheduled_run, so);
                check_same_state(in_log, scheduled_run);
                SurfaceMesh m = run;
                for (const auto& sr : order)
                {
                    const std::size_t li = sr.log_index;
                    if (moved_kept(recs[li]))
                    {
                        splits += follow;
                        bool same = true;
                        for (const auto& [w, p] : logged[li - stop])
                            same &= m.position(Vertex(w)) == p;
                        misplaced[follow] += !same;
                    }
                    h.log.revert(m, li, li + 1);
                }
                next = scheduled_run;
            }
            run = next;
        });
        MESSAGE("fandisk, paper's placement: " << splits << " splits of equation-4 collapses; with a neighbour "
                                               << "elsewhere than at the collapse: " << misplaced[0]
                                               << " in the plain wave order, " << misplaced[1]
                                               << " with splits_follow_ring_positions");
        REQUIRE(splits > 1000);
        CHECK(misplaced[0] > 0);
        CHECK(misplaced[1] * 5 <= misplaced[0]); // those left: moves later in the log that pass it
    }

    TEST_CASE("a vertex split that takes over its vertex's next move reaches the span's state, either placement")
    {
        // ScheduleOptions::fold_moves: the move is dropped and the split
        // writes the moved position. fandisk's hierarchies have such moves
        // with the paper's placement as well as with half-edge collapses.
        IndexedMesh input = read_mesh(test::samples_dir() / "fandisk.off");
        repair(input);
        for (const CollapsePlacement placement : {CollapsePlacement::plane_projection, CollapsePlacement::endpoint})
        {
            CAPTURE(int(placement));
            HierarchyOptions o = relative_hierarchy_options(input, 0.001, 4);
            o.measure_hausdorff = false;
            o.normalize.collapse.placement = placement;
            const Hierarchy h = build_hierarchy(input, o);
            const auto& recs = h.log.records();
            SurfaceMesh run;
            std::size_t folded = 0, moves_kept = 0, moves_unfolded = 0;
            for_each_span(h, run, [&](std::size_t, std::size_t stop, std::size_t from) {
                SurfaceMesh plain_run = run;
                const auto plain = stream::detail::schedule_span(h.log, stop, from, plain_run, {});
                SurfaceMesh m = run;
                stream::detail::ScheduleOptions so;
                so.fold_moves = true;
                const auto order = stream::detail::schedule_span(h.log, stop, from, run, so);
                check_same_state(plain_run, run);
                for (const auto& s : order)
                {
                    const OpRecord& r = recs[s.log_index];
                    REQUIRE_NOTHROW(h.log.revert(m, s.log_index, s.log_index + 1));
                    moves_kept += r.kind == OpKind::move;
                    if (s.kept_move == stream::detail::kNoMove && s.new_move == stream::detail::kNoMove)
                        continue;
                    // Only a stream vertex split (a log collapse of r.v into r.a) takes over
                    // moves, each of its own vertex and earlier in the log (later in the stream).
                    REQUIRE(r.kind == OpKind::collapse);
                    for (const std::size_t mi : {s.kept_move, s.new_move})
                    {
                        if (mi == stream::detail::kNoMove)
                            continue;
                        REQUIRE(recs[mi].kind == OpKind::move);
                        CHECK((recs[mi].v == (mi == s.kept_move ? r.a : r.v)));
                        CHECK(mi < s.log_index);
                        m.set_position(recs[mi].v, recs[mi].p[0]); // where undoing the move puts it
                        ++folded;
                    }
                }
                for (const auto& s : plain)
                    moves_unfolded += recs[s.log_index].kind == OpKind::move;
                // The state at the end of the span is the same without the dropped moves.
                check_same_state(m, run);
            });
            MESSAGE("fandisk, placement " << int(placement) << ": " << folded << " moves folded into splits, "
                                           << moves_kept << " stored (" << moves_unfolded << " without folding)");
            CHECK(folded > 0);
            CHECK(moves_kept + folded == moves_unfolded);
        }
    }
}
