// Copyright meshres developers. MIT licence.
// Length normalization: the priority-queue loop of Johnson & Hebert 1998,
// Figure 4, with the accumulated shape change of §2.5 kept per face as a
// rigorous bound (see normalizer.h) and lazy re-evaluation: an edge whose
// EdgeStar changed is marked stale, keeps an estimate of its key, and is
// measured again only when it reaches the top of the queue. The bound stays
// rigorous (nothing is applied unmeasured); the order is best-first up to
// the estimates.

#include "core/normalize/normalizer.h"

#include "core/error.h"
#include "core/geometry/float_store.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/edge_queue.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdio>
#include <utility>
#include <chrono>
#include <cmath>
#include <limits>

namespace meshres {

namespace {

// ln W of equation (6): kept in log form for the queue keys (EdgeKey::make).
double log_edge_length_weight(double length, double resolution, double spread)
{
    const double d = (length - resolution) / spread;
    return -d * d;
}

double surface_area(const SurfaceMesh& m)
{
    double area = 0;
    for (std::uint32_t f = 0; f < m.faces_size(); ++f)
        if (!m.is_deleted(Face(f)))
        {
            Vertex v[3];
            m.face_vertices(Face(f), v);
            area += 0.5 * (m.point(v[1]) - m.point(v[0])).cross(m.point(v[2]) - m.point(v[0])).norm();
        }
    return area;
}

// Faces of a surface of this area in equilateral triangles of side L0.
double faces_at_resolution(double area, double resolution)
{
    return area / (0.25 * std::sqrt(3.0) * resolution * resolution);
}

// float(x) rounded towards +inf, so that a stored bound never shrinks.
float round_up(double x)
{
    float f = stored_float(x); // this file is vectorized: see float_store.h
    if (double(f) < x)
        f = std::nextafter(f, std::numeric_limits<float>::infinity());
    return f;
}

class Normalizer
{
public:
    // `faces_at_l0`: the input's area in equilateral triangles of side L0
    // (normalize() measured it for its refinement check).
    Normalizer(SurfaceMesh& mesh, const NormalizeOptions& opt, double faces_at_l0)
        : m_(mesh), opt_(opt), edges_at_l0_(1.5 * faces_at_l0)
    {
        lmin_ = opt.resolution - 0.5 * opt.spread;
        lmax_ = opt.resolution + 0.5 * opt.spread;
        rules_ = opt.collapse;
        if (opt.collapse_keeps_edges_below_max)
            rules_.max_new_edge_length = std::min(rules_.max_new_edge_length, lmax_);
        feature_cos_ = std::cos(opt.feature_angle_deg * M_PI / 180.0);
        cap_ = opt.max_operations ? opt.max_operations : std::numeric_limits<std::size_t>::max();
    }

