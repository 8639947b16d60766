// Copyright meshres developers. MIT licence.
// Shape-change bound and vertex placement for edge collapse.
// Implements Johnson & Hebert, "Control of Polygonal Mesh Resolution for 3-D
// Computer Vision", Graphical Models and Image Processing 60(4), 1998:
// EdgeStar/VertexStar (§2.1), the distance between meshes (§2.3, eqs. 2–3),
// the shape-preserving placement (§2.4, eq. 4) and boundary collapses (§2.7).
// The measure itself is made a rigorous upper bound; see shape_change.h.

#include "core/normalize/shape_change.h"

#include "core/geometry/closest_point.h"
#include "core/geometry/float_store.h"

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

// One overlay point's gap as a function of the offset t of the new vertex
// along the projection direction: |a + b·t|.
struct GapTerm
{
    double a, b;
};

// Starts a star in the scratch buffers: points 0 and 1 are the moving old
// vertices, 2 the new position, 3.. the ring, numbered on first sight.
void begin_star(ShapeChangeScratch& s, const SurfaceMesh& mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1)
{
    // The stamp array gives O(1) local indices: splits can raise wing
    // valences into the hundreds.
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
    s.pts.push_back(p0);
    s.pts.push_back(p1);
    s.pts.push_back(Eigen::Vector3d::Zero());
}

// Local index of ring vertex w (>= 3), adding it on first sight.
int star_index(ShapeChangeScratch& s, const SurfaceMesh& mesh, Vertex w)
{
    auto& st = s.stamp[w.idx];
    if (st.first == s.generation)
        return int(st.second);
    s.ring.push_back(w);
    s.pts.push_back(mesh.point(w));
    st = {s.generation, std::uint32_t(s.ring.size() + 2)};
    return int(s.ring.size()) + 2;
}

