// Copyright meshres developers. MIT licence.
// repair(): degenerate/duplicate removal, non-manifold edges, orientation,
// non-manifold vertices, compaction. Connectivity is held in flat arrays
// indexed by corner c = 3 f + k, the corner k of face f, which also names the
// face's edge from vertex k to vertex k+1 (mod 3).

#include "core/repair.h"

#include "core/error.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace meshres {

namespace {

constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

std::uint32_t face_of(std::uint32_t c) { return c / 3; }
std::uint32_t next_corner(std::uint32_t c) { return c - c % 3 + (c % 3 + 1) % 3; }
std::uint32_t prev_corner(std::uint32_t c) { return c - c % 3 + (c % 3 + 2) % 3; }

bool is_degenerate(const IndexedMesh& mesh, const Triangle& t, double ratio)
{
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
        return true;
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
    const Eigen::Vector3d e0 = mesh.positions[t[1]].cast<double>() - a;
    const Eigen::Vector3d e1 = mesh.positions[t[2]].cast<double>() - a;
    const double cross2 = e0.cross(e1).squaredNorm(); // (2 area)^2
    const double longest2 = std::max({e0.squaredNorm(), e1.squaredNorm(), (e1 - e0).squaredNorm()});
    if (!std::isfinite(cross2) || !std::isfinite(longest2))
        return true;
    // 2 area <= ratio * longest^2, squared to avoid the sqrt.
    return cross2 <= ratio * ratio * longest2 * longest2;
}

/// Removes faces with the same vertex set as an earlier face. O(F) expected.
std::size_t remove_duplicates(std::vector<Triangle>& tris)
{
    auto sorted = [](Triangle t) {
        std::sort(t.begin(), t.end());
        return t;
    };
    auto hash = [](const Triangle& t) {
        std::uint64_t h = (std::uint64_t{t[0]} << 32 | t[1]) * 0x9E3779B97F4A7C15ull;
        h ^= (h >> 31) + std::uint64_t{t[2]} * 0xC2B2AE3D27D4EB4Full;
        return h ^ (h >> 29);
    };
    const std::size_t capacity = std::bit_ceil(std::max<std::size_t>(16, 2 * tris.size()));
    std::vector<std::uint32_t> slots(capacity, none);
    std::size_t kept = 0;
    for (std::size_t f = 0; f < tris.size(); ++f) {
        const Triangle key = sorted(tris[f]);
        std::size_t s = hash(key) & (capacity - 1);
        bool duplicate = false;
        while (slots[s] != none) {
            if (sorted(tris[slots[s]]) == key) {
                duplicate = true;
                break;
            }
            s = (s + 1) & (capacity - 1);
        }
        if (duplicate)
            continue;
        tris[kept] = tris[f];
        slots[s] = static_cast<std::uint32_t>(kept);
        ++kept;
    }
    const std::size_t removed = tris.size() - kept;
    tris.resize(kept);
    return removed;
}

/// Undirected edges grouped from the corners of all faces: bucketed by the
/// smaller vertex (a counting sort), then sorted by the larger within each
/// bucket, so faces appear in face order within an edge's group.
struct EdgeTable
{
    struct Use
    {
        std::uint32_t hi;
        std::uint32_t corner;
    };
    std::vector<Use> uses;                // grouped by edge
    std::vector<std::uint32_t> begin;     // edge e's uses are [begin[e], begin[e+1])
    std::vector<std::uint32_t> lo;        // smaller vertex of edge e