    NormalizeReport run()
    {
        const auto t0 = std::chrono::steady_clock::now();
        // Carried state (a hierarchy's previous level) or a fresh start.
        NormalizeState* carried = opt_.state;
        const bool resume = carried && carried->face_bound.size() == m_.faces_size() &&
                            carried->reference_normal.size() == m_.faces_size();
        if (resume)
        {
            face_bound_ = std::move(carried->face_bound);
            reference_normal_ = std::move(carried->reference_normal);
        }
        else
        {
            face_bound_.assign(m_.faces_size(), 0.0f);
            reference_normal_.assign(m_.faces_size(), Eigen::Vector3f::Zero());
        }
        for (std::uint32_t f = 0; f < m_.faces_size() && !resume; ++f)
        {
            if (m_.is_deleted(Face(f)))
                continue;
            Vertex v[3];
            m_.face_vertices(Face(f), v);
            const Eigen::Vector3d n = (m_.point(v[1]) - m_.point(v[0])).cross(m_.point(v[2]) - m_.point(v[0]));
            reference_normal_[f] = n.norm() > 0 ? stored_float(Eigen::Vector3d(n.normalized())) : Eigen::Vector3f::Zero();
        }
        grow_edges();
        heap_.reserve(m_.edges_size());
        // Initial keys use a cheap estimate of the collapse cost (the fold
        // across the edge) instead of measuring every edge up front: edges
        // consumed by their neighbours' collapses are then never measured.
        for (std::uint32_t e = 0; e < m_.edges_size(); ++e)
            if (!m_.is_deleted(Edge(e)))
            {
                cand_[e].shape_change = stored_float(fold_estimate(Edge(e)));
                update_edge(e);
            }

        for (unsigned round = 1;; ++round)
        {
            drain_queue();
            report_.rounds = round;
            if (round >= opt_.rounds || report_.operation_cap_reached)
                break;
            changed_.assign(m_.vertices_size(), 0);
            const std::size_t changed = flip_pass() + (opt_.relax ? relax_pass() : 0);
            if (changed == 0)
                break;
            // Flips and moves changed the stars of every edge incident to a
            // vertex of a changed face: requeue exactly those.
            for (std::uint32_t v = 0; v < changed_.size(); ++v)
                if (changed_[v])
                {
                    changed_[v] = 0;
                    m_.for_each_outgoing(Vertex(v), [&](Halfedge h) { update_edge(SurfaceMesh::edge(h).idx); });
                }
        }
        for (std::uint32_t f = 0; f < m_.faces_size(); ++f)
            if (!m_.is_deleted(Face(f)))
                report_.max_accumulated_shape_change =
                    std::max(report_.max_accumulated_shape_change, double(face_bound_[f]));
        if (carried)
        {
            carried->face_bound = std::move(face_bound_);
            carried->reference_normal = std::move(reference_normal_);
        }
        report_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return report_;
    }

private:
    double log_weight(double l) const { return log_edge_length_weight(l, opt_.resolution, opt_.spread); }

    // l·(1 − cos θ)/4 for the dihedral angle θ across e: zero when flat,
    // of the order of the sagitta a collapse would leave at a bend.
    double fold_estimate(Edge e) const
    {
        const Halfedge h = SurfaceMesh::halfedge(e, 0), o = SurfaceMesh::halfedge(e, 1);
        if (m_.is_boundary(h) || m_.is_boundary(o))
            return 0.0;
        const Eigen::Vector3d a = m_.point(m_.from_vertex(h)), b = m_.point(m_.to_vertex(h));
        const Eigen::Vector3d c = m_.point(m_.to_vertex(m_.next(h))), d = m_.point(m_.to_vertex(m_.next(o)));
        const Eigen::Vector3d n1 = (b - a).cross(c - a), n2 = (a - b).cross(d - b);
        const double den = n1.norm() * n2.norm();
        if (!(den > 0.0))
            return 0.0;
        return 0.25 * (b - a).norm() * (1.0 - n1.dot(n2) / den);
    }

    // Edges of the input's area in equilateral triangles of side L0 (3/2
    // per face), at most kMaxRefinement² times the edges there are now.
    std::size_t edges_at_resolution() const
    {
        return std::size_t(std::min(edges_at_l0_, kMaxRefinement * kMaxRefinement * double(m_.n_edges())));
    }

    double adjacent_bound(Edge e) const
    {
        double b = 0;
        for (unsigned i = 0; i < 2; ++i)
        {
            const Face f = m_.face(SurfaceMesh::halfedge(e, i));
            if (f.is_valid())
                b = std::max(b, double(face_bound_[f.idx]));
        }
        return b;
    }

    void grow_edges()
    {
        const std::size_t n = m_.edges_size();
        if (dirty_.size() < n)
        {
            if (dirty_.capacity() < n) // grow geometrically, not per split
            {
                dirty_.reserve(2 * n + 64);
                cand_.reserve(2 * n + 64);
            }
            dirty_.resize(n, 1);
            cand_.resize(n);
        }
    }

    // (Re)queues e for the operation its length calls for. A collapse
    // candidate is queued dirty, keyed by an estimate (below), not a lower
    // bound: the order is lazy, and drain_queue() measures at the top.
    void update_edge(std::uint32_t e)
    {
        const double l = m_.edge_length(Edge(e));
        if (l >= lmin_ && l <= lmax_)
        {
            heap_.remove(e);
            return;
        }
        double c = adjacent_bound(Edge(e));
        if (l < lmin_)
        {
            // Keyed by the last measured C (or C_MAX after a refusal) rather
            // than the lower bound: a star that changed usually costs about
            // what it did, and most edges are invalidated several times
            // before they reach the top, so each is measured once, there.
            dirty_[e] = 1;
            c = std::max(c + double(cand_[e].shape_change), double(cand_[e].total));
        }
        heap_.push_or_update(EdgeKey::make(log_weight(l), c, e));
    }