// The vertical-overlay bound shared by collapses and vertex moves (see
// shape_change.h). Points: 0 (and 1 when n_old_movers == 2) move away, 2 is
// the new position, 3.. are the fixed ring. Returns +inf, with the reason,
// when a star is not a graph over the mean plane or the new star breaks a
// rule.
double star_overlay_bound(ShapeChangeScratch& s, const std::vector<StarTriangle>& old_tris,
                          const std::vector<StarTriangle>& new_tris, const std::vector<Eigen::Vector3d>& old_normals,
                          const std::vector<std::pair<int, int>>& old_moving_edges, int n_old_movers,
                          const CollapseRules& rules, const std::vector<Eigen::Vector3f>& reference_normals,
                          CollapseRefusal& why, std::vector<GapTerm>* terms = nullptr,
                          Eigen::Vector3d* normal_out = nullptr)
{
    if (terms)
        terms->clear();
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
    why = CollapseRefusal::fold;
    if (!(nlen > 0.0))
        return kInf;
    n /= nlen;

    // Geometric validity of the new star: no degenerate face, no face whose
    // normal turns more than the limit, and both stars graphs over the plane.
    const double cos_limit = std::cos(rules.max_normal_change_deg * M_PI / 180.0);
    for (std::size_t i = 0; i < old_tris.size(); ++i)
    {
        const Eigen::Vector3d& no = old_normals[i];
        if (!(no.dot(n) > 0.0))
            return kInf; // the old star folds over the projection plane
        const StarTriangle& tn = new_tris[i];
        if (tn.a < 0)
            continue;
        const Eigen::Vector3d nn = (s.pts[tn.b] - s.pts[tn.a]).cross(s.pts[tn.c] - s.pts[tn.a]);
        const double an = nn.norm();
        if (!(an > rules.min_relative_area * max_sq_len))
            return why = CollapseRefusal::degenerate, kInf;
        if (!(nn.dot(n) > 0.0))
            return why = CollapseRefusal::fold, kInf;
        if (nn.dot(no) < cos_limit * an * no.norm())
            return why = CollapseRefusal::normal_change, kInf;
        if (!reference_normals.empty() && !(nn.dot(reference_normals[s.old_faces[i].idx].cast<double>()) > 0.0))
            return why = CollapseRefusal::normal_change, kInf;
    }

    // 2-D coordinates in the plane and heights along n, relative to point 1.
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

    if (normal_out)
        *normal_out = n;
    // Height of a triangle set at a 2-D point, or NaN if outside all of them;
    // `w2` receives the weight of point 2 there.
    auto height_at = [&](const std::vector<StarTriangle>& tris, const Eigen::Vector2d& q, double& w2) {
        for (const auto& t : tris)
        {
            if (t.a < 0)
                continue;
            const Eigen::Vector2d &a = s.uv[t.a], &b = s.uv[t.b], &c = s.uv[t.c];
            const double area = cross2(b - a, c - a);
            const double eps = -1e-12 * std::abs(area);
            const double wa = cross2(b - q, c - q), wb = cross2(c - q, a - q), wc = cross2(a - q, b - q);
            if (wa >= eps && wb >= eps && wc >= eps)
            {
                w2 = ((t.a == 2 ? wa : 0.0) + (t.b == 2 ? wb : 0.0) + (t.c == 2 ? wc : 0.0)) / area;
                return (wa * s.z[t.a] + wb * s.z[t.b] + wc * s.z[t.c]) / area;
            }
        }
        return std::nan("");
    };
    bool offset_ok = true;
    auto exact_distance = [&](const std::vector<StarTriangle>& tris, const Eigen::Vector3d& q) {
        double best = kInf;
        for (const auto& t : tris)
            if (t.a >= 0)
                best = std::min(best, point_triangle_distance_squared(q, s.pts[t.a], s.pts[t.b], s.pts[t.c]));
        return std::sqrt(best);
    };
    auto gap_at_vertex = [&](int i, const std::vector<StarTriangle>& other) {
        double w2 = 0;
        const double zh = height_at(other, s.uv[i], w2);
        if (std::isnan(zh)) // outside the other star's domain: a boundary sliver
        {
            offset_ok = false;
            return exact_distance(other, s.pts[i]);
        }
        if (terms) // point 2 moves the new surface (i = 0, 1) or the point itself (i = 2)
            terms->push_back(i == 2 ? GapTerm{s.z[i] - zh, 1.0} : GapTerm{s.z[i] - zh, -w2});
        return std::abs(s.z[i] - zh);
    };

    double delta = std::max(gap_at_vertex(0, new_tris), gap_at_vertex(2, old_tris));
    if (n_old_movers > 1)
        delta = std::max(delta, gap_at_vertex(1, new_tris));

    // Crossings of the moving old edges with the new spokes (from point 2).
    // side[x + nring*k] = which side of spoke k point x lies on: a segment
    // can only cross spoke k when its endpoints lie on opposite sides, which
    // rejects most of the pairs with one multiply-subtract each.
    const int nring = int(s.ring.size());
    const int npts = int(s.pts.size());
    thread_local std::vector<double> side;
    side.resize(std::size_t(npts) * nring);
    const Eigen::Vector2d& pvv = s.uv[2];
    for (int k = 0; k < nring; ++k)
    {
        const Eigen::Vector2d d2 = s.uv[k + 3] - pvv;
        for (int x = 0; x < npts; ++x)
            side[std::size_t(x) * nring + k] = cross2(d2, s.uv[x] - pvv);
    }
    auto crossing_gap = [&](int a, int b) {
        const Eigen::Vector2d& pa = s.uv[a];
        const Eigen::Vector2d d1 = s.uv[b] - pa;
        const double* sa_side = &side[std::size_t(a) * nring];
        const double* sb_side = &side[std::size_t(b) * nring];
        for (int k = 0; k < nring; ++k)
        {
            const int r = k + 3;
            if (r == b || !(sa_side[k] * sb_side[k] < 0.0))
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
            if (terms)
                terms->push_back({zo - zn, -(1.0 - tb)});
        }
    };
    for (const auto& [a, b] : old_moving_edges)
        crossing_gap(a, b);
    if (terms && !offset_ok)
        terms->clear(); // slivers are measured in 3-D: no linear model
    why = CollapseRefusal::none;
    return delta;
}

} // namespace

namespace {

// The cosine of the smallest angle of a star's triangles: the largest cosine
// of their angles; 1 for a triangle with a side of zero length. Entries of
// -1 (the two faces a collapse removes) are skipped.
double largest_cosine_of(const std::vector<StarTriangle>& tris, const std::vector<Eigen::Vector3d>& pts)
{
    double largest = -1.0;
    for (const StarTriangle& t : tris)
    {
        if (t.a < 0)
            continue;
        const Eigen::Vector3d* q[3] = {&pts[std::size_t(t.a)], &pts[std::size_t(t.b)], &pts[std::size_t(t.c)]};
        for (int i = 0; i < 3; ++i)
        {
            const Eigen::Vector3d a = *q[(i + 1) % 3] - *q[i], b = *q[(i + 2) % 3] - *q[i];
            const double lengths = a.norm() * b.norm();
            largest = std::max(largest, lengths > 0.0 ? a.dot(b) / lengths : 1.0);
        }
    }
    return largest;
}

/// evaluate_collapse() in one direction: h's from_vertex is removed. With
/// `largest_cosine`, an accepted collapse also gives the largest cosine of
/// the angles of its new faces (largest_cosine_of), which hybrid placement
/// compares.
CollapseCandidate evaluate_directed_collapse(const SurfaceMesh& mesh, Halfedge h, const CollapseRules& rules,
                                             ShapeChangeScratch& s,
                                             const std::vector<Eigen::Vector3f>& reference_normals,
                                             double* largest_cosine = nullptr)
{
    CollapseCandidate out;
    const Edge e = SurfaceMesh::edge(h);
    const bool ba = mesh.is_boundary(mesh.from_vertex(h)), bb = mesh.is_boundary(mesh.to_vertex(h));
    const bool boundary_edge = mesh.is_boundary(e);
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
        if (!mesh.is_boundary(w) && mesh.valence_at_most(w, 3))
            return out;
    }

