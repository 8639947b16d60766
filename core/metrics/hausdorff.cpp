// Copyright meshres developers. MIT licence.
// Sampled Hausdorff distance in the manner of Metro (Cignoni et al. 1998):
// exact point-to-surface distances (Ericson §5.1.5 via TriangleBvh) at
// vertices, edge midpoints and stratified area samples (uniform points in a
// triangle by the square-root warp, Osada et al., "Shape Distributions",
// ACM TOG 21(4), 2002, §4.2), with splitmix64 (Steele, Lea & Flood, OOPSLA
// 2014) as a counter-based generator so results do not depend on threads.
#include "core/metrics/hausdorff.h"

#include "core/error.h"
#include "core/geometry/closest_point.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/check_indices.h"
#include "core/metrics/parallel_for.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace meshres {

namespace {

constexpr std::uint32_t kNoFace = BvhHit::kNoFace;

std::uint64_t splitmix64(std::uint64_t& state)
{
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

// A generator keyed by (seed, round, face): the samples of a face are the
// same whichever thread draws them.
class FaceRng
{
public:
    FaceRng(std::uint64_t seed, std::uint64_t round, std::uint64_t face) : state_(seed)
    {
        state_ ^= splitmix64(state_) + round;
        state_ ^= splitmix64(state_) + face;
        splitmix64(state_);
    }
    double uniform() { return static_cast<double>(splitmix64(state_) >> 11) * 0x1.0p-53; } // [0, 1)

private:
    std::uint64_t state_;
};

using detail::check_indices;

Eigen::Vector3d position(const IndexedMesh& mesh, std::uint32_t v) { return mesh.positions[v].cast<double>(); }

// Point-to-surface distance against Y, seeded with the face that was closest
// to the previous query: consecutive queries are usually near each other, so
// that face gives a tight bound and the BVH prunes almost everything.
class Target
{
public:
    Target(const IndexedMesh& mesh, const TriangleBvh& bvh) : mesh_(mesh), bvh_(bvh) {}

    double sq_distance(const Eigen::Vector3d& q, std::uint32_t& hint, Eigen::Vector3d& closest) const
    {
        if (hint != kNoFace)
        {
            const Triangle& t = mesh_.triangles[hint];
            const TriangleClosestPoint cp =
                closest_point_on_triangle(q, position(mesh_, t[0]), position(mesh_, t[1]), position(mesh_, t[2]));
            // Slightly inflated so the BVH re-finding the hint face itself is harmless.
            const BvhHit hit = bvh_.closest_point(q, cp.sq_distance * (1.0 + 1e-12));
            if (!hit.found() || !(hit.sq_distance < cp.sq_distance))
            {
                closest = cp.point;
                return cp.sq_distance;
            }
            hint = hit.face;
            closest = hit.point;
            return hit.sq_distance;
        }
        const BvhHit hit = bvh_.closest_point(q);
        hint = hit.face;
        closest = hit.point;
        return hit.sq_distance;
    }

private:
    const IndexedMesh& mesh_;
    const TriangleBvh& bvh_;
};

struct Farthest
{
    double sq = -1.0;
    Eigen::Vector3d where = Eigen::Vector3d::Zero();
    Eigen::Vector3d closest = Eigen::Vector3d::Zero();
    // For face samples: where to refine.
    std::uint32_t face = kNoFace;
    double s = 0.0, t = 0.0;      // point = a + s (b - a) + t (c - a)
    std::size_t face_samples = 0; // samples that face had in its round

    void merge(const Farthest& o)
    {
        if (o.sq > sq)
            *this = o;
    }
};

struct ChunkResult
{
    Farthest farthest;
    double weighted_sum = 0.0; // Σ area_f * mean distance on f (face rounds) or Σ d (points)
    std::size_t samples = 0;
};

// Per-thread results combined: the farthest point overall, summed weights and counts.
ChunkResult merge_chunks(const std::vector<ChunkResult>& parts)
{
    ChunkResult total;
    for (const ChunkResult& p : parts)
    {
        total.farthest.merge(p.farthest);
        total.weighted_sum += p.weighted_sum;
        total.samples += p.samples;
    }
    return total;
}

// Distances from a list of points (vertices or edge midpoints) of X.
template <class PointAt>
ChunkResult scan_points(std::size_t n, PointAt&& point_at, const Target& target, unsigned threads)
{
    std::vector<ChunkResult> parts(threads);
    detail::parallel_chunks(n, threads, [&](std::size_t begin, std::size_t end, unsigned chunk) {
        ChunkResult r;
        std::uint32_t hint = kNoFace;
        Eigen::Vector3d closest;
        for (std::size_t i = begin; i < end; ++i)
        {
            const Eigen::Vector3d q = point_at(i);
            const double sq = target.sq_distance(q, hint, closest);
            r.weighted_sum += std::sqrt(sq);
            if (sq > r.farthest.sq)
            {
                r.farthest.sq = sq;
                r.farthest.where = q;
                r.farthest.closest = closest;
            }
        }
        r.samples = end - begin;
        parts[chunk] = r;
    });
    return merge_chunks(parts);
}

// One round of `round_samples` stratified samples: face f gets
// 1 + floor((N - F) A_f / A + u_f) samples, u_f uniform, so each face has at
// least one and the expected total is N. Each face's mean distance is
// weighted by its area, which makes the round's estimate of the mean
// unbiased despite the extra sample per face.
ChunkResult sample_round(const IndexedMesh& from, const std::vector<double>& area, double total_area,
                         std::size_t round_samples, std::uint64_t seed, unsigned round, const Target& target,
                         unsigned threads)
{
    const std::size_t nf = from.triangles.size();
    const double extra = static_cast<double>(round_samples - std::min(round_samples, nf));
    std::vector<ChunkResult> parts(threads);
    detail::parallel_chunks(nf, threads, [&](std::size_t begin, std::size_t end, unsigned chunk) {
        ChunkResult r;
        std::uint32_t hint = kNoFace;
        Eigen::Vector3d closest;
        for (std::size_t f = begin; f < end; ++f)
        {
            FaceRng rng(seed, round, f);
            const double share = total_area > 0.0 ? area[f] / total_area : 1.0 / static_cast<double>(nf);
            const auto n = static_cast<std::size_t>(1.0 + std::floor(extra * share + rng.uniform()));
            const Triangle& tri = from.triangles[f];
            const Eigen::Vector3d a = position(from, tri[0]);
            const Eigen::Vector3d ab = position(from, tri[1]) - a;
            const Eigen::Vector3d ac = position(from, tri[2]) - a;
            double face_sum = 0.0;
            for (std::size_t k = 0; k < n; ++k)
            {
                // Square-root warp: uniform by area on the triangle.
                const double r1 = std::sqrt(rng.uniform());
                const double r2 = rng.uniform();
                const double s = r1 * (1.0 - r2), t = r1 * r2;
                const Eigen::Vector3d q = a + s * ab + t * ac;
                const double sq = target.sq_distance(q, hint, closest);
                face_sum += std::sqrt(sq);
                if (sq > r.farthest.sq)
                    r.farthest = {sq, q, closest, static_cast<std::uint32_t>(f), s, t, n};
            }
            r.weighted_sum += (total_area > 0.0 ? area[f] : 1.0) * face_sum / static_cast<double>(n);
            r.samples += n;
        }
        parts[chunk] = r;
    });
    return merge_chunks(parts);
}

// Compass search for a larger distance in the parameter triangle of the
// farthest sample's face (Kolda, Lewis & Torczon, SIAM Review 45(3), 2003).
// Only points of X are evaluated, so the maximum can only get closer to the
// true supremum. Returns the number of queries made.
std::size_t refine_farthest(const IndexedMesh& from, const Target& target, Farthest& best)
{
    if (best.face == kNoFace)
        return 0;
    const Triangle& tri = from.triangles[best.face];
    const Eigen::Vector3d a = position(from, tri[0]);
    const Eigen::Vector3d ab = position(from, tri[1]) - a;
    const Eigen::Vector3d ac = position(from, tri[2]) - a;
    // Six directions of the triangular lattice, which tiles the parameter triangle.
    constexpr double dirs[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, -1}, {-1, 1}};
    double step = 1.0 / std::sqrt(static_cast<double>(std::max<std::size_t>(best.face_samples, 1)));
    std::uint32_t hint = kNoFace;
    Eigen::Vector3d closest;
    std::size_t queries = 0;
    while (step > 1e-9 && queries < 4000)
    {
        bool moved = false;
        for (const auto& d : dirs)
        {
            double s = std::max(0.0, best.s + step * d[0]);
            double t = std::max(0.0, best.t + step * d[1]);
            if (s + t > 1.0) // project back onto the hypotenuse
            {
                const double excess = 0.5 * (s + t - 1.0);
                s = std::clamp(s - excess, 0.0, 1.0);
                t = 1.0 - s;
            }
            const Eigen::Vector3d q = a + s * ab + t * ac;
            const double sq = target.sq_distance(q, hint, closest);
            ++queries;
            if (sq > best.sq)
            {
                best.sq = sq;
                best.s = s;
                best.t = t;
                best.where = q;
                best.closest = closest;
                moved = true;
            }
        }
        if (!moved)
            step *= 0.5;
    }
    return queries;
}

} // namespace

