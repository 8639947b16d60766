// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Closest point on a segment and on a triangle, in double precision.
///
/// Implements the Voronoi-region method of Ericson, *Real-Time Collision
/// Detection* (2005), §5.1.5 "Closest point on triangle to point", with the
/// divisions guarded so that degenerate triangles (zero area, collinear or
/// coincident vertices) never produce NaN: the closest point of a degenerate
/// triangle is the closest point on its three edges, which is what we fall
/// back to. Header-only and inline because the BVH and the normalizer's
/// shape-change measure call it millions of times.

#include <Eigen/Core>

#include <algorithm>

namespace meshres {

/// Result of a closest-point query against one triangle (a, b, c).
struct TriangleClosestPoint
{
    Eigen::Vector3d point;       ///< closest point on the closed triangle
    Eigen::Vector3d barycentric; ///< weights of (a, b, c): >= 0, sum to 1, point = Σ w_i v_i
    double sq_distance;          ///< |p - point|², same length unit as the input, squared
};

/// Closest point to `p` on the closed segment [a, b]; `t` in [0, 1] gives
/// point = a + t (b - a). A zero-length segment yields t = 0 (the point a).
/// Never throws; NaN-free for finite input.
inline Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                const Eigen::Vector3d& b, double& t)
{
    const Eigen::Vector3d ab = b - a;
    const double len2 = ab.squaredNorm();
    // The select keeps the zero-length case branch-free and NaN-free.
    const double raw = (p - a).dot(ab) / (len2 > 0.0 ? len2 : 1.0);
    t = len2 > 0.0 ? std::clamp(raw, 0.0, 1.0) : 0.0;
    return a + t * ab;
}

/// Squared distance from `p` to the closed segment [a, b] (length unit squared).
/// Works for zero-length segments (distance to the point a). Never throws.
inline double point_segment_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                             const Eigen::Vector3d& b)
{
    double t;
    return (p - closest_point_on_segment(p, a, b, t)).squaredNorm();
}

namespace detail {

/// Cold path: closest point on the union of the three edges. Exact for
/// degenerate triangles, whose point set is the union of their edges.
inline TriangleClosestPoint closest_point_on_triangle_edges(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                            const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
    double t_ab, t_bc, t_ca;
    const Eigen::Vector3d q_ab = closest_point_on_segment(p, a, b, t_ab);
    const Eigen::Vector3d q_bc = closest_point_on_segment(p, b, c, t_bc);
    const Eigen::Vector3d q_ca = closest_point_on_segment(p, c, a, t_ca);
    const double d_ab = (p - q_ab).squaredNorm();
    const double d_bc = (p - q_bc).squaredNorm();
    const double d_ca = (p - q_ca).squaredNorm();
    if (d_ab <= d_bc && d_ab <= d_ca)
        return {q_ab, {1.0 - t_ab, t_ab, 0.0}, d_ab};
    if (d_bc <= d_ca)
        return {q_bc, {0.0, 1.0 - t_bc, t_bc}, d_bc};
    return {q_ca, {t_ca, 0.0, 1.0 - t_ca}, d_ca};
}

} // namespace detail

/// Closest point to `p` on the closed triangle (a, b, c), its barycentric
/// coordinates and the squared distance.
///
/// Exact up to floating-point rounding for every triangle, including
/// degenerate ones (zero area, collinear or coincident vertices), for which
/// the result is the closest point on the edges. A triangle is treated as
/// degenerate when |ab × ac|² <= 1e-14 |ab|² |ac|² (its angle at `a` is
/// within ~1e-7 rad of 0 or 180°); the error this introduces is bounded by
/// the triangle's width, ~1e-7 of its size. The barycentrics cost nothing
/// extra (they fall out of the region tests). Never throws; NaN-free for
/// finite input; independent of the triangle's orientation.
inline TriangleClosestPoint closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                                      const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
    const Eigen::Vector3d ab = b - a;
    const Eigen::Vector3d ac = c - a;

    // Vertex region A.
    const Eigen::Vector3d ap = p - a;
    const double d1 = ab.dot(ap);
    const double d2 = ac.dot(ap);
    if (d1 <= 0.0 && d2 <= 0.0)
        return {a, {1.0, 0.0, 0.0}, ap.squaredNorm()};

    // Vertex region B.
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp);
    const double d4 = ac.dot(bp);
    if (d3 >= 0.0 && d4 <= d3)
        return {b, {0.0, 1.0, 0.0}, bp.squaredNorm()};

    // Edge region AB. d1 - d3 = |ab|²: requiring it positive keeps a zero-length
    // edge (whose tests hold trivially, d1 = d3 = 0) from capturing the point.
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0)
    {
        const double v = d1 / (d1 - d3);
        const Eigen::Vector3d q = a + v * ab;
        return {q, {1.0 - v, v, 0.0}, (p - q).squaredNorm()};
    }

    // Vertex region C.
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp);
    const double d6 = ac.dot(cp);
    if (d6 >= 0.0 && d5 <= d6)
        return {c, {0.0, 0.0, 1.0}, cp.squaredNorm()};

    // Edge region AC. d2 - d6 = |ac|².
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0)
    {
        const double w = d2 / (d2 - d6);
        const Eigen::Vector3d q = a + w * ac;
        return {q, {1.0 - w, 0.0, w}, (p - q).squaredNorm()};
    }

    // Edge region BC. (d4 - d3) + (d5 - d6) = |bc|².
    const double va = d3 * d6 - d5 * d4;
    const double e_b = d4 - d3;
    const double e_c = d5 - d6;
    if (va <= 0.0 && e_b >= 0.0 && e_c >= 0.0 && e_b + e_c > 0.0)
    {
        const double w = e_b / (e_b + e_c);
        const Eigen::Vector3d q = b + w * (c - b);
        return {q, {0.0, 1.0 - w, w}, (p - q).squaredNorm()};
    }

    // Face region. va + vb + vc = |ab × ac|², which cancels catastrophically
    // for slivers; below the threshold the triangle is numerically a segment.
    // Degenerate edges rejected above also end up here, in the edge fallback.
    const double area2 = va + vb + vc;
    const double scale = ab.squaredNorm() * ac.squaredNorm();
    if (!(area2 > 1e-14 * scale))
        return detail::closest_point_on_triangle_edges(p, a, b, c);
    const double inv = 1.0 / area2;
    const double v = vb * inv;
    const double w = vc * inv;
    const Eigen::Vector3d q = a + v * ab + w * ac;
    return {q, {1.0 - v - w, v, w}, (p - q).squaredNorm()};
}

/// Convenience: squared distance from `p` to the closed triangle (a, b, c).
inline double point_triangle_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                              const Eigen::Vector3d& b, const Eigen::Vector3d& c)
{
    return closest_point_on_triangle(p, a, b, c).sq_distance;
}

} // namespace meshres
