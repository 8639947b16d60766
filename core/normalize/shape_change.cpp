// Copyright meshres developers. MIT licence.
// Shape-change bound and vertex placement for edge collapse.
// Implements Johnson & Hebert, "Control of Polygonal Mesh Resolution for 3-D
// Computer Vision", Graphical Models and Image Processing 60(4), 1998:
// EdgeStar/VertexStar (§2.1), the distance between meshes (§2.3, eqs. 2–3),
// the shape-preserving placement (§2.4, eq. 4) and boundary collapses (§2.7).
// The measure itself is made a rigorous upper bound; see shape_change.h.

#include "core/normalize/shape_change.h"

#include "core/geometry/closest_point.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace meshres {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Triangle (as indices into the scratch point arrays) of the old or new star.
struct StarTriangle
{
    int a, b, c;
};

// Upper bound on sup over the segment [p, q] of the distance to a triangle
// set. The distance to one fixed triangle is convex, so on a piece of the
// segment it is at most the larger endpoint value; the best triangle per
// piece gives a rigorous bound, refined by bisection until it is within a
// small fraction of the segment length of the endpoint values.
double segment_to_star_bound(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                             const std::vector<StarTriangle>& tris, const std::vector<Eigen::Vector3d>& pts,
                             int depth = 0)
{
    double best = kInf, dp = kInf, dq = kInf;
    for (const auto& t : tris)
    {
        if (t.a < 0)
            continue;
        const double a = point_triangle_distance_squared(p, pts[t.a], pts[t.b], pts[t.c]);
        const double b = point_triangle_distance_squared(q, pts[t.a], pts[t.b], pts[t.c]);
        best = std::min(best, std::max(a, b));
        dp = std::min(dp, a);
        dq = std::min(dq, b);
    }
    const double bound = std::sqrt(best);
    const double lower = std::sqrt(std::max(dp, dq));
    if (depth >= 6 || bound - lower <= 1e-3 * (q - p).norm())
        return bound;
    const Eigen::Vector3d m = 0.5 * (p + q);
    return std::max(segment_to_star_bound(p, m, tris, pts, depth + 1), segment_to_star_bound(m, q, tris, pts, depth + 1));
}

} // namespace

Eigen::Vector3d collapse_position(const SurfaceMesh& mesh, Halfedge h, CollapsePlacement placement)
{
    const Vertex v0 = mesh.from_vertex(h), v1 = mesh.to_vertex(h);
    const Eigen::Vector3d p0 = mesh.point(v0), p1 = mesh.point(v1);
    const Eigen::Vector3d vm = 0.5 * (p0 + p1);
    if (placement == CollapsePlacement::midpoint)
        return vm;

    // Equation (4): v = v_m − (1/N) Σ (n_i·v_m + d_i) n_i over the faces of
    // EdgeStar(e), i.e. every face around v0 or v1, each counted once.
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();
    int n = 0;
    auto add_face = [&](Face f) {
        Vertex v[3];
        mesh.face_vertices(f, v);
        const Eigen::Vector3d a = mesh.point(v[0]), b = mesh.point(v[1]), c = mesh.point(v[2]);
        Eigen::Vector3d nrm = (b - a).cross(c - a);
        const double len = nrm.norm();
        if (!(len > 0.0))
            return;
        nrm /= len;
        offset += nrm.dot(vm - a) * nrm;
        ++n;
    };
    const Face fh = mesh.face(h), fo = mesh.face(SurfaceMesh::opposite(h));
    mesh.for_each_outgoing(v0, [&](Halfedge hv) {
        if (mesh.face(hv).is_valid())
            add_face(mesh.face(hv));
    });
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        const Face f = mesh.face(hv);
        if (f.is_valid() && f != fh && f != fo)
            add_face(f);
    });
    if (n == 0)
        return vm;
    const Eigen::Vector3d v = vm - offset / n;
    // Fallback: a wildly off-edge result means the planes were inconsistent
    // (e.g. a near-degenerate star); the midpoint is always on the surface.
    if (!v.allFinite() || (v - vm).norm() > (p1 - p0).norm())
        return vm;
    return v;
}