    // Points: 0 = v0, 1 = v1, 2 = v (new, set once the position is known),
    // 3.. = ring vertices.
    begin_star(s, mesh, mesh.point(v0), mesh.point(v1));
    auto ring_index = [&](Vertex w) -> int {
        if (w == v0)
            return 0;
        if (w == v1)
            return 1;
        return star_index(s, mesh, w);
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
    if ((!boundary_edge && (ba || bb)) || rules.placement == CollapsePlacement::endpoint)
    {
        p = p1; // the boundary vertex (or, a half-edge collapse, the kept one) stays where it is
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
    out.position = stored_float(p); // this file is vectorized: see float_store.h
    const Eigen::Vector3d pv = out.position.cast<double>(); // the position actually stored
    s.pts[2] = pv;
    out.refusal = CollapseRefusal::long_edge;

    // New spokes must not be too long (they would have to be split again).
    for (std::size_t i = 0; i < s.ring.size(); ++i)
        if ((s.pts[i + 3] - pv).norm() > rules.max_new_edge_length)
            return out;

    // Moving old edges: v0–v1 and every spoke of v0 and v1.
    thread_local std::vector<std::pair<int, int>> moving;
    moving.clear();
    moving.emplace_back(0, 1);
    mesh.for_each_outgoing(v0, [&](Halfedge hv) {
        if (mesh.to_vertex(hv) != v1)
            moving.emplace_back(0, ring_index(mesh.to_vertex(hv)));
    });
    mesh.for_each_outgoing(v1, [&](Halfedge hv) {
        if (mesh.to_vertex(hv) != v0)
            moving.emplace_back(1, ring_index(mesh.to_vertex(hv)));
    });
    thread_local std::vector<GapTerm> terms;
    Eigen::Vector3d proj_n;
    const bool interior = !ba && !bb;
    const bool optimise = interior && rules.placement == CollapsePlacement::plane_projection && rules.optimize_height;
    double delta = star_overlay_bound(s, old_tris, new_tris, old_normals, moving, 2, rules, reference_normals,
                                      out.refusal, optimise ? &terms : nullptr, &proj_n);
    if (!std::isfinite(delta))
        return out;
    if (optimise && !terms.empty())
    {
        // Every overlay gap is |a + b t| for an offset t of v along the
        // projection direction (the overlay itself does not change), so the
        // bound is convex in t: minimise it by ternary search, then measure
        // again at the rounded position and keep it only if it is better.
        auto bound_at = [&](double t) {
            double m = 0;
            for (const auto& g : terms)
                m = std::max(m, std::abs(g.a + g.b * t));
            return m;
        };
        const double span = (p1 - p0).norm();
        double lo = -span, hi = span;
        for (int it = 0; it < 60; ++it)
        {
            const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
            if (bound_at(m1) <= bound_at(m2))
                hi = m2;
            else
                lo = m1;
        }
        const double t = 0.5 * (lo + hi);
        if (bound_at(t) < 0.999 * delta)
        {
            const Eigen::Vector3f moved = stored_float(pv + t * proj_n);
            bool spokes_ok = true;
            for (std::size_t i = 0; i < s.ring.size(); ++i)
                spokes_ok &= (s.pts[i + 3] - moved.cast<double>()).norm() <= rules.max_new_edge_length;
            if (spokes_ok)
            {
                s.pts[2] = moved.cast<double>();
                CollapseRefusal why2;
                const double d2 = star_overlay_bound(s, old_tris, new_tris, old_normals, moving, 2, rules,
                                                     reference_normals, why2);
                if (d2 < delta)
                {
                    delta = d2;
                    out.position = moved;
                }
                else
                {
                    s.pts[2] = pv;
                }
            }
        }
    }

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
    if (out.ok && largest_cosine)
        *largest_cosine = largest_cosine_of(new_tris, s.pts); // s.pts[2] is the stored position
    return out;
}

// CollapsePlacement::hybrid: the half-edge collapse (of the two, the one with
// the lower shape change bound) whose new faces keep their smallest angle at
// least min(rules.hybrid_min_angle_deg, that of equation (4)'s new faces),
// else equation (4). Equation (4) is evaluated only when neither half-edge
// collapse clears the angle by itself. Angles compare as cosines.
CollapseCandidate evaluate_hybrid_collapse(const SurfaceMesh& mesh, Halfedge h0, const CollapseRules& rules,
                                           ShapeChangeScratch& s, const std::vector<Eigen::Vector3f>& reference_normals)
{
    CollapseRules half = rules;
    half.placement = CollapsePlacement::endpoint;
    double cosine[2] = {2.0, 2.0}; // stays 2 for a refused collapse
    const CollapseCandidate kept[2] = {
        evaluate_directed_collapse(mesh, h0, half, s, reference_normals, &cosine[0]),
        evaluate_directed_collapse(mesh, SurfaceMesh::opposite(h0), half, s, reference_normals, &cosine[1])};
    // The half-edge collapse with the lower bound among those whose largest
    // cosine is at most `limit` (ties: the first, so the result is deterministic).
    auto best_within = [&](double limit) {
        int best = -1;
        for (int i = 0; i < 2; ++i)
            if (kept[i].ok && cosine[i] <= limit && (best < 0 || kept[i].shape_change < kept[best].shape_change))
                best = i;
        return best;
    };
    if (const int i = best_within(std::cos(rules.hybrid_min_angle_deg * M_PI / 180.0)); i >= 0)
        return kept[i];
    CollapseRules plane = rules;
    plane.placement = CollapsePlacement::plane_projection;
    double eq4_cosine = 2.0;
    CollapseCandidate eq4 = evaluate_directed_collapse(mesh, h0, plane, s, reference_normals, &eq4_cosine);
    if (const int i = best_within(eq4_cosine); i >= 0)
        return kept[i];
    return eq4;
}

} // namespace

CollapseCandidate evaluate_collapse(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                                    ShapeChangeScratch& s, const std::vector<Eigen::Vector3f>& reference_normals)
{
    const Halfedge h0 = SurfaceMesh::halfedge(e, 0);
    const bool ba = mesh.is_boundary(mesh.from_vertex(h0)), bb = mesh.is_boundary(mesh.to_vertex(h0));
    const bool boundary_edge = mesh.is_boundary(e);
    if (ba && bb && !boundary_edge)
        return CollapseCandidate{}; // would pinch the surface at a vertex
    // Direction (§2.7): an interior vertex collapses into a boundary one.
    if (ba != bb && !boundary_edge)
        return evaluate_directed_collapse(mesh, ba ? SurfaceMesh::opposite(h0) : h0, rules, s, reference_normals);
    if (rules.placement == CollapsePlacement::hybrid)
        return evaluate_hybrid_collapse(mesh, h0, rules, s, reference_normals);
    CollapseCandidate out = evaluate_directed_collapse(mesh, h0, rules, s, reference_normals);
    if (rules.placement != CollapsePlacement::endpoint)
        return out;
    // A half-edge collapse may keep either endpoint: keep the one that
    // changes the shape less (ties: the first, so the result is deterministic).
    CollapseCandidate other = evaluate_directed_collapse(mesh, SurfaceMesh::opposite(h0), rules, s, reference_normals);
    if (other.ok && (!out.ok || other.shape_change < out.shape_change))
        return other;
    if (out.ok)
        return out;
    // Neither endpoint will do because a spoke would be too long (the vertex
    // moves a whole edge length): equation (4), which moves it half. Other
    // refusals stand (measured: falling back for them too costs bytes and
    // does not move level 0's median).
    if (out.refusal != CollapseRefusal::long_edge && other.refusal != CollapseRefusal::long_edge)
        return out;
    CollapseRules plane = rules;
    plane.placement = CollapsePlacement::plane_projection;
    return evaluate_directed_collapse(mesh, h0, plane, s, reference_normals);
}

FlipCandidate evaluate_flip(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                            const std::vector<Eigen::Vector3f>& reference_normals)
{
    FlipCandidate out;
    if (!mesh.is_flip_ok(e))
        return out;
    const Halfedge h = SurfaceMesh::halfedge(e, 0), o = SurfaceMesh::halfedge(e, 1);
    const Eigen::Vector3d a = mesh.point(mesh.from_vertex(h)), b = mesh.point(mesh.to_vertex(h));
    const Eigen::Vector3d c = mesh.point(mesh.to_vertex(mesh.next(h))), d = mesh.point(mesh.to_vertex(mesh.next(o)));
    const Eigen::Vector3d t1 = (b - a).cross(c - a), t2 = (a - b).cross(d - b); // old (a,b,c), (b,a,d)
    const Eigen::Vector3d n1 = (d - a).cross(c - a), n2 = (b - d).cross(c - d); // new (a,d,c), (d,b,c)
    Eigen::Vector3d n = t1 + t2;
    const double nlen = n.norm();
    if (!(nlen > 0.0))
        return out;
    n /= nlen;
    const double max_sq = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (d - a).squaredNorm(),
                                    (c - b).squaredNorm(), (d - b).squaredNorm(), (d - c).squaredNorm()});
    const double cos_limit = std::cos(rules.max_normal_change_deg * M_PI / 180.0);
    for (const Eigen::Vector3d* t : {&t1, &t2})
        if (!(t->dot(n) > 0.0))
            return out;
    const Face fh = mesh.face(h), fo = mesh.face(o);
    for (const Eigen::Vector3d* nn : {&n1, &n2})
    {
        const double an = nn->norm();
        if (!(an > rules.min_relative_area * max_sq) || !(nn->dot(n) > 0.0))
            return out;
        for (const Eigen::Vector3d* t : {&t1, &t2})
            if (nn->dot(*t) < cos_limit * an * t->norm())
                return out;
        if (!reference_normals.empty() && (!(nn->dot(reference_normals[fh.idx].cast<double>()) > 0.0) ||
                                           !(nn->dot(reference_normals[fo.idx].cast<double>()) > 0.0)))
            return out;
    }
    // Both pairs are graphs over the plane and the quad is convex there, so
    // the diagonals cross; the vertical gap is linear on each of the four
    // overlay cells and zero at the quad's corners.
    const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    auto uv = [&](const Eigen::Vector3d& p) { return Eigen::Vector2d((p - a).dot(e1), (p - a).dot(e2)); };
    const Eigen::Vector2d pa = uv(a), pb = uv(b), pc = uv(c), pd = uv(d);
    const Eigen::Vector2d d1 = pb - pa, d2 = pd - pc;
    const double den = cross2(d1, d2);
    if (!(std::abs(den) > 0.0))
        return out;
    const Eigen::Vector2d w = pc - pa;
    const double sa = cross2(w, d2) / den, tc = cross2(w, d1) / den;
    if (!(sa > 0.0 && sa < 1.0 && tc > 0.0 && tc < 1.0))
        return out;
    const Eigen::Vector3d on_ab = a + sa * (b - a), on_cd = c + tc * (d - c);
    out.shape_change = std::abs((on_ab - on_cd).dot(n));
    out.ok = std::isfinite(out.shape_change);
    return out;
}