DirectedHausdorff directed_hausdorff(const IndexedMesh& from, const IndexedMesh& to, const TriangleBvh& to_bvh,
                                     const HausdorffOptions& options)
{
    if (from.triangles.empty() || to.triangles.empty())
        throw InvalidArgument("hausdorff: both meshes need at least one face");
    if (to_bvh.n_faces() != to.triangles.size())
        throw InvalidArgument("hausdorff: the BVH was not built over the target mesh");
    if (!(options.tolerance >= 0.0))
        throw InvalidArgument("hausdorff: tolerance must be >= 0");
    check_indices(from, "hausdorff");
    check_indices(to, "hausdorff");

    const unsigned threads = detail::resolve_threads(options.threads);
    const Target target(to, to_bvh);
    DirectedHausdorff out;
    Farthest farthest;

    // Vertices referenced by faces: the maximum of a piecewise-linear offset is often at one.
    std::vector<std::uint32_t> vertices;
    {
        std::vector<std::uint8_t> used(from.positions.size(), 0);
        for (const Triangle& t : from.triangles)
            for (const std::uint32_t v : t)
                used[v] = 1;
        for (std::uint32_t v = 0; v < used.size(); ++v)
            if (used[v])
                vertices.push_back(v);
    }
    const ChunkResult at_vertices = scan_points(
        vertices.size(), [&](std::size_t i) -> Eigen::Vector3d { return position(from, vertices[i]); }, target, threads);
    farthest.merge(at_vertices.farthest);

    // Edge midpoints: boundary and crease edges are where sampling is thinnest.
    const auto edges = unique_edges(from);
    const ChunkResult at_midpoints = scan_points(
        edges.size(),
        [&](std::size_t e) -> Eigen::Vector3d { return 0.5 * (position(from, edges[e].first) + position(from, edges[e].second)); },
        target, threads);
    farthest.merge(at_midpoints.farthest);
    out.queries = at_vertices.samples + at_midpoints.samples;

    if (!options.sample_faces)
    {
        out.max = std::sqrt(std::max(0.0, farthest.sq));
        out.mean = (at_vertices.weighted_sum + at_midpoints.weighted_sum) / static_cast<double>(out.queries);
        out.where = farthest.where;
        out.closest = farthest.closest;
        return out;
    }

    const std::size_t nf = from.triangles.size();
    std::vector<double> area(nf);
    double total_area = 0.0;
    for (std::size_t f = 0; f < nf; ++f)
    {
        const Triangle& t = from.triangles[f];
        const Eigen::Vector3d a = position(from, t[0]);
        area[f] = 0.5 * (position(from, t[1]) - a).cross(position(from, t[2]) - a).norm();
        total_area += area[f];
    }

    const std::size_t cap = options.max_samples > 0 ? options.max_samples : std::max<std::size_t>(8 * nf, 1'000'000);
    Farthest farthest_sample; // best face sample, the one to refine
    double mean_numerator = 0.0;
    std::size_t taken = 0;
    for (unsigned round = 0;; ++round)
    {
        std::size_t want = round == 0 ? std::max(nf, options.min_samples) : std::min(taken, cap - std::min(cap, taken));
        if (round > 0 && want < nf) // cannot give every face a sample any more
            break;
        const ChunkResult r = sample_round(from, area, total_area, want, options.seed, round, target, threads);
        const double mean_round = r.weighted_sum / (total_area > 0.0 ? total_area : static_cast<double>(nf));
        mean_numerator += mean_round * static_cast<double>(r.samples);
        taken += r.samples;
        out.rounds = round + 1;
        farthest_sample.merge(r.farthest);

        const double before = std::sqrt(std::max(0.0, farthest.sq));
        farthest.merge(r.farthest);
        const double after = std::sqrt(std::max(0.0, farthest.sq));
        if (round > 0 && after - before <= options.tolerance * before)
            break;
        if (taken >= cap)
            break;
    }
    out.face_samples = taken;
    out.queries += taken;
    out.mean = mean_numerator / static_cast<double>(taken);

    if (options.refine)
    {
        out.queries += refine_farthest(from, target, farthest_sample);
        farthest.merge(farthest_sample);
    }
    out.max = std::sqrt(std::max(0.0, farthest.sq));
    out.where = farthest.where;
    out.closest = farthest.closest;
    return out;
}