    EdgeTable(const std::vector<Triangle>& tris, std::size_t n_vertices)
    {
        const auto n_corners = static_cast<std::uint32_t>(3 * tris.size());
        std::vector<std::uint32_t> offset(n_vertices + 1, 0);
        auto ends = [&](std::uint32_t c) {
            const Triangle& t = tris[face_of(c)];
            const std::uint32_t a = t[c % 3], b = t[(c % 3 + 1) % 3];
            return std::pair{std::min(a, b), std::max(a, b)};
        };
        for (std::uint32_t c = 0; c < n_corners; ++c)
            ++offset[ends(c).first + 1];
        for (std::size_t v = 0; v < n_vertices; ++v)
            offset[v + 1] += offset[v];
        uses.resize(n_corners);
        {
            std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
            for (std::uint32_t c = 0; c < n_corners; ++c) {
                const auto [a, b] = ends(c);
                uses[fill[a]++] = {b, c};
            }
        }
        for (std::size_t v = 0; v < n_vertices; ++v) {
            // Buckets are small (about half the vertex degree): insertion sort,
            // which is stable, so face order is kept within an edge.
            const auto first = uses.begin() + offset[v], last = uses.begin() + offset[v + 1];
            if (last - first > 32) {
                std::sort(first, last, [](const Use& x, const Use& y) {
                    return x.hi != y.hi ? x.hi < y.hi : x.corner < y.corner;
                });
            } else {
                for (auto i = first; i != last; ++i)
                    for (auto j = i; j != first && (j - 1)->hi > j->hi; --j)
                        std::iter_swap(j - 1, j);
            }
            for (std::uint32_t i = offset[v]; i < offset[v + 1]; ++i)
                if (i == offset[v] || uses[i].hi != uses[i - 1].hi) {
                    begin.push_back(i);
                    lo.push_back(static_cast<std::uint32_t>(v));
                }
        }
        begin.push_back(n_corners);
    }