CollapseCandidate evaluate_collapse(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                                    ShapeChangeScratch& s, const std::vector<Eigen::Vector3f>& reference_normals)
{
    CollapseCandidate out;
    const Halfedge h0 = SurfaceMesh::halfedge(e, 0);
    const Vertex va = mesh.from_vertex(h0), vb = mesh.to_vertex(h0);
    const bool ba = mesh.is_boundary(va), bb = mesh.is_boundary(vb);
    const bool boundary_edge = mesh.is_boundary(e);

    // Direction and placement (§2.7): a boundary vertex keeps its place on the
    // boundary curve; a boundary edge collapses to a point on itself.
    Halfedge h = h0;
    Eigen::Vector3d p;
    if (boundary_edge)
    {
        const Eigen::Vector3d q = collapse_position(mesh, h, rules.placement);
        const Eigen::Vector3d a = mesh.point(va), b = mesh.point(vb);
        double t = 0;
        p = closest_point_on_segment(q, a, b, t);
    }
    else if (ba && bb)
    {
        return out; // would pinch: is_collapse_ok refuses it anyway
    }
    else if (ba)
    {
        h = SurfaceMesh::opposite(h0);
        p = mesh.point(va);
    }
    else if (bb)
    {
        p = mesh.point(vb);
    }
    else
    {
        p = collapse_position(mesh, h, rules.placement);
    }
    out.halfedge = h;
    out.position = p.cast<float>();
    if (!mesh.is_collapse_ok(h))
        return out;
    out.refusal = CollapseRefusal::long_edge;

    const Vertex v0 = mesh.from_vertex(h), v1 = mesh.to_vertex(h);
    const Face fh = mesh.face(h), fo = mesh.face(SurfaceMesh::opposite(h));
    const Eigen::Vector3d pv = out.position.cast<double>(); // the position actually stored

    // Points: 0 = v0, 1 = v1, 2 = v (new), 3.. = ring vertices.
    s.ring.clear();
    s.old_faces.clear();
    s.pts.clear();
    s.pts.push_back(mesh.point(v0));
    s.pts.push_back(mesh.point(v1));
    s.pts.push_back(pv);
    // Local index of each ring vertex, found in O(1) through a stamp array
    // (splits can raise wing valences into the hundreds).
    if (s.stamp.size() < mesh.vertices_size())
        s.stamp.resize(mesh.vertices_size() + mesh.vertices_size() / 4, {0, 0});
    if (++s.generation == 0)
    {
        std::fill(s.stamp.begin(), s.stamp.end(), std::pair<std::uint32_t, std::uint32_t>{0, 0});
        s.generation = 1;
    }
    auto ring_index = [&](Vertex w) -> int {
        if (w == v0)
            return 0;
        if (w == v1)
            return 1;
        auto& st = s.stamp[w.idx];
        if (st.first == s.generation)
            return int(st.second);
        s.ring.push_back(w);
        s.pts.push_back(mesh.point(w));
        st = {s.generation, std::uint32_t(s.ring.size() + 2)};
        return int(s.ring.size()) + 2;
    };

    // Old star = faces around v0 or v1; new star = the same faces minus the
    // two that vanish, with v0 and v1 replaced by v.
    thread_local std::vector<StarTriangle> old_tris, new_tris;
    old_tris.clear();
    new_tris.clear();
    auto add_face = [&](Face f) {
        Vertex v[3];
        mesh.face_vertices(f, v);
        StarTriangle t{ring_index(v[0]), ring_index(v[1]), ring_index(v[2])};
        old_tris.push_back(t);
        s.old_faces.push_back(f);
        if (f == fh || f == fo)
        {
            new_tris.push_back({-1, -1, -1});
            return;
        }
        auto sub = [](int i) { return i <= 1 ? 2 : i; };
        new_tris.push_back({sub(t.a), sub(t.b), sub(t.c)});
    };
    mesh.for_each_outgoing(v0, [&](Halfedge hv) {
        if (mesh.face(hv).is_valid())
            add_face(mesh.face(hv));
    });
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        const Face f = mesh.face(hv);
        if (f.is_valid() && f != fh && f != fo)
            add_face(f);
    });

    // New spokes must not be too long (they would have to be split again).
    for (std::size_t i = 0; i < s.ring.size(); ++i)
        if ((s.pts[i + 3] - pv).norm() > rules.max_new_edge_length)
            return out;

    // Projection direction: area-weighted mean normal of the old star.
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double max_sq_len = 0;
    for (const auto& t : old_tris)
    {
        const Eigen::Vector3d &a = s.pts[t.a], &b = s.pts[t.b], &c = s.pts[t.c];
        n += (b - a).cross(c - a);
        max_sq_len = std::max({max_sq_len, (b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    }
    const double nlen = n.norm();
    out.refusal = CollapseRefusal::fold;
    if (!(nlen > 0.0))
        return out;
    n /= nlen;

    // Geometric validity of the new star: no degenerate face, no face whose
    // normal turns more than the limit, and both stars graphs over the plane.
    const double cos_limit = std::cos(rules.max_normal_change_deg * M_PI / 180.0);
    for (std::size_t i = 0; i < old_tris.size(); ++i)
    {
        const StarTriangle& to = old_tris[i];
        const Eigen::Vector3d no = (s.pts[to.b] - s.pts[to.a]).cross(s.pts[to.c] - s.pts[to.a]);
        if (!(no.dot(n) > 0.0))
            return out; // the old star folds over the projection plane
        const StarTriangle& tn = new_tris[i];
        if (tn.a < 0)
            continue;
        const Eigen::Vector3d nn = (s.pts[tn.b] - s.pts[tn.a]).cross(s.pts[tn.c] - s.pts[tn.a]);
        const double an = nn.norm();
        if (!(an > rules.min_relative_area * max_sq_len))
            return out.refusal = CollapseRefusal::degenerate, out;
        if (!(nn.dot(n) > 0.0))
            return out.refusal = CollapseRefusal::fold, out;
        if (nn.dot(no) < cos_limit * an * no.norm())
            return out.refusal = CollapseRefusal::normal_change, out;
        if (!reference_normals.empty() && !(nn.dot(reference_normals[s.old_faces[i].idx].cast<double>()) > 0.0))
            return out.refusal = CollapseRefusal::normal_change, out;
    }

    // 2-D coordinates in the plane and heights along n, relative to v1.
    Eigen::Vector3d e1 = n.unitOrthogonal();
    Eigen::Vector3d e2 = n.cross(e1);
    const Eigen::Vector3d origin = s.pts[1];
    s.uv.resize(s.pts.size());
    s.z.resize(s.pts.size());
    for (std::size_t i = 0; i < s.pts.size(); ++i)
    {
        const Eigen::Vector3d d = s.pts[i] - origin;
        s.uv[i] = {d.dot(e1), d.dot(e2)};
        s.z[i] = d.dot(n);
    }

    // Height of a triangle set at a 2-D point, or NaN if outside all of them.
    auto height_at = [&](const std::vector<StarTriangle>& tris, const Eigen::Vector2d& q) {
        for (const auto& t : tris)
        {
            if (t.a < 0)
                continue;
            const Eigen::Vector2d &a = s.uv[t.a], &b = s.uv[t.b], &c = s.uv[t.c];
            const double area = cross2(b - a, c - a);
            const double eps = -1e-12 * std::abs(area);
            const double wa = cross2(b - q, c - q), wb = cross2(c - q, a - q), wc = cross2(a - q, b - q);
            if (wa >= eps && wb >= eps && wc >= eps)
                return (wa * s.z[t.a] + wb * s.z[t.b] + wc * s.z[t.c]) / area;
        }
        return std::nan("");
    };
    auto exact_distance = [&](const std::vector<StarTriangle>& tris, const Eigen::Vector3d& q) {
        double best = kInf;
        for (const auto& t : tris)
            if (t.a >= 0)
                best = std::min(best, point_triangle_distance_squared(q, s.pts[t.a], s.pts[t.b], s.pts[t.c]));
        return std::sqrt(best);
    };
    auto gap_at_vertex = [&](int i, const std::vector<StarTriangle>& other) {
        const double zh = height_at(other, s.uv[i]);
        if (std::isnan(zh)) // outside the other star's domain: a boundary sliver
            return exact_distance(other, s.pts[i]);
        return std::abs(s.z[i] - zh);
    };

    double delta = std::max({gap_at_vertex(0, new_tris), gap_at_vertex(1, new_tris), gap_at_vertex(2, old_tris)});

    // Crossings of the moving old edges (from v0 or v1) with the new spokes.
    const int nring = int(s.ring.size());
    auto crossing_gap = [&](int a, int b) {
        const Eigen::Vector2d& pa = s.uv[a];
        const Eigen::Vector2d d1 = s.uv[b] - pa;
        const Eigen::Vector2d& pvv = s.uv[2];
        for (int r = 3; r < nring + 3; ++r)
        {
            if (r == b)
                continue;
            const Eigen::Vector2d d2 = s.uv[r] - pvv;
            const double den = cross2(d1, d2);
            if (std::abs(den) < 1e-300)
                continue;
            const Eigen::Vector2d w = pvv - pa;
            const double sa = cross2(w, d2) / den;
            const double tb = cross2(w, d1) / den;
            if (sa <= 0.0 || sa >= 1.0 || tb <= 0.0 || tb >= 1.0)
                continue;
            const double zo = s.z[a] + sa * (s.z[b] - s.z[a]);
            const double zn = s.z[2] + tb * (s.z[r] - s.z[2]);
            delta = std::max(delta, std::abs(zo - zn));
        }
    };
    crossing_gap(0, 1);
    mesh.for_each_outgoing(v0, [&](Halfedge hv) {
        if (mesh.to_vertex(hv) != v1)
            crossing_gap(0, ring_index(mesh.to_vertex(hv)));
    });
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        if (mesh.to_vertex(hv) != v0)
            crossing_gap(1, ring_index(mesh.to_vertex(hv)));
    });

    // Boundary collapse: the boundary chain pre-p-q-post becomes pre-v-post
    // and the projected domains differ by slivers between the two chains.
    // Bound both chains against the other star, segment by segment.
    if (boundary_edge)
    {
        Halfedge hb = SurfaceMesh::halfedge(e, 0);
        if (!mesh.is_boundary(hb))
            hb = SurfaceMesh::opposite(hb);
        const Eigen::Vector3d pre = mesh.point(mesh.from_vertex(mesh.prev(hb)));
        const Eigen::Vector3d post = mesh.point(mesh.to_vertex(mesh.next(hb)));
        const Eigen::Vector3d pp = mesh.point(mesh.from_vertex(hb)), pq = mesh.point(mesh.to_vertex(hb));
        delta = std::max({delta, segment_to_star_bound(pre, pv, old_tris, s.pts),
                          segment_to_star_bound(pv, post, old_tris, s.pts),
                          segment_to_star_bound(pre, pp, new_tris, s.pts),
                          segment_to_star_bound(pp, pq, new_tris, s.pts),
                          segment_to_star_bound(pq, post, new_tris, s.pts)});
    }

    out.shape_change = delta;
    out.ok = std::isfinite(delta);
    out.refusal = out.ok ? CollapseRefusal::none : CollapseRefusal::fold;
    return out;
}

} // namespace meshres