HausdorffResult hausdorff(const IndexedMesh& a, const IndexedMesh& b, const HausdorffOptions& options)
{
    if (a.triangles.empty() || b.triangles.empty())
        throw InvalidArgument("hausdorff: both meshes need at least one face");
    const TriangleBvh bvh_a(a);
    const TriangleBvh bvh_b(b);
    HausdorffResult r;
    r.forward = directed_hausdorff(a, b, bvh_b, options);
    r.backward = directed_hausdorff(b, a, bvh_a, options);
    r.a_to_b = r.forward.max;
    r.b_to_a = r.backward.max;
    r.mean_a_to_b = r.forward.mean;
    r.mean_b_to_a = r.backward.mean;
    r.distance = std::max(r.a_to_b, r.b_to_a);
    r.where = r.a_to_b >= r.b_to_a ? r.forward.where : r.backward.where;
    r.samples = r.forward.queries + r.backward.queries;
    return r;
}

double bbox_diagonal(const IndexedMesh& mesh)
{
    check_indices(mesh, "bbox_diagonal");
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    const auto extend = [&](std::uint32_t v) {
        const Eigen::Vector3d p = position(mesh, v);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    };
    if (mesh.triangles.empty())
        for (std::uint32_t v = 0; v < mesh.positions.size(); ++v)
            extend(v);
    else
        for (const Triangle& t : mesh.triangles)
            for (const std::uint32_t v : t)
                extend(v);
    if (!(lo.x() <= hi.x()))
        return 0.0;
    return (hi - lo).norm();
}

} // namespace meshres