    // The star of e changed but not its length: its measure is stale.
    void invalidate_edge(std::uint32_t e)
    {
        if (heap_.contains(e))
            dirty_[e] = 1;
        else
            update_edge(e);
    }

    // After an operation centred on v: VertexStar(v)'s edges are re-keyed,
    // and every edge whose EdgeStar contains a changed face is invalidated.
    void touch_region(Vertex v)
    {
        m_.for_each_outgoing(v, [&](Halfedge h) {
            update_edge(SurfaceMesh::edge(h).idx);
            if (!m_.is_boundary(h))
                update_edge(SurfaceMesh::edge(m_.next(h)).idx);
        });
        m_.for_each_outgoing(v, [&](Halfedge h) {
            m_.for_each_outgoing(m_.to_vertex(h), [&](Halfedge hh) { invalidate_edge(SurfaceMesh::edge(hh).idx); });
        });
    }

    // The priority-queue loop of Figure 4, until the queue is empty.
    void drain_queue()
    {
        // Without a user cap, each drain may apply 8x the edges it starts
        // with or is expected to end with: far more than any real run needs,
        // but a hard stop should a pathological input make splits and
        // collapses cycle. (The starting edges alone stopped fandisk refined
        // to L0 = median/4 after 143,653 of the 190,528 splits it takes.)
        const std::size_t drain_cap = ops_ + 8 * std::max(m_.n_edges(), edges_at_resolution()) + 1024;
        while (!heap_.empty())
        {
            if (ops_ >= cap_ || ops_ >= drain_cap)
            {
                report_.operation_cap_reached = true;
                break;
            }
            const EdgeKey key = heap_.pop();
            const Edge e(key.edge);
            const double l = m_.edge_length(e);
            if (l >= lmin_ && l <= lmax_)
                continue;
            if (l > lmax_)
            {
                split(e);
                ++ops_;
            }
            else if (dirty_[e.idx] || !m_.is_collapse_ok(SurfaceMesh::halfedge(e, cand_[e.idx].direction)))
            {
                // Stale (or a wing's valence dropped without the star
                // changing): measure now. If the measured key is still
                // within the tolerance of the best queued key, apply at once.
                EdgeKey exact;
                if (!measure(e, l, exact))
                    continue;
                if (!heap_.empty() && !within_tolerance(exact, heap_.top()))
                {
                    heap_.push_or_update(exact);
                    continue;
                }
                collapse(e);
                ++ops_;
            }
            else
            {
                collapse(e);
                ++ops_;
            }
            if (opt_.progress && (ops_ & 0xffff) == 0)
                opt_.progress(ops_, heap_.size());
        }
    }