    std::size_t size() const { return lo.size(); }
};

/// True when corner c's edge runs from the smaller to the larger vertex.
bool runs_up(const std::vector<Triangle>& tris, std::uint32_t c)
{
    const Triangle& t = tris[face_of(c)];
    return t[c % 3] < t[(c % 3 + 1) % 3];
}

std::string edge_text(std::uint32_t a, std::uint32_t b)
{
    return "edge between vertices " + std::to_string(a) + " and " + std::to_string(b);
}

/// Step 2: keeps at most two faces per edge; returns the faces removed.
std::size_t fix_nonmanifold_edges(const std::vector<Triangle>& tris, const EdgeTable& edges,
                                  std::vector<std::uint8_t>& alive, RepairReport& report,
                                  const RepairOptions& options)
{
    std::size_t removed = 0;
    std::vector<std::uint32_t> live;
    for (std::size_t e = 0; e < edges.size(); ++e) {
        if (edges.begin[e + 1] - edges.begin[e] <= 2)
            continue;
        live.clear();
        for (std::uint32_t i = edges.begin[e]; i < edges.begin[e + 1]; ++i)
            if (alive[face_of(edges.uses[i].corner)])
                live.push_back(edges.uses[i].corner);
        if (live.size() <= 2)
            continue;
        if (!options.allow_nonmanifold_fix)
            throw InputError(options.file, "non-manifold " + edge_text(edges.lo[e], edges.uses[edges.begin[e]].hi) +
                                               " (" + std::to_string(live.size()) + " faces)");
        ++report.nonmanifold_edges;
        // Prefer a partner that already agrees in orientation with the first face.
        std::size_t partner = 1;
        for (std::size_t j = 1; j < live.size(); ++j)
            if (runs_up(tris, live[j]) != runs_up(tris, live[0])) {
                partner = j;
                break;
            }
        for (std::size_t j = 1; j < live.size(); ++j)
            if (j != partner) {
                alive[face_of(live[j])] = 0;
                ++removed;
            }
    }
    return removed;
}

/// The other live corner on each corner's edge, or `none` (boundary).
std::vector<std::uint32_t> find_mates(const EdgeTable& edges, const std::vector<std::uint8_t>& alive,
                                      std::size_t n_corners)
{
    std::vector<std::uint32_t> mate(n_corners, none);
    for (std::size_t e = 0; e < edges.size(); ++e) {
        std::uint32_t pair[2] = {none, none};
        int count = 0;
        for (std::uint32_t i = edges.begin[e]; i < edges.begin[e + 1]; ++i) {
            const std::uint32_t c = edges.uses[i].corner;
            if (alive[face_of(c)] && count++ < 2)
                pair[count - 1] = c;
        }
        if (count == 2) {
            mate[pair[0]] = pair[1];
            mate[pair[1]] = pair[0];
        }
    }
    return mate;
}

/// Step 3: breadth-first orientation per component; cuts conflicting edges.
std::vector<std::uint8_t> orient(const std::vector<Triangle>& tris, const std::vector<std::uint8_t>& alive,
                                 std::vector<std::uint32_t>& mate, RepairReport& report, const RepairOptions& options)
{
    const std::size_t n_faces = tris.size();
    std::vector<std::uint8_t> flip(n_faces, 0), visited(n_faces, 0);
    std::vector<std::uint32_t> queue;
    queue.reserve(n_faces);
    for (std::uint32_t seed = 0; seed < n_faces; ++seed) {
        if (!alive[seed] || visited[seed])
            continue;
        visited[seed] = 1;
        queue.clear();
        queue.push_back(seed);
        for (std::size_t head = 0; head < queue.size(); ++head) {
            const std::uint32_t f = queue[head];
            for (std::uint32_t c = 3 * f; c < 3 * f + 3; ++c) {
                const std::uint32_t m = mate[c];
                if (m == none)
                    continue;
                const std::uint32_t g = face_of(m);
                // Neighbours agree when they run along the shared edge in opposite directions.
                const auto want = static_cast<std::uint8_t>(flip[f] ^ (runs_up(tris, c) == runs_up(tris, m)));
                if (!visited[g]) {
                    visited[g] = 1;
                    flip[g] = want;
                    queue.push_back(g);
                } else if (flip[g] != want) {
                    const Triangle& t = tris[f];
                    if (!options.allow_nonmanifold_fix)
                        throw InputError(options.file, "non-orientable surface: inconsistent orientation at the " +
                                                           edge_text(std::min(t[c % 3], t[(c % 3 + 1) % 3]),
                                                                     std::max(t[c % 3], t[(c % 3 + 1) % 3])));
                    mate[c] = mate[m] = none; // cut: fans split at both ends in step 4
                    ++report.cut_edges;
                }
            }
        }
    }
    return flip;
}

/// Step 4: gives every fan but the first around each vertex its own copy.
void split_fans(std::vector<Triangle>& tris, std::vector<Eigen::Vector3f>& positions,
                const std::vector<std::uint8_t>& alive, const std::vector<std::uint32_t>& mate, RepairReport& report,
                const RepairOptions& options)
{
    const std::size_t n_vertices = positions.size();
    const auto n_corners = static_cast<std::uint32_t>(3 * tris.size());
    // Corners of live faces grouped by vertex (counting sort keeps face order).
    std::vector<std::uint32_t> offset(n_vertices + 1, 0), corners(n_corners);
    for (std::uint32_t c = 0; c < n_corners; ++c)
        if (alive[face_of(c)])
            ++offset[tris[face_of(c)][c % 3] + 1];
    for (std::size_t v = 0; v < n_vertices; ++v)
        offset[v + 1] += offset[v];
    {
        std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
        for (std::uint32_t c = 0; c < n_corners; ++c)
            if (alive[face_of(c)])
                corners[fill[tris[face_of(c)][c % 3]]++] = c;
    }

    std::vector<std::uint32_t> fan(n_corners, none), stack;
    for (std::uint32_t v = 0; v < n_vertices; ++v) {
        std::uint32_t n_fans = 0;
        for (std::uint32_t i = offset[v]; i < offset[v + 1]; ++i) {
            if (fan[corners[i]] != none)
                continue;
            const std::uint32_t label = n_fans++;
            fan[corners[i]] = label;
            stack.assign(1, corners[i]);
            while (!stack.empty()) {
                const std::uint32_t c = stack.back();
                stack.pop_back();
                // The two edges of c's face that meet at v: its own and the previous corner's.
                for (const std::uint32_t e : {c, prev_corner(c)}) {
                    const std::uint32_t m = mate[e];
                    if (m == none)
                        continue;
                    // The neighbour's corner at v is m itself or the one after it.
                    const std::uint32_t at_v = tris[face_of(m)][m % 3] == v ? m : next_corner(m);
                    if (fan[at_v] == none) {
                        fan[at_v] = label;
                        stack.push_back(at_v);
                    }
                }
            }
        }
        if (n_fans <= 1)
            continue;
        if (!options.allow_nonmanifold_fix)
            throw InputError(options.file, "non-manifold vertex " + std::to_string(v) + " (its faces form " +
                                               std::to_string(n_fans) + " separate fans)");
        // Fan 0 holds the lowest-numbered face and keeps v.
        const auto first_copy = static_cast<std::uint32_t>(positions.size());
        for (std::uint32_t k = 1; k < n_fans; ++k)
            positions.push_back(positions[v]);
        for (std::uint32_t i = offset[v]; i < offset[v + 1]; ++i) {
            const std::uint32_t c = corners[i];
            if (fan[c] > 0)
                tris[face_of(c)][c % 3] = first_copy + fan[c] - 1;
        }
        report.split_vertices += n_fans - 1;
    }
}

std::string count_text(std::size_t n, const char* singular, const char* plural)
{
    return std::to_string(n) + " " + (n == 1 ? singular : plural);
}

} // namespace

