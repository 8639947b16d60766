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

CollapseCandidate evaluate_collapse(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                                    ShapeChangeScratch& s, const std::vector<Eigen::Vector3f>& reference_normals)
{
    CollapseCandidate out;
    const Halfedge h0 = SurfaceMesh::halfedge(e, 0);
    const Vertex va = mesh.from_vertex(h0), vb = mesh.to_vertex(h0);
    const bool ba = mesh.is_boundary(va), bb = mesh.is_boundary(vb);
    const bool boundary_edge = mesh.is_boundary(e);
    if (ba && bb && !boundary_edge)
        return out; // would pinch the surface at a vertex

    // Direction (§2.7): an interior vertex collapses into a boundary one.
    const Halfedge h = (ba && !boundary_edge) ? SurfaceMesh::opposite(h0) : h0;
    out.halfedge = h;
    const Halfedge o = SurfaceMesh::opposite(h);
    const Vertex v0 = mesh.from_vertex(h), v1 = mesh.to_vertex(h);
    const Face fh = mesh.face(h), fo = mesh.face(o);
    const Vertex vl = fh.is_valid() ? mesh.to_vertex(mesh.next(h)) : Vertex();
    const Vertex vr = fo.is_valid() ? mesh.to_vertex(mesh.next(o)) : Vertex();

    // Topology, as SurfaceMesh::is_collapse_ok, with the link condition
    // checked through the stamp array in O(valence) instead of O(valence²).
    if (vl == vr)
        return out;
    for (const Halfedge side : {h, o})
    {
        if (mesh.is_boundary(side))
            continue;
        const Halfedge s1 = mesh.next(side), s2 = mesh.next(s1);
        if (mesh.is_boundary(SurfaceMesh::opposite(s1)) && mesh.is_boundary(SurfaceMesh::opposite(s2)))
            return out;
        const Vertex w = mesh.to_vertex(s1);
        if (!mesh.is_boundary(w) && mesh.valence(w) <= 3)
            return out;
    }

    // Local index of each star vertex through a stamp array (splits can
    // raise wing valences into the hundreds). Points: 0 = v0, 1 = v1,
    // 2 = v (new), 3.. = ring vertices.
    if (s.stamp.size() < mesh.vertices_size())
        s.stamp.resize(mesh.vertices_size() + mesh.vertices_size() / 4, {0, 0});
    if (++s.generation == 0)
    {
        std::fill(s.stamp.begin(), s.stamp.end(), std::pair<std::uint32_t, std::uint32_t>{0, 0});
        s.generation = 1;
    }
    s.ring.clear();
    s.old_faces.clear();
    s.pts.clear();
    s.pts.push_back(mesh.point(v0));
    s.pts.push_back(mesh.point(v1));
    s.pts.push_back(Eigen::Vector3d::Zero()); // set once the position is known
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
    // Link condition: the neighbours of v0 are numbered first; a neighbour
    // of v1 that already has a number, other than the wings, is common.
    mesh.for_each_outgoing(v0, [&](Halfedge hv) { ring_index(mesh.to_vertex(hv)); });
    const std::size_t v0_ring = s.ring.size();
    bool link_ok = true;
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        const Vertex w = mesh.to_vertex(hv);
        if (w == v0 || w == vl || w == vr)
            return;
        const std::size_t before = s.ring.size();
        ring_index(w);
        if (s.ring.size() == before && link_ok)
            link_ok = false;
    });
    (void)v0_ring;
    if (!link_ok)
        return out;

    // Old star = faces around v0 or v1; new star = the same faces minus the
    // two that vanish, with v0 and v1 replaced by v. Face (x, a, b) is read
    // from its halfedge x->a without a face lookup.
    thread_local std::vector<StarTriangle> old_tris, new_tris;
    thread_local std::vector<Eigen::Vector3d> old_normals;
    old_tris.clear();
    new_tris.clear();
    old_normals.clear();
    auto add_face = [&](Halfedge hv, int center) {
        const int a = ring_index(mesh.to_vertex(hv));
        const int b = ring_index(mesh.to_vertex(mesh.next(hv)));
        const StarTriangle t{center, a, b};
        old_tris.push_back(t);
        old_normals.push_back((s.pts[a] - s.pts[center]).cross(s.pts[b] - s.pts[center]));
        const Face f = mesh.face(hv);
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
        if (!mesh.is_boundary(hv))
            add_face(hv, 0);
    });
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        const Face f = mesh.face(hv);
        if (f.is_valid() && f != fh && f != fo)
            add_face(hv, 1);
    });

    // Placement. Equation (4): v = v_m − (1/N) Σ (n_i·v_m + d_i) n_i over
    // the EdgeStar planes; the midpoint when no plane is usable or the
    // result strays more than an edge length. Boundary rules as above.
    const Eigen::Vector3d p0 = s.pts[0], p1 = s.pts[1];
    const Eigen::Vector3d vm = 0.5 * (p0 + p1);
    Eigen::Vector3d p = vm;
    if (!boundary_edge && (ba || bb))
    {
        p = p1; // the boundary vertex stays where it is
    }
    else if (rules.placement == CollapsePlacement::plane_projection)
    {
        Eigen::Vector3d offset = Eigen::Vector3d::Zero();
        int n_planes = 0;
        for (std::size_t i = 0; i < old_tris.size(); ++i)
        {
            const double len = old_normals[i].norm();
            if (!(len > 0.0))
                continue;
            const Eigen::Vector3d nrm = old_normals[i] / len;
            offset += nrm.dot(vm - s.pts[old_tris[i].a]) * nrm;
            ++n_planes;
        }
        if (n_planes > 0)
        {
            const Eigen::Vector3d q = vm - offset / n_planes;
            if (q.allFinite() && (q - vm).norm() <= (p1 - p0).norm())
                p = q;
        }
        if (boundary_edge)
        {
            double t = 0;
            p = closest_point_on_segment(p, p0, p1, t); // stay on the boundary curve
        }
    }
    out.position = p.cast<float>();
    const Eigen::Vector3d pv = out.position.cast<double>(); // the position actually stored
    s.pts[2] = pv;
    out.refusal = CollapseRefusal::long_edge;

    // New spokes must not be too long (they would have to be split again).
    for (std::size_t i = 0; i < s.ring.size(); ++i)
        if ((s.pts[i + 3] - pv).norm() > rules.max_new_edge_length)
            return out;

    // Projection direction: area-weighted mean normal of the old star.
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double max_sq_len = 0;
    for (std::size_t i = 0; i < old_tris.size(); ++i)
    {
        const StarTriangle& t = old_tris[i];
        n += old_normals[i];
        max_sq_len = std::max({max_sq_len, (s.pts[t.b] - s.pts[t.a]).squaredNorm(),
                               (s.pts[t.c] - s.pts[t.b]).squaredNorm(), (s.pts[t.a] - s.pts[t.c]).squaredNorm()});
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
        const Eigen::Vector3d& no = old_normals[i];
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