    // Flips towards shorter diagonals that do not worsen valences (interior
    // target 6, boundary 4), under the shape-change bound; a few sweeps over
    // all edges. Returns flips done.
    std::size_t flip_pass()
    {
        // Valences once per pass, kept up to date by each flip.
        valence_.assign(m_.vertices_size(), 0);
        for (std::uint32_t h = 0; h < m_.halfedges_size(); ++h)
            if (!m_.is_deleted(SurfaceMesh::edge(Halfedge(h))))
                ++valence_[m_.from_vertex(Halfedge(h)).idx];
        std::size_t total = 0;
        for (int sweep = 0; sweep < 4; ++sweep)
        {
            std::size_t flips = 0;
            for (std::uint32_t ei = 0; ei < m_.edges_size(); ++ei)
            {
                const Edge e(ei);
                if (m_.is_deleted(e) || m_.is_boundary(e) || ops_ >= cap_)
                    continue;
                const Halfedge h = SurfaceMesh::halfedge(e, 0), o = SurfaceMesh::halfedge(e, 1);
                const Vertex a = m_.from_vertex(h), b = m_.to_vertex(h);
                const Vertex c = m_.to_vertex(m_.next(h)), d = m_.to_vertex(m_.next(o));
                // Flip to the shorter diagonal when valences do not get worse:
                // measured better than pure valence optimisation, which
                // lengthens edges (cylinder iqr/median 0.273 against 0.413).
                const double l_old = (m_.point(a) - m_.point(b)).squaredNorm();
                const double l_new = (m_.point(c) - m_.point(d)).squaredNorm();
                if (!(l_new < l_old))
                    continue;
                auto dev = [&](Vertex v, int change) {
                    const int target = m_.is_boundary(v) ? 4 : 6;
                    const int x = int(valence_[v.idx]) + change - target;
                    return x * x;
                };
                const int before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
                const int after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
                if (after > before)
                    continue;
                if (is_feature(e))
                    continue;
                const FlipCandidate fc = evaluate_flip(m_, e, rules_, reference_normal_);
                if (!fc.ok)
                    continue;
                const Face fh = m_.face(h), fo = m_.face(o);
                const float bound = round_up(std::max(double(face_bound_[fh.idx]), double(face_bound_[fo.idx])) +
                                             fc.shape_change);
                if (!(double(bound) <= opt_.max_shape_change))
                    continue;
                const Eigen::Vector3f ref = (reference_normal_[fh.idx] + reference_normal_[fo.idx]).normalized();
                m_.flip(e);
                changed_[a.idx] = changed_[b.idx] = changed_[c.idx] = changed_[d.idx] = 1;
                --valence_[a.idx];
                --valence_[b.idx];
                ++valence_[c.idx];
                ++valence_[d.idx];
                face_bound_[fh.idx] = face_bound_[fo.idx] = bound;
                // Each new face overlaps both old ones: the mean stays within
                // 90° of both references whenever they are within 180°.
                reference_normal_[fh.idx] = reference_normal_[fo.idx] = ref.allFinite() ? ref : reference_normal_[fh.idx];
                report_.max_accumulated_shape_change = std::max(report_.max_accumulated_shape_change, double(bound));
                ++flips;
                ++ops_;
                if (opt_.observer)
                    opt_.observer->on_flip({e, a, b, c, d, fc.shape_change, bound});
            }
            total += flips;
            report_.flips += flips;
            if (flips == 0)
                break;
        }
        return total;
    }

    // A feature edge bends by more than the feature angle (dihedral angle
    // between its faces' normals).
    bool is_feature(Edge e) const
    {
        const Halfedge h = SurfaceMesh::halfedge(e, 0), o = SurfaceMesh::halfedge(e, 1);
        if (m_.is_boundary(h) || m_.is_boundary(o))
            return true;
        const Eigen::Vector3d a = m_.point(m_.from_vertex(h)), b = m_.point(m_.to_vertex(h));
        const Eigen::Vector3d c = m_.point(m_.to_vertex(m_.next(h))), d = m_.point(m_.to_vertex(m_.next(o)));
        const Eigen::Vector3d n1 = (b - a).cross(c - a), n2 = (a - b).cross(d - b);
        return n1.dot(n2) < feature_cos_ * n1.norm() * n2.norm();
    }
    bool on_feature(Vertex v) const
    {
        bool feature = false;
        m_.for_each_outgoing(v, [&](Halfedge h) { feature = feature || is_feature(SurfaceMesh::edge(h)); });
        return feature;
    }