bool RepairReport::changed() const
{
    return degenerate_faces || duplicate_faces || nonmanifold_edges || nonmanifold_faces || flipped_faces ||
           cut_edges || split_vertices || unreferenced_vertices;
}

std::vector<std::string> RepairReport::warnings() const
{
    std::vector<std::string> w;
    if (degenerate_faces)
        w.push_back("removed " + count_text(degenerate_faces, "degenerate face", "degenerate faces") +
                    " (repeated vertex or zero area)");
    if (duplicate_faces)
        w.push_back("removed " + count_text(duplicate_faces, "duplicate face", "duplicate faces"));
    if (nonmanifold_edges)
        w.push_back("removed " + count_text(nonmanifold_faces, "face", "faces") + " at " +
                    count_text(nonmanifold_edges, "non-manifold edge", "non-manifold edges"));
    if (flipped_faces)
        w.push_back("flipped " + count_text(flipped_faces, "face", "faces") + " to make orientation consistent");
    if (cut_edges)
        w.push_back("cut " + count_text(cut_edges, "edge", "edges") + " to make a non-orientable surface orientable");
    if (split_vertices)
        w.push_back("added " + count_text(split_vertices, "vertex copy", "vertex copies") +
                    " to split non-manifold vertices");
    if (unreferenced_vertices)
        w.push_back("removed " + count_text(unreferenced_vertices, "unreferenced vertex", "unreferenced vertices"));
    return w;
}

RepairReport repair(IndexedMesh& mesh, const RepairOptions& options)
{
    const std::size_t n_vertices = mesh.positions.size();
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
        for (const std::uint32_t v : mesh.triangles[f])
            if (v >= n_vertices)
                throw InvalidArgument("repair: triangle " + std::to_string(f) + " references vertex " +
                                      std::to_string(v) + " but the mesh has " + std::to_string(n_vertices) +
                                      " vertices");
    if (mesh.triangles.size() > (none - 3) / 3)
        throw InvalidArgument("repair: too many triangles");

    RepairReport report;
    // Work on copies so that a refusal (InputError) leaves `mesh` unchanged.
    std::vector<Triangle> tris;
    tris.reserve(mesh.triangles.size());
    for (const Triangle& t : mesh.triangles) {
        if (is_degenerate(mesh, t, options.degenerate_area_ratio))
            ++report.degenerate_faces;
        else
            tris.push_back(t);
    }
    report.duplicate_faces = remove_duplicates(tris);

    std::vector<std::uint8_t> alive(tris.size(), 1);
    std::vector<std::uint32_t> mate;
    {
        const EdgeTable edges(tris, n_vertices);
        report.nonmanifold_faces = fix_nonmanifold_edges(tris, edges, alive, report, options);
        mate = find_mates(edges, alive, 3 * tris.size());
    }
    const std::vector<std::uint8_t> flip = orient(tris, alive, mate, report, options);
    std::vector<Eigen::Vector3f> positions = mesh.positions;
    split_fans(tris, positions, alive, mate, report, options);

    // Step 5: apply flips (keeping each face's first vertex), drop dead faces,
    // then unreferenced vertices, preserving order.
    std::size_t kept = 0;
    for (std::size_t f = 0; f < tris.size(); ++f) {
        if (!alive[f])
            continue;
        Triangle t = tris[f];
        if (flip[f]) {
            std::swap(t[1], t[2]);
            ++report.flipped_faces;
        }
        tris[kept++] = t;
    }
    tris.resize(kept);

    std::vector<std::uint32_t> remap(positions.size(), none);
    for (const Triangle& t : tris)
        for (const std::uint32_t v : t)
            remap[v] = 0;
    std::uint32_t next = 0;
    for (std::size_t v = 0; v < positions.size(); ++v)
        if (remap[v] != none) {
            positions[next] = positions[v];
            remap[v] = next++;
        }
    report.unreferenced_vertices = positions.size() - next;
    positions.resize(next);
    for (Triangle& t : tris)
        for (auto& v : t)
            v = remap[v];

    mesh.positions = std::move(positions);
    mesh.triangles = std::move(tris);
    return report;
}

} // namespace meshres