MoveCandidate evaluate_move(const SurfaceMesh& mesh, Vertex v, const Eigen::Vector3f& target,
                            const CollapseRules& rules, ShapeChangeScratch& s,
                            const std::vector<Eigen::Vector3f>& reference_normals)
{
    MoveCandidate out;
    if (mesh.is_isolated(v) || mesh.is_boundary(v))
        return out; // boundary vertices stay on the boundary curve
    const Eigen::Vector3d p = mesh.point(v), q = target.cast<double>();
    begin_star(s, mesh, p, p);
    s.pts[2] = q;
    thread_local std::vector<StarTriangle> old_tris, new_tris;
    thread_local std::vector<Eigen::Vector3d> old_normals;
    thread_local std::vector<std::pair<int, int>> moving;
    old_tris.clear();
    new_tris.clear();
    old_normals.clear();
    moving.clear();
    bool too_long = false;
    mesh.for_each_outgoing(v, [&](Halfedge hv) {
        const int a = star_index(s, mesh, mesh.to_vertex(hv));
        const int b = star_index(s, mesh, mesh.to_vertex(mesh.next(hv)));
        old_tris.push_back({0, a, b});
        new_tris.push_back({2, a, b});
        old_normals.push_back((s.pts[a] - p).cross(s.pts[b] - p));
        s.old_faces.push_back(mesh.face(hv));
        moving.emplace_back(0, a);
        too_long |= (s.pts[a] - q).norm() > rules.max_new_edge_length;
    });
    if (too_long)
        return out;
    CollapseRefusal why;
    out.shape_change = star_overlay_bound(s, old_tris, new_tris, old_normals, moving, 1, rules, reference_normals, why);
    out.ok = std::isfinite(out.shape_change);
    return out;
}

} // namespace meshres
