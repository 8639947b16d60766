// The writer's record order inside a level span (stream/schedule.h): every
// wave (a group, tile by tile) holds records that commute, so applying a
// wave's records in any order reaches the same state as the log order.

#include "core/hierarchy/hierarchy.h"
#include "core/surface_mesh.h"
#include "stream/schedule.h"
#include "tests/mesh_compare.h"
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
    std::size_t records = 0, groups = 0, splits = 0;
    /// Pairs of vertex splits of one group whose new vertices share a
    /// neighbour: the pairs the ring-write rule lets commute.
    std::size_t sharing_pairs = 0;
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
        std::size_t sharing = 0, groups = 0, splits = 0;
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
            std::vector<std::uint32_t> marked;
            for (const std::size_t li : group)
            {
                REQUIRE_NOTHROW(h.log.revert(m, li, li + 1));
                const OpRecord& r = h.log.records()[li];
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
            ++groups;
            i = j;
        }
        check_same_state(m, run);
        out.groups = groups;
        out.splits = splits;
        out.sharing_pairs = sharing;
    }
    return out;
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
        for (const IndexedMesh& input : {gen::make_sphere(so), gen::make_terrain(to)})
        {
            HierarchyOptions o = relative_hierarchy_options(input, 0.002, 3);
            o.measure_hausdorff = false;
            const Hierarchy h = build_hierarchy(input, o);
            REQUIRE(h.levels.size() >= 2);
            for (const std::size_t tile : {std::size_t(0), std::size_t(64)})
            {
                CAPTURE(tile);
                std::mt19937_64 rng(7);
                SurfaceMesh run = build_surface_mesh(h.input);
                const std::size_t coarsest = h.levels.size() - 1;
                h.log.apply(run, 0, h.levels[coarsest].op_end);
                std::size_t sharing = 0;
                // Coarse to fine, then level 0 back to the input, as the writer goes.
                for (std::size_t t = 1; t <= h.levels.size(); ++t)
                {
                    const bool to_input = t == h.levels.size();
                    const std::size_t stop = to_input ? 0 : h.levels[coarsest - t].op_end;
                    const std::size_t from = h.levels[coarsest - t + 1].op_end;
                    CAPTURE(t);
                    const SpanCheck c = check_span(h, stop, from, run, tile, rng);
                    MESSAGE("span " << t << ", tiles of " << tile << ": " << c.records << " records in " << c.groups
                                    << " groups, " << c.splits << " vertex splits, " << c.sharing_pairs
                                    << " share a neighbour with an earlier split of their group");
                    CHECK(c.groups < c.records);
                    sharing += c.sharing_pairs;
                }
                // The ring-write rule is exercised: splits whose new vertices
                // share a neighbour do land in one wave.
                CHECK(sharing > 0);
            }
        }
    }
}
