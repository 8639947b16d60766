// Copyright meshres developers. MIT licence.
// Triangle angles via atan2(|cross|, dot), which stays accurate for angles
// near 0 and 180 degrees where acos of a normalized dot product does not
// (Kahan, "Miscalculating Area and Angles of a Needle-like Triangle", 2014).
#include "core/metrics/quality.h"

#include "core/error.h"
#include "core/metrics/check_indices.h"
#include "core/metrics/parallel_for.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace meshres {

namespace {

using detail::check_indices;

Eigen::Vector3d corner(const IndexedMesh& mesh, std::size_t f, int c)
{
    return mesh.positions[mesh.triangles[f][c]].cast<double>();
}

// Unnormalized face normal (length = twice the area).
Eigen::Vector3d face_normal(const IndexedMesh& mesh, std::size_t f)
{
    const Eigen::Vector3d a = corner(mesh, f, 0);
    return (corner(mesh, f, 1) - a).cross(corner(mesh, f, 2) - a);
}

} // namespace

QualityStats triangle_quality(const IndexedMesh& mesh, const QualityOptions& options)
{
    check_indices(mesh, "triangle_quality");
    constexpr double kDeg = 180.0 / std::numbers::pi;
    QualityStats s;
    s.faces = mesh.triangles.size();
    double lo = std::numeric_limits<double>::infinity(), hi = 0.0, sum_min = 0.0;
    std::size_t good = 0, small = 0;
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    {
        const Eigen::Vector3d a = corner(mesh, f, 0), b = corner(mesh, f, 1), c = corner(mesh, f, 2);
        const Eigen::Vector3d ab = b - a, bc = c - b, ca = a - c;
        const double twice_area = ab.cross(-ca).norm();
        const double longest2 = std::max({ab.squaredNorm(), bc.squaredNorm(), ca.squaredNorm()});
        if (!(twice_area > options.degenerate_relative_area * longest2))
        {
            ++s.degenerate_faces;
            continue;
        }
        // Same |cross| for all three corners keeps the angles summing to 180°.
        const double alpha = std::atan2(twice_area, -ca.dot(ab)) * kDeg;
        const double beta = std::atan2(twice_area, -ab.dot(bc)) * kDeg;
        const double gamma = std::atan2(twice_area, -bc.dot(ca)) * kDeg;
        const double mn = std::min({alpha, beta, gamma});
        const double mx = std::max({alpha, beta, gamma});
        lo = std::min(lo, mn);
        hi = std::max(hi, mx);
        sum_min += mn;
        ++good;
        if (mn < options.small_angle_deg)
            ++small;
    }
    if (good > 0)
    {
        s.min_angle_deg = lo;
        s.max_angle_deg = hi;
        s.mean_min_angle_deg = sum_min / static_cast<double>(good);
        s.small_angle_fraction = static_cast<double>(small) / static_cast<double>(good);
    }
    return s;
}

std::size_t count_flipped_faces(const IndexedMesh& result, const IndexedMesh& reference, const FlipOptions& options)
{
    check_indices(reference, "count_flipped_faces");
    const TriangleBvh bvh(reference);
    return count_flipped_faces(result, reference, bvh, options);
}

std::size_t count_flipped_faces(const IndexedMesh& result, const IndexedMesh& reference,
                                const TriangleBvh& reference_bvh, const FlipOptions& options)
{
    if (!(options.max_angle_deg >= 0.0 && options.max_angle_deg <= 180.0))
        throw InvalidArgument("count_flipped_faces: max_angle_deg must be in [0, 180], got " +
                              std::to_string(options.max_angle_deg));
    if (reference_bvh.n_faces() != reference.triangles.size())
        throw InvalidArgument("count_flipped_faces: the BVH was not built over the reference mesh");
    check_indices(result, "count_flipped_faces");
    check_indices(reference, "count_flipped_faces");
    const double cos_limit = std::cos(options.max_angle_deg * std::numbers::pi / 180.0);

    std::atomic<std::size_t> flipped{0};
    detail::parallel_chunks(result.triangles.size(), detail::resolve_threads(options.threads),
                            [&](std::size_t begin, std::size_t end, unsigned) {
                                std::size_t local = 0;
                                for (std::size_t f = begin; f < end; ++f)
                                {
                                    const Eigen::Vector3d n = face_normal(result, f);
                                    const double nn = n.norm();
                                    if (!(nn > 0.0))
                                        continue;
                                    const Eigen::Vector3d centroid =
                                        (corner(result, f, 0) + corner(result, f, 1) + corner(result, f, 2)) / 3.0;
                                    const BvhHit hit = reference_bvh.closest_point(centroid);
                                    if (!hit.found())
                                        continue;
                                    const Eigen::Vector3d m = face_normal(reference, hit.face);
                                    const double mm = m.norm();
                                    if (!(mm > 0.0))
                                        continue;
                                    if (n.dot(m) < cos_limit * nn * mm)
                                        ++local;
                                }
                                flipped += local;
                            });
    return flipped.load();
}

} // namespace meshres