    // Tangential relaxation: each interior vertex moves towards the centroid
    // of its ring within its tangent plane, as isotropic remeshing does
    // (Botsch & Kobbelt 2004), when the move stays under the bound.
    std::size_t relax_pass()
    {
        std::size_t moves = 0;
        for (std::uint32_t vi = 0; vi < m_.vertices_size(); ++vi)
        {
            const Vertex v(vi);
            if (m_.is_deleted(v) || m_.is_isolated(v) || m_.is_boundary(v) || ops_ >= cap_)
                continue;
            if (on_feature(v))
                continue; // creases and corners stay where they are
            const Eigen::Vector3d p = m_.point(v);
            Eigen::Vector3d centroid = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::Zero();
            int n = 0;
            double bound_before = 0;
            m_.for_each_outgoing(v, [&](Halfedge h) {
                const Eigen::Vector3d a = m_.point(m_.to_vertex(h)), b = m_.point(m_.to_vertex(m_.next(h)));
                centroid += a;
                normal += (a - p).cross(b - p);
                bound_before = std::max(bound_before, double(face_bound_[m_.face(h).idx]));
                ++n;
            });
            if (n == 0 || !(normal.norm() > 0.0))
                continue;
            normal.normalize();
            centroid /= n;
            const Eigen::Vector3d d = centroid - p;
            const Eigen::Vector3d target = p + d - d.dot(normal) * normal;
            const Eigen::Vector3f tf = stored_float(target);
            if (tf == m_.position(v))
                continue;
            const MoveCandidate mc = evaluate_move(m_, v, tf, rules_, scratch_, reference_normal_);
            if (!mc.ok)
                continue;
            const float bound = round_up(bound_before + mc.shape_change);
            if (!(double(bound) <= opt_.relax_budget * opt_.max_shape_change))
                continue;
            const Eigen::Vector3f old = m_.position(v);
            m_.set_position(v, tf);
            changed_[v.idx] = 1;
            m_.for_each_outgoing(v, [&](Halfedge h) { changed_[m_.to_vertex(h).idx] = 1; });
            m_.for_each_outgoing(v, [&](Halfedge h) { face_bound_[m_.face(h).idx] = bound; });
            report_.max_accumulated_shape_change = std::max(report_.max_accumulated_shape_change, double(bound));
            ++moves;
            ++ops_;
            if (opt_.observer)
                opt_.observer->on_move({v, old, tf, mc.shape_change, bound});
        }
        report_.moves += moves;
        return moves;
    }

    bool within_tolerance(const EdgeKey& k, const EdgeKey& top) const
    {
        return k < top || k.product() <= top.product() + opt_.order_tolerance * opt_.max_shape_change;
    }

    // Measures the collapse of e; false when refused. Fills its exact key.
    bool measure(Edge e, double l, EdgeKey& key)
    {
        ++report_.evaluations;
        const CollapseCandidate c = evaluate_collapse(m_, e, rules_, scratch_, reference_normal_);
        dirty_[e.idx] = 0;
        // A refused collapse is keyed by C_MAX until its star changes.
        auto refuse = [&](int reason) {
            cand_[e.idx].total = stored_float(opt_.max_shape_change);
            ++report_.refused_collapses;
            ++report_.refused_by_reason[reason];
            return false;
        };
        if (!c.ok)
            return refuse(static_cast<int>(c.refusal));
        double star_bound = 0;
        const Vertex v0 = m_.from_vertex(c.halfedge), v1 = m_.to_vertex(c.halfedge);
        for (const Vertex v : {v0, v1})
            m_.for_each_outgoing(v, [&](Halfedge h) {
                if (m_.face(h).is_valid())
                    star_bound = std::max(star_bound, double(face_bound_[m_.face(h).idx]));
            });
        const float total = round_up(star_bound + c.shape_change);
        if (!(double(total) <= opt_.max_shape_change))
            return refuse(0); // over C_MAX
        cand_[e.idx] = {c.position, total, stored_float(c.shape_change), std::uint8_t(c.halfedge.idx & 1u)};
        key = EdgeKey::make(log_weight(l), total, e.idx);
        return true;
    }

    void split(Edge e)
    {
        const Halfedge h = SurfaceMesh::halfedge(e, 0), o = SurfaceMesh::halfedge(e, 1);
        SplitEvent ev;
        ev.edge = e;
        ev.from = m_.from_vertex(h);
        ev.to = m_.to_vertex(h);
        const Face fh = m_.face(h), fo = m_.face(o);
        ev.wing_left = fh.is_valid() ? m_.to_vertex(m_.next(h)) : Vertex();
        ev.wing_right = fo.is_valid() ? m_.to_vertex(m_.next(o)) : Vertex();
        const Eigen::Vector3d midpoint = 0.5 * (m_.point(ev.from) + m_.point(ev.to));
        ev.position = stored_float(midpoint);
        // The paper's split changes no shape (§2.4), but the midpoint is
        // stored as float32: the new faces lie within that rounding of the
        // old ones (each point moves by at most the vertex's offset), which
        // far from the origin is not negligible (a DEM at 4e6 m: 0.09 m per
        // split chain, measured).
        const double rounding = (ev.position.cast<double>() - midpoint).norm();

        const Halfedge t = m_.split(e, ev.position);
        ev.new_vertex = m_.from_vertex(t);
        face_bound_.resize(m_.faces_size(), 0.0f);
        reference_normal_.resize(m_.faces_size(), Eigen::Vector3f::Zero());
        for (const auto& [parent, child] : {std::pair{fh, m_.face(t)}, std::pair{fo, m_.face(SurfaceMesh::opposite(t))}})
        {
            if (!parent.is_valid())
                continue;
            if (rounding > 0)
            {
                face_bound_[parent.idx] = round_up(double(face_bound_[parent.idx]) + rounding);
                report_.max_accumulated_shape_change =
                    std::max(report_.max_accumulated_shape_change, double(face_bound_[parent.idx]));
            }
            face_bound_[child.idx] = face_bound_[parent.idx];
            reference_normal_[child.idx] = reference_normal_[parent.idx];
        }
        grow_edges();
        ++report_.splits;
        touch_region(ev.new_vertex);
        if (opt_.observer)
            opt_.observer->on_split(ev);
    }

    void collapse(Edge e)
    {
        const Candidate& c = cand_[e.idx];
        const Halfedge h = SurfaceMesh::halfedge(e, c.direction);
        const Halfedge o = SurfaceMesh::opposite(h);
        CollapseEvent ev;
        ev.halfedge = h;
        ev.removed = m_.from_vertex(h);
        ev.kept = m_.to_vertex(h);
        ev.wing_left = m_.is_boundary(h) ? Vertex() : m_.to_vertex(m_.next(h));
        ev.wing_right = m_.is_boundary(o) ? Vertex() : m_.to_vertex(m_.next(o));
        ev.removed_position = m_.position(ev.removed);
        ev.kept_position = m_.position(ev.kept);
        ev.new_position = c.position;
        ev.shape_change = c.shape_change;
        ev.accumulated_shape_change = c.total;

        // Edges about to disappear leave the queue first.
        heap_.remove(e.idx);
        if (!m_.is_boundary(h))
            heap_.remove(SurfaceMesh::edge(m_.prev(h)).idx);
        if (!m_.is_boundary(o))
            heap_.remove(SurfaceMesh::edge(m_.next(o)).idx);

        m_.collapse(h);
        m_.set_position(ev.kept, c.position);
        m_.for_each_outgoing(ev.kept, [&](Halfedge hv) {
            if (m_.face(hv).is_valid())
                face_bound_[m_.face(hv).idx] = c.total;
        });
        report_.max_accumulated_shape_change = std::max(report_.max_accumulated_shape_change, double(c.total));
        ++report_.collapses;
        touch_region(ev.kept);
        if (opt_.observer)
            opt_.observer->on_collapse(ev);
    }

    // 24 bytes per edge: this array is the normalizer's largest.
    struct Candidate
    {
        Eigen::Vector3f position;
        float total = 0;          // C = max b over EdgeStar + D, rounded up
        float shape_change = 0;   // D alone (an estimate until measured)
        std::uint8_t direction = 0; // which halfedge of the edge collapses
    };

    SurfaceMesh& m_;
    const NormalizeOptions& opt_;
    CollapseRules rules_;
    double lmin_ = 0, lmax_ = 0;
    double edges_at_l0_ = 0; // see edges_at_resolution()
    std::size_t cap_ = 0;
    std::size_t ops_ = 0;
    double feature_cos_ = 0;
    std::vector<std::uint32_t> valence_; // scratch of flip_pass
    std::vector<std::uint8_t> changed_;  // vertices of faces changed by flips and moves this round
    std::vector<float> face_bound_; // accumulated shape change b(f), rounded up
    std::vector<Eigen::Vector3f> reference_normal_; // normal of the input face each face descends from
    std::vector<std::uint8_t> dirty_;
    std::vector<Candidate> cand_;
    IndexedEdgeHeap<> heap_;
    ShapeChangeScratch scratch_;
    NormalizeReport report_;
};

} // namespace

NormalizeReport normalize(SurfaceMesh& mesh, const NormalizeOptions& options)
{
    if (!(options.resolution > 0) || !std::isfinite(options.resolution))
        throw InvalidArgument("resolution (L0) must be positive and finite");
    if (!(options.spread > 0) || !std::isfinite(options.spread))
        throw InvalidArgument("spread (LD) must be positive and finite");
    if (!(options.spread < 2 * options.resolution))
        throw InvalidArgument("spread (LD) must be below twice the resolution (L0): else L_MIN = L0 - LD/2 <= 0 "
                              "and no edge is short enough to collapse");
    if (!(options.max_shape_change >= 0))
        throw InvalidArgument("max shape change (C_MAX) must be >= 0");
    // Above 1, relaxation moves could take a face's bound past C_MAX.
    if (!(options.relax_budget >= 0 && options.relax_budget <= 1))
        throw InvalidArgument("relax_budget must be within [0, 1]");
    if (!(options.order_tolerance >= 0) || !std::isfinite(options.order_tolerance))
        throw InvalidArgument("order_tolerance must be non-negative and finite");
    // A triangle's smallest angle is at most 60 degrees.
    if (!(options.collapse.hybrid_min_angle_deg >= 0 && options.collapse.hybrid_min_angle_deg <= 60))
        throw InvalidArgument("hybrid placement's angle must be within [0, 60] degrees");
    // A target far below the mesh's resolution splits the same fans over and
    // over: valences grow without bound, each operation costs its valence,
    // and the run takes hours before the operation cap (measured: fandisk at
    // L0 = 1e-9 had not ended after 60 s; camel at 0.01x took 105 s and 3.7
    // GB). The median from a sample of edges, enough for a factor of 16.
    {
        std::vector<double> sample;
        const std::size_t stride = std::max<std::size_t>(1, mesh.edges_size() / 4096);
        for (std::size_t e = 0; e < mesh.edges_size(); e += stride)
            if (!mesh.is_deleted(Edge(std::uint32_t(e))))
                sample.push_back(mesh.edge_length(Edge(std::uint32_t(e))));
        if (!sample.empty())
        {
            std::nth_element(sample.begin(), sample.begin() + std::ptrdiff_t(sample.size() / 2), sample.end());
            const double median = sample[sample.size() / 2];
            if (options.resolution * kMaxRefinement < median)
            {
                char why[256];
                std::snprintf(why, sizeof why,
                              "resolution (L0) %g is more than %g times below the mesh's median edge length %g "
                              "(over %g times the faces): refine in steps",
                              options.resolution, kMaxRefinement, median, kMaxRefinement * kMaxRefinement);
                throw InvalidArgument(why);
            }
        }
    }
    // The median can hide most of the area: a few large faces among many
    // small ones would be split into far more faces than it says.
    const double faces_at_l0 = faces_at_resolution(surface_area(mesh), options.resolution);
    if (faces_at_l0 > kMaxRefinement * kMaxRefinement * double(std::max<std::size_t>(1, mesh.n_faces())))
    {
        char why[256];
        std::snprintf(why, sizeof why,
                      "resolution (L0) %g would make about %.3g faces of the mesh's area (over %g times its "
                      "%zu faces): refine in steps",
                      options.resolution, faces_at_l0, kMaxRefinement * kMaxRefinement, mesh.n_faces());
        throw InvalidArgument(why);
    }
    Normalizer n(mesh, options, faces_at_l0);
    return n.run();
}

double edge_length_weight(double length, double resolution, double spread)
{
    return std::exp(log_edge_length_weight(length, resolution, spread));
}

NormalizeOptions relative_normalize_options(const IndexedMesh& input, double resolution_factor,
                                            double diagonal_fraction)
{
    NormalizeOptions o;
    o.resolution = resolution_factor * edge_length_stats(input).median;
    o.spread = 0.5 * o.resolution;
    o.max_shape_change = diagonal_fraction * bbox_diagonal(input);
    return o;
}

} // namespace meshres
