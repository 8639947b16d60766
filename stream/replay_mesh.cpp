// Copyright meshres developers. MIT licence.
// The reader's mesh: record operations, their inverses and the position
// predictors. Everything here is a function of the connectivity, the vertex
// numbers and the stored positions only (never of halfedge handles, which
// differ after an undo and redo), so writer and reader agree.

#include "stream/replay_mesh.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace meshres::stream::detail {

namespace {

std::uint32_t float_bits(float f)
{
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

float bits_float(std::uint32_t u)
{
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

// One edge (p, q) of Newell's formula: the area vector of a polygon is the
// sum over its edges. Integer arithmetic is exact and the same everywhere;
// the sums wrap (unsigned) rather than overflow, which only a crafted ring
// of millions of entries could make them do. Coordinates are below 2^30, so
// each product is below 2^62.
void newell_edge(std::uint64_t normal[3], const std::array<std::int32_t, 3>& p, const std::array<std::int32_t, 3>& q)
{
    normal[0] += std::uint64_t((std::int64_t(p[1]) - q[1]) * (std::int64_t(p[2]) + q[2]));
    normal[1] += std::uint64_t((std::int64_t(p[2]) - q[2]) * (std::int64_t(p[0]) + q[0]));
    normal[2] += std::uint64_t((std::int64_t(p[0]) - q[0]) * (std::int64_t(p[1]) + q[1]));
}

// Entries ring() copies to rotate a ring to its start (rings are rarely longer).
constexpr std::size_t kRotateCopy = 16;
// A valence-6 ring in prefetch_ring_step() calls: its first halfedge, then a
// step per neighbour; a longer ring is left for ring() to fetch.
constexpr int kPrefetchSteps = 8;
static_assert(std::is_trivially_copyable_v<Halfedge>, "ring() copies halfedges with memcpy");

// The two axes other than each axis, in increasing order.
constexpr int kOtherAxes[3][2] = {{1, 2}, {0, 2}, {0, 1}};

// std::floor, as an integer, inline (baseline x86-64 has no rounding
// instruction, so std::floor is a library call). \pre |x| < 2^62.
std::int64_t floor_to_int(double x)
{
    const std::int64_t t = std::int64_t(x); // truncates towards zero
    return double(t) > x ? t - 1 : t;
}

} // namespace

VertexPos storable_position(const Quantization& q, const Eigen::Vector3f& p)
{
    VertexPos r;
    if (q.enabled())
    {
        r.q = q.to_grid(p);
        r.p = q.to_position(r.q);
    }
    else
        r.p = p;
    return r;
}

void position_residuals(const Quantization& q, const VertexPos& actual, const VertexPos& predicted,
                        std::uint64_t out[3])
{
    for (int k = 0; k < 3; ++k)
        out[k] = q.enabled() ? zigzag(actual.q[k] - predicted.q[k])
                             : std::uint64_t(float_bits(actual.p[k]) ^ float_bits(predicted.p[k]));
}

bool position_from_residuals(const Quantization& q, const VertexPos& predicted, const std::uint64_t in[3],
                             VertexPos& out)
{
    if (q.enabled())
    {
        // Predictions lie within [-2^32, 2^32] and residuals below 2^40: no overflow.
        const std::int64_t hi = q.max_coordinate();
        for (int k = 0; k < 3; ++k)
        {
            const std::int64_t v = predicted.q[k] + unzigzag(in[k]);
            if (v < 0 || v > hi)
                return false;
            out.q[k] = v;
            out.p[k] = float(q.origin[k] + double(v) * q.step);
        }
        return true;
    }
    for (int k = 0; k < 3; ++k)
        out.p[k] = bits_float(float_bits(predicted.p[k]) ^ std::uint32_t(in[k]));
    return out.p.allFinite();
}

void ReplayMesh::reset(const IndexedMesh& base, const std::vector<GridPoint>& grid, const Quantization& q,
                       const RecordCoding& coding)
{
    const unsigned cell_bits = coding.cell_bits;
    quant_ = q;
    coding_ = coding;
    prefetch_steps_ = 0;
    coding_.kept_by_equation4 = coding.kept_by_equation4 && q.enabled();
    mesh_ = build_surface_mesh(base);
    next_id_ = std::uint32_t(mesh_.vertices_size());
    grid_.clear();
    if (quant_.enabled())
    {
        grid_.resize(grid.size());
        for (std::size_t i = 0; i < grid.size(); ++i)
            for (int k = 0; k < 3; ++k)
                grid_[i][k] = std::int32_t(grid[i][k]);
    }
    cells_.reset(next_id_, cell_bits, unsigned(std::max(quant_.bits, 0)), grid_);
    share_ = kShareStart;
    edge_share_ = kEdgeShareStart;
}

void ReplayMesh::reserve(std::size_t splits)
{
    // Deleted elements stay in the arrays (collapses free nothing): each
    // vertex split adds a vertex, three edges and two faces.
    mesh_.reserve(mesh_.vertices_size() + splits, mesh_.edges_size() + 3 * splits, mesh_.faces_size() + 2 * splits);
    if (quant_.enabled())
        grid_.reserve(mesh_.vertices_size() + splits);
    cells_.reserve(splits);
}

void ReplayMesh::set(Vertex v, const VertexPos& p)
{
    if (!quant_.enabled())
        mesh_.set_position(v, p.p);
    else
    {
        // The grid point is the position; the mesh's float follows from it
        // here, so no quantized VertexPos needs its float (position()).
        mesh_.set_position(v, quant_.to_position(p.q));
        const std::array<std::int32_t, 3> g = {std::int32_t(p.q[0]), std::int32_t(p.q[1]), std::int32_t(p.q[2])};
        if (v.idx < grid_.size())
            grid_[v.idx] = g;
        else if (v.idx == grid_.size())
            grid_.push_back(g); // a split's new vertex: inline, within reserve()
        else
        {
            grid_.resize(v.idx + 1, std::array<std::int32_t, 3>{0, 0, 0});
            grid_[v.idx] = g;
        }
    }
}

void ReplayMesh::save(UndoEntry& e, Vertex v) const
{
    for (int k = 0; k < 3; ++k)
        e.pos[k] = quant_.enabled() ? std::uint32_t(grid_[v.idx][k]) : float_bits(mesh_.position(v)[k]);
}

VertexPos ReplayMesh::saved(const UndoEntry& e) const
{
    VertexPos r;
    if (quant_.enabled())
    {
        r.q = GridPoint(std::int32_t(e.pos[0]), std::int32_t(e.pos[1]), std::int32_t(e.pos[2]));
        r.p = quant_.to_position(r.q);
    }
    else
        r.p = Eigen::Vector3f(bits_float(e.pos[0]), bits_float(e.pos[1]), bits_float(e.pos[2]));
    return r;
}

std::span<const Halfedge> ReplayMesh::ring(Vertex v, RingFor use)
{
    ring_n_ = 0;
    const bool sums = quant_.enabled() && use == RingFor::positions;
    ring_sums_ = sums || !quant_.enabled();
    const Halfedge h0 = mesh_.halfedge(v);
    if (!h0.is_valid())
    {
        std::fill(ring_sum_, ring_sum_ + 3, 0);
        std::fill(ring_normal_, ring_normal_ + 3, 0);
        return {};
    }
    // Raw writes into buffers that only grow: this walk is the hot loop of replay.
    std::size_t n = 0, start = 0, cap = ring_.size();
    Halfedge* hs = ring_.data();
    std::uint32_t* ids = ring_ids_.data();
    std::uint64_t smallest_at = ~std::uint64_t(0);
    // Quantized: the ring's coordinate sums and Newell's normal are gathered
    // on the way, while the walk waits on its next halfedge (fan_plane and
    // predict_new read them).
    std::int64_t sum[3] = {0, 0, 0};
    std::uint64_t normal[3] = {0, 0, 0};
    const std::array<std::int32_t, 3>* first = nullptr;
    const std::array<std::int32_t, 3>* prev = nullptr;
    Halfedge h = h0;
    do
    {
        if (n == cap)
        {
            if (n > mesh_.halfedges_size())
                break; // not a ring: a corrupt mesh cannot get here, but never loop forever
            cap = std::max<std::size_t>(64, 2 * cap);
            ring_.resize(cap);
            ring_ids_.resize(cap);
            hs = ring_.data();
            ids = ring_ids_.data();
        }
        const std::uint32_t w = mesh_.to_vertex(h).idx;
        // The start as the minimum of (number, place): a select, where a
        // branch on the comparison is mispredicted about twice per ring.
        smallest_at = std::min(smallest_at, (std::uint64_t(w) << 32) | n);
        hs[n] = h;
        ids[n] = w;
        ++n;
        if (sums)
        {
            const auto* at = &grid_[w];
            sum[0] += (*at)[0];
            sum[1] += (*at)[1];
            sum[2] += (*at)[2];
            if (prev)
                newell_edge(normal, *prev, *at);
            else
                first = at;
            prev = at;
        }
        h = mesh_.cw_rotated(h);
    } while (h != h0);
    ring_n_ = n;
    ring_off_ = 0;
    start = std::size_t(smallest_at & 0xffffffffu);
    const bool boundary = mesh_.is_boundary(v);
    if (sums)
    {
        // Close the polygon: through v itself on a boundary vertex, whose
        // walk starts at the boundary halfedge (the gap lies between the
        // last entry and the first).
        if (boundary)
        {
            newell_edge(normal, *prev, grid_[v.idx]);
            newell_edge(normal, grid_[v.idx], *first);
        }
        else
            newell_edge(normal, *prev, *first);
        for (int k = 0; k < 3; ++k)
        {
            ring_sum_[k] = sum[k];
            ring_normal_[k] = normal[k];
        }
    }
    // A boundary vertex stores its boundary halfedge: that is the start.
    if (start == 0 || boundary)
        return {hs, n};
    // Append the entries before the start, so that the ring from the start
    // is contiguous (cheaper than rotating a handful of elements).
    if (n + start > cap)
    {
        ring_.resize(n + start);
        ring_ids_.resize(n + start);
        hs = ring_.data();
        ids = ring_ids_.data();
    }
    if (start <= kRotateCopy && n + kRotateCopy <= cap)
    {
        // A fixed number of entries, more than needed: a few vector moves
        // instead of a loop whose trip count (start) varies ring by ring.
        Halfedge h_copy[kRotateCopy];
        std::uint32_t id_copy[kRotateCopy];
        std::memcpy(h_copy, hs, sizeof h_copy);
        std::memcpy(id_copy, ids, sizeof id_copy);
        std::memcpy(hs + n, h_copy, sizeof h_copy);
        std::memcpy(ids + n, id_copy, sizeof id_copy);
    }
    else
        for (std::size_t i = 0; i < start; ++i)
        {
            hs[n + i] = hs[i];
            ids[n + i] = ids[i];
        }
    ring_off_ = start;
    return {hs + start, n};
}

void ReplayMesh::prefetch_ring(Vertex v)
{
    prefetch_steps_ = 0;
    if (v.idx >= mesh_.vertices_size())
        return;
    mesh_.prefetch_vertex(v);
    if (v.idx < grid_.size())
        __builtin_prefetch(grid_.data() + v.idx);
    prefetch_v_ = v;
    prefetch_first_ = Halfedge();
    prefetch_steps_ = kPrefetchSteps;
}

void ReplayMesh::prefetch_ring_step()
{
    if (prefetch_steps_ == 0)
        return;
    --prefetch_steps_;
    if (!prefetch_first_.is_valid())
    {
        if (prefetch_v_.idx >= mesh_.vertices_size()) // undone since prefetch_ring()
        {
            prefetch_steps_ = 0;
            return;
        }
        prefetch_first_ = prefetch_at_ = mesh_.halfedge(prefetch_v_);
        if (!prefetch_first_.is_valid() || prefetch_first_.idx >= mesh_.halfedges_size())
            prefetch_steps_ = 0;
        else
            mesh_.prefetch_rotation(prefetch_at_);
        return;
    }
    const Vertex w = mesh_.to_vertex(prefetch_at_);
    if (w.idx < grid_.size())
        __builtin_prefetch(grid_.data() + w.idx);
    else
        mesh_.prefetch_vertex(w);
    prefetch_at_ = mesh_.cw_rotated(prefetch_at_);
    if (prefetch_at_ == prefetch_first_ || prefetch_at_.idx >= mesh_.halfedges_size())
        prefetch_steps_ = 0;
    else
        mesh_.prefetch_rotation(prefetch_at_);
}

VertexPos ReplayMesh::predict_new(int il, int ir, KeptVertex mode, const VertexPos& kept_at, ShareStep& step) const
{
    const int n = int(ring_n_);
    const std::uint32_t* ids = ring_ids_.data() + ring_off_;
    // The ring indices that move to the new vertex (SurfaceMesh::vertex_split):
    // `count` of them, clockwise from `first`.
    int first, count;
    if (il >= 0 && ir >= 0)
    {
        first = ir + 1 == n ? 0 : ir + 1;
        count = il - ir - 1 + (il > ir ? 0 : n); // (il − ir − 1) mod n, without a division
    }
    else if (ir < 0)
    {
        first = 0;
        count = il;
    }
    else
    {
        first = ir + 1;
        count = n - ir - 1;
    }
    const int stay = n - count - (il >= 0) - (ir >= 0);
    const VertexPos& c = kept_at;
    // A share of the difference when the kept vertex moved to near the edge
    // midpoint (3/16 measured best as a constant); with half-edge collapses,
    // where the new vertex is a whole edge away, the mean of k plus a share
    // of it (1/4) and of the centroid of the new vertex's future ring (moving
    // neighbours, wings, kept). Quantized, both shares adapt (split()).
    const bool mirror = mode == KeptVertex::mirrored;
    step = ShareStep{};
    step.edge = !mirror;
    const double factor =
        quant_.enabled() ? double(mirror ? share_ : edge_share_) * (1.0 / 1024.0) : mirror ? 0.1875 : 0.25;
    const int future = count + (il >= 0) + (ir >= 0) + 1;
    VertexPos r;
    if (quant_.enabled())
    {
        // Integer sums (exact in any order), then means in double, which
        // IEEE arithmetic rounds the same everywhere: no integer divisions.
        if (!ring_sums_)
            throw std::logic_error("ReplayMesh::predict_new: the last ring was computed for connectivity only");
        const std::int64_t* all = ring_sum_; // from ring()
        std::int64_t go[3] = {0, 0, 0};
        for (int j = 0, i = first; j < count; ++j, i = i + 1 == n ? 0 : i + 1)
        {
            const auto& g = grid_[ids[i]];
            go[0] += g[0];
            go[1] += g[1];
            go[2] += g[2];
        }
        const double inv_go = count ? 1.0 / count : 0.0, inv_stay = stay ? 1.0 / stay : 0.0;
        std::int64_t wings[3] = {0, 0, 0};
        for (const int w : {il, ir})
            if (w >= 0)
            {
                const auto& g = grid_[ids[w]];
                wings[0] += g[0];
                wings[1] += g[1];
                wings[2] += g[2];
            }
        for (int k = 0; k < 3; ++k)
        {
            const std::int64_t rest = all[k] - go[k] - wings[k];
            const double here = double(c.q[k]);
            const double m_stay = stay ? double(rest) * inv_stay : here;
            const double m_go = count ? double(go[k]) * inv_go : here;
            if (mirror)
            {
                r.q[k] = c.q[k] + floor_to_int(factor * (m_go - m_stay));
                step.predicted[k] = r.q[k];
                step.direction[k] = m_go - m_stay;
                continue;
            }
            const std::int64_t ring_sum = go[k] + c.q[k] + wings[k];
            r.q[k] = floor_to_int(0.5 * (here + factor * (m_go - m_stay)) + 0.5 * (double(ring_sum) / double(future)));
            step.predicted[k] = r.q[k];
            step.direction[k] = m_go - m_stay;
        }
        step.pending = true;
        // Grid only: residuals and decoded positions follow from r.q, so the
        // prediction's float position is never read.
        return r;
    }
    // Lossless: sums in ring order (floating point addition is not associative).
    Eigen::Vector3d go = Eigen::Vector3d::Zero(), rest = Eigen::Vector3d::Zero();
    for (int j = 0, i = first; j < count; ++j, i = i + 1 == n ? 0 : i + 1)
        go += mesh_.point(Vertex(ids[i]));
    for (int j = 0, i = first + count; j < stay + (il >= 0) + (ir >= 0); ++j, ++i)
    {
        const int at = i % n;
        if (at != il && at != ir)
            rest += mesh_.point(Vertex(ids[at]));
    }
    const Eigen::Vector3d p = c.p.cast<double>();
    const Eigen::Vector3d m_stay = stay ? Eigen::Vector3d(rest / stay) : p;
    const Eigen::Vector3d m_go = count ? Eigen::Vector3d(go / count) : p;
    Eigen::Vector3d q = p + factor * (m_go - m_stay);
    if (!mirror)
    {
        // The future ring's sum: the moving neighbours (in ring order, as
        // above), then the left wing, the right wing and kept.
        Eigen::Vector3d ring_sum = go;
        if (il >= 0)
            ring_sum += mesh_.point(Vertex(ids[il]));
        if (ir >= 0)
            ring_sum += mesh_.point(Vertex(ids[ir]));
        ring_sum += p;
        q = 0.5 * q + 0.5 * (ring_sum / double(future));
    }
    r.p = q.cast<float>();
    return r;
}

FanPlane ReplayMesh::fan_plane() const
{
    // Newell's formula: the sum of the fan's triangle normals (c, a_i, a_i+1)
    // is the area vector of the polygon of the ring (of c and the ring on a
    // boundary vertex, whose ring starts at the boundary halfedge); ring()
    // sums it.
    FanPlane plane;
    if (!ring_sums_)
        throw std::logic_error("ReplayMesh::fan_plane: the last ring was computed for connectivity only");
    if (!quant_.enabled() || ring_n_ < 2)
        return plane;
    const std::uint64_t* normal = ring_normal_;
    std::int64_t nk[3];
    std::uint64_t magnitude[3];
    for (int k = 0; k < 3; ++k)
    {
        nk[k] = std::int64_t(normal[k]);
        magnitude[k] = nk[k] < 0 ? 0 - normal[k] : normal[k];
    }
    // The largest magnitude, the first on ties, by selects (the axis varies
    // from fan to fan, so branches on it are mispredicted).
    int axis = magnitude[1] > magnitude[0] ? 1 : 0;
    axis = magnitude[2] > magnitude[axis] ? 2 : axis;
    if (magnitude[axis] == 0)
        return plane;
    plane.axis = axis;
    const int u = kOtherAxes[axis][0], w = kOtherAxes[axis][1];
    plane.slope[u] = double(nk[u]) / double(nk[axis]);
    plane.slope[w] = double(nk[w]) / double(nk[axis]);
    return plane;
}

namespace {

// The plane's grid coordinate on its axis above `at`'s other two coordinates:
// floor(h + 0.5) clamped to [0, hi], without a call to floor().
std::int64_t plane_height(const FanPlane& plane, const GridPoint& anchor, const GridPoint& at, std::int64_t hi)
{
    const int z = plane.axis;
    double h = double(anchor[z]);
    for (int k = 0; k < 3; ++k)
        if (k != z)
            h -= plane.slope[k] * double(at[k] - anchor[k]);
    const double r = h + 0.5;
    if (!(r >= 0.0))
        return 0;
    return r >= double(hi) ? hi : std::int64_t(r); // truncation is floor here
}

// The coordinates in the order their residuals are stored: the plane's axis
// last, the other two in increasing order.
void stored_order(const FanPlane& plane, int order[3])
{
    const int z = plane.axis < 0 ? 2 : plane.axis;
    order[0] = z == 0 ? 1 : 0;
    order[1] = z == 2 ? 1 : 2;
    order[2] = z;
}

} // namespace

void ReplayMesh::residuals(const VertexPos& actual, const VertexPos& predicted, const FanPlane& plane,
                           const VertexPos& anchor, std::uint64_t out[3]) const
{
    if (plane.axis < 0)
        return position_residuals(quant_, actual, predicted, out);
    VertexPos on_plane = predicted;
    on_plane.q[plane.axis] = plane_height(plane, anchor.q, actual.q, quant_.max_coordinate());
    std::uint64_t xyz[3];
    position_residuals(quant_, actual, on_plane, xyz);
    int order[3];
    stored_order(plane, order);
    for (int i = 0; i < 3; ++i)
        out[i] = xyz[order[i]];
}

bool ReplayMesh::from_residuals(const VertexPos& predicted, const std::uint64_t in[3], const FanPlane& plane,
                                const VertexPos& anchor, VertexPos& out) const
{
    if (plane.axis < 0)
        return position_from_residuals(quant_, predicted, in, out);
    // residuals() inverted, written out for the two other coordinates (u, w,
    // increasing: stored_order) and the axis z: the hot path of decoding a
    // vertex split, twice per split.
    const int z = plane.axis, u = kOtherAxes[z][0], w = kOtherAxes[z][1];
    const std::int64_t hi = quant_.max_coordinate();
    const std::int64_t qu = predicted.q[u] + unzigzag(in[0]), qw = predicted.q[w] + unzigzag(in[1]);
    if (qu < 0 || qu > hi || qw < 0 || qw > hi)
        return false;
    // plane_height() at (qu, qw), the same operations in the same order.
    double h = double(anchor.q[z]);
    h -= plane.slope[u] * double(qu - anchor.q[u]);
    h -= plane.slope[w] * double(qw - anchor.q[w]);
    const double r = h + 0.5;
    const std::int64_t height = !(r >= 0.0) ? 0 : r >= double(hi) ? hi : std::int64_t(r);
    const std::int64_t qz = height + unzigzag(in[2]);
    if (qz < 0 || qz > hi)
        return false;
    out.q[u] = qu;
    out.q[w] = qw;
    out.q[z] = qz; // grid only: set() makes the float
    return true;
}

namespace {

// The mirror image 2c − a of a split's new vertex a through c, moved back
// along c's fan normal in the plane's two other coordinates by 3/4 of twice
// a's offset along it: equation 4 put c off the chord's midpoint along the
// surface normal, by about as much as a lies off c's tangent plane. With m =
// (the slopes, 1 on the axis), normal to the plane z = c_z − Σ s_k (u_k −
// c_k): h = (a − c)·m, and a's offset along the normal is h m / |m|².
GridPoint shifted_mirror(const GridPoint& c, const GridPoint& a, const FanPlane& plane)
{
    GridPoint r = 2 * c - a;
    if (plane.axis < 0)
        return r;
    const int z = plane.axis;
    double h = double(a[z] - c[z]), m2 = 1.0;
    for (const int k : kOtherAxes[z]) // increasing
    {
        h += plane.slope[k] * double(a[k] - c[k]);
        m2 += plane.slope[k] * plane.slope[k];
    }
    const double shift = 1.5 * h / m2; // 3/4 of twice the offset, per unit of m
    for (const int k : kOtherAxes[z])
        r[k] += floor_to_int(plane.slope[k] * shift + 0.5);
    return r;
}

// The star of the edge (a, g) that a vertex split of k restores, for
// equation 4: the faces of the new vertex a (the fan from the right wing, or
// the ring start, through the moving neighbours to the left wing, or the ring
// end), those of the wings (a, g, left), (a, g, right), and the fan of g
// (from the left wing, or the ring start, through the staying neighbours to
// the right wing, or the ring end). The midpoint m = (a + g) / 2 lies off a
// face's plane (unit normal n) by n·(m − p) for any corner p: n·(g − a) / 2 on
// a's fan, 0 on the wings (which hold both a and g), n·(a − p) / 2 on g's fan
// with p a ring corner. In f32 on coordinates relative to a, the operations
// in a fixed order (FORMAT.md): every build rounds the same way
// (-ffp-contract=off), with or without SIMD.
class PlacementStar
{
public:
    /// Both fans' faces are computed four at a time (GCC/Clang vector
    /// extensions: SSE on x86-64, NEON on ARM, scalar elsewhere, each lane
    /// IEEE f32 like the scalar code).
    using F4 = float __attribute__((vector_size(16)));
    using I4 = std::int32_t __attribute__((vector_size(16)));

    PlacementStar(const std::array<std::int32_t, 3>* grid, const std::uint32_t* ids, int n, int il, int ir,
                  const GridPoint& a, std::vector<float>& scratch)
    {
        // The ring relative to a, each entry converted once (an exact integer
        // difference, then f32), as x, y, z arrays holding the ring twice, so
        // that a chain of corners that wraps is one run; the padding lets a
        // last partial group of four faces read past the run.
        const std::size_t len = 2 * std::size_t(n) + 8;
        if (scratch.size() < 3 * len)
            scratch.resize(3 * len);
        float* x = scratch.data();
        float* y = x + len;
        float* z = y + len;
        for (int i = 0; i < n; ++i)
        {
            const auto& q = grid[ids[i]];
            x[i] = x[n + i] = float(std::int64_t(q[0]) - a[0]);
            y[i] = y[n + i] = float(std::int64_t(q[1]) - a[1]);
            z[i] = z[n + i] = float(std::int64_t(q[2]) - a[2]);
        }
        for (float* run : {x, y, z})
            std::fill(run + 2 * n, run + len, 0.0f);
        // Chains of ring indices [first, last], clockwise; a boundary
        // vertex's ring does not wrap.
        const int fixed_first = ir >= 0 ? ir : 0, fixed_last = il >= 0 ? il : n - 1;
        faces_ = (il >= 0) + (ir >= 0); // the wings: no offset, but in the mean
        add_fixed_fan(x + fixed_first, y + fixed_first, z + fixed_first, (fixed_last - fixed_first + n) % n);
        // g's fan: the corners from kept_first to kept_last.
        const int kept_first = il >= 0 ? il : 0, kept_last = ir >= 0 ? ir : n - 1;
        fan_faces_ = (kept_last - kept_first + n) % n;
        x_ = x + kept_first;
        y_ = y + kept_first;
        z_ = z + kept_first;
    }

    /// Twice the mean offset of the midpoint of (a, g) from the planes of
    /// the star's faces with area: twice (midpoint − equation 4's point).
    /// `g` relative to a.
    void twice_offset(const float g[3], float out[3]) const
    {
        float sum[3] = {(fixed_[0] * g[0] + fixed_[1] * g[1]) + fixed_[2] * g[2],
                        (fixed_[1] * g[0] + fixed_[3] * g[1]) + fixed_[4] * g[2],
                        (fixed_[2] * g[0] + fixed_[4] * g[1]) + fixed_[5] * g[2]};
        const F4 gx = {g[0], g[0], g[0], g[0]}, gy = {g[1], g[1], g[1], g[1]}, gz = {g[2], g[2], g[2], g[2]};
        const F4 zero = {0, 0, 0, 0};
        F4 tx = zero, ty = zero, tz = zero; // face j's terms in lane j mod 4
        I4 area_count = {0, 0, 0, 0};
        for (int j = 0; j < fan_faces_; j += 4)
        {
            // Faces (p, q) = corners (j, j + 1) .. (j + 3, j + 4).
            const F4 px = load(x_ + j), py = load(y_ + j), pz = load(z_ + j);
            const F4 ex = px - gx, ey = py - gy, ez = pz - gz;
            const F4 hx = load(x_ + j + 1) - gx, hy = load(y_ + j + 1) - gy, hz = load(z_ + j + 1) - gz;
            const F4 ux = ey * hz - ez * hy, uy = ez * hx - ex * hz, uz = ex * hy - ey * hx;
            const F4 uu = (ux * ux + uy * uy) + uz * uz;
            // All ones where the face has area and is one of the fan's (the
            // lanes past its end read other corners).
            const I4 area = (uu > zero) & live(j, fan_faces_);
            // n nᵀ (a − p) with a at the origin: u (u·(−p)) / |u|².
            const F4 t = ((zero - ux * px) - uy * py - uz * pz) / uu;
            // A lane masked out adds ±0, which leaves a sum that starts at +0
            // as it is: the terms equal those of one face at a time.
            const F4 w = (F4)((I4)t & area);
            tx += w * ux;
            ty += w * uy;
            tz += w * uz;
            area_count -= area;
        }
        sum[0] += (tx[0] + tx[1]) + (tx[2] + tx[3]);
        sum[1] += (ty[0] + ty[1]) + (ty[2] + ty[3]);
        sum[2] += (tz[0] + tz[1]) + (tz[2] + tz[3]);
        const int faces = faces_ + (area_count[0] + area_count[1]) + (area_count[2] + area_count[3]);
        const float inv = faces ? 1.0f / float(faces) : 0.0f;
        for (int k = 0; k < 3; ++k)
            out[k] = sum[k] * inv;
    }

private:
    static F4 load(const float* p)
    {
        F4 v;
        std::memcpy(&v, p, sizeof v);
        return v;
    }
    // All ones in the lanes of faces j..j+3 that are below `count`.
    static I4 live(int j, int count)
    {
        const I4 lane = {0, 1, 2, 3};
        const I4 end = {count - j, count - j, count - j, count - j};
        return lane < end;
    }

    // a's fan, the `count` faces (corner i, corner i + 1) of the runs x, y,
    // z: the sum of n nᵀ, as u uᵀ / |u|² (u = the cross product), added face
    // by face in ring order (f32 sums depend on their order); the products
    // and quotients four faces at a time.
    void add_fixed_fan(const float* x, const float* y, const float* z, int count)
    {
        const F4 zero = {0, 0, 0, 0};
        for (int j = 0; j < count; j += 4)
        {
            const F4 px = load(x + j), py = load(y + j), pz = load(z + j);
            const F4 qx = load(x + j + 1), qy = load(y + j + 1), qz = load(z + j + 1);
            const F4 ux = py * qz - pz * qy, uy = pz * qx - px * qz, uz = px * qy - py * qx;
            const F4 uu = (ux * ux + uy * uy) + uz * uz;
            const I4 area = uu > zero; // lanes past `count` are not read below
            const F4 wx = (F4)((I4)(ux / uu) & area), wy = (F4)((I4)(uy / uu) & area),
                     wz = (F4)((I4)(uz / uu) & area);
            const F4 terms[6] = {wx * ux, wx * uy, wx * uz, wy * uy, wy * uz, wz * uz};
            const int lanes = std::min(4, count - j);
            for (int l = 0; l < lanes; ++l)
            {
                if (!area[l])
                    continue;
                for (int k = 0; k < 6; ++k)
                    fixed_[k] += terms[k][l];
                ++faces_;
            }
        }
    }

    int faces_ = 0, fan_faces_ = 0;
    float fixed_[6] = {0, 0, 0, 0, 0, 0};         // a's fan: Σ n nᵀ (xx, xy, xz, yy, yz, zz)
    const float *x_ = nullptr, *y_ = nullptr, *z_ = nullptr; // g's fan: x, y, z of its corners
};

} // namespace

VertexPos ReplayMesh::predict_kept(Vertex kept, const VertexPos& new_pos, KeptVertex mode, const FanPlane& plane,
                                   int il, int ir) const
{
    const VertexPos c = position(kept);
    if (mode != KeptVertex::mirrored)
        return c;
    VertexPos r;
    if (!quant_.enabled())
    {
        r.p = (2.0 * c.p.cast<double>() - new_pos.p.cast<double>()).cast<float>();
        return r;
    }
    const bool interior = il >= 0 && ir >= 0;
    if (!coding_.kept_by_equation4)
    {
        r.q = interior ? shifted_mirror(c.q, new_pos.q, plane) : GridPoint(2 * c.q - new_pos.q);
        return r; // grid only, as predict_new()'s
    }
    // Equation 4 (Johnson & Hebert §2.4), inverted. The collapse put c at
    // the mean projection of the midpoint of the new vertex a and the kept
    // endpoint g onto the planes of their star (on a boundary edge, at the
    // closest point of the edge to that), so g follows from c, a and g's
    // faces. Fixed-point steps on the grid from a first guess, until a step
    // moves it by at most one grid step on every axis, or kInversionSteps
    // times (3.0 steps per split on camel): measured on the shared meshes,
    // 6-10 bits less per split than the mirror image 2c − a shifted along
    // the fan's normal (stream_anatomy, FORMAT.md). The values stay finite
    // for grids of up to 30 bits: |u|² < 3 · 2^126 in f32.
    constexpr int kInversionSteps = 8;
    const std::int64_t hi = quant_.max_coordinate();
    const GridPoint mirror = 2 * c.q - new_pos.q;
    GridPoint g = mirror;
    if (interior && plane.axis >= 0)
    {
        // Interior: the first guess is the shifted mirror image, on the
        // plane's axis at half the new vertex's height above c's tangent
        // plane (the chord's ends lie on one side of it).
        g = shifted_mirror(c.q, new_pos.q, plane);
        const int z = plane.axis;
        double height = double(c.q[z]) + 0.5 * double(new_pos.q[z] - c.q[z]);
        for (const int k : kOtherAxes[z])
            height -= plane.slope[k] * (double(g[k] - c.q[k]) - 0.5 * double(new_pos.q[k] - c.q[k]));
        g[z] = floor_to_int(height + 0.5);
    }
    auto clamp_to_grid = [hi](GridPoint& p) {
        for (int k = 0; k < 3; ++k)
            p[k] = std::clamp<std::int64_t>(p[k], 0, hi); // where every position is: residuals stay in range
    };
    clamp_to_grid(g);
    const PlacementStar star(grid_.data(), ring_ids_.data() + ring_off_, int(ring_n_), il, ir, new_pos.q,
                             placement_scratch_);
    for (int step = 0; step < kInversionSteps; ++step)
    {
        float gd[3], off[3];
        for (int k = 0; k < 3; ++k)
            gd[k] = float(g[k] - new_pos.q[k]);
        star.twice_offset(gd, off);
        GridPoint next = mirror;
        if (interior)
            for (int k = 0; k < 3; ++k)
                next[k] += floor_to_int(double(off[k]) + 0.5);
        else
        {
            // c = a + t (g − a), t of equation 4's point along the edge:
            // 1/2 less the offset's share of the edge, so g = a + (c − a) / t.
            const float ee = (gd[0] * gd[0] + gd[1] * gd[1]) + gd[2] * gd[2];
            const float oe = (off[0] * gd[0] + off[1] * gd[1]) + off[2] * gd[2];
            const float t = ee > 0.0f ? 0.5f - (0.5f * oe) / ee : 0.5f;
            if (!(t > 0.25f && t < 0.75f))
                break; // far from the midpoint: the mirror image is as good a guess
            for (int k = 0; k < 3; ++k)
                next[k] = new_pos.q[k] + floor_to_int(double(float(c.q[k] - new_pos.q[k]) / t) + 0.5);
        }
        clamp_to_grid(next);
        // Within a grid step of the last guess on every axis: close enough.
        const bool settled = (next - g).cwiseAbs().maxCoeff() <= 1;
        g = next;
        if (settled)
            break;
    }
    r.q = g;
    return r; // grid only, as predict_new()'s
}

Vertex ReplayMesh::split(Vertex kept, int il, int ir, const VertexPos& new_pos, const VertexPos& kept_pos,
                         const ShareStep& step, std::vector<UndoEntry>* journal)
{
    const Halfedge hl = il >= 0 ? ring_[ring_off_ + std::size_t(il)] : Halfedge();
    const Halfedge hr = ir >= 0 ? ring_[ring_off_ + std::size_t(ir)] : Halfedge();
    // kept's position before the split, for undo (only with a journal).
    UndoEntry e{RecordType::vertex_split, kept.idx, std::uint32_t(share_), std::uint32_t(edge_share_), 0, {}};
    if (journal)
        save(e, kept);
    // A vertex number freed by undoing this split is taken again.
    const Vertex reuse = next_id_ < mesh_.vertices_size() ? Vertex(next_id_) : Vertex();
    const Vertex nv = mesh_.vertex_split(kept, hl, hr, new_pos.p, reuse);
    cells_.add(nv.idx, kept.idx);
    if (journal)
        journal->push_back(e);
    ++next_id_;
    set(nv, new_pos);
    set(kept, kept_pos);
    if (step.pending)
    {
        // One step of 1/1024 towards where the new vertex was: the sign of
        // (new − prediction) · (m_go − m_stay), the same f64 operations in
        // writer and reader. A sign, not a least-squares fit: measured
        // (offline) as good, and an outlier moves it by one step only.
        double along = 0;
        for (int k = 0; k < 3; ++k)
            along += double(new_pos.q[k] - step.predicted[k]) * step.direction[k];
        if (step.edge)
            edge_share_ = std::clamp(edge_share_ + (along > 0) - (along < 0), kEdgeShareMin, kEdgeShareMax);
        else
            share_ = std::clamp(share_ + (along > 0) - (along < 0), kShareMin, kShareMax);
    }
    return nv;
}

void ReplayMesh::collapse(Halfedge h, std::vector<UndoEntry>* journal)
{
    const Vertex removed = mesh_.from_vertex(h);
    if (journal)
    {
        const Vertex wl = mesh_.is_boundary(h) ? Vertex() : mesh_.to_vertex(mesh_.next(h));
        const Halfedge o = SurfaceMesh::opposite(h);
        const Vertex wr = mesh_.is_boundary(o) ? Vertex() : mesh_.to_vertex(mesh_.next(o));
        // The collapse keeps `into` where it is: only the removed vertex's
        // position comes back on undo.
        UndoEntry e{RecordType::edge_collapse, removed.idx, mesh_.to_vertex(h).idx, wl.idx, wr.idx, {}};
        save(e, removed);
        journal->push_back(e);
    }
    mesh_.collapse(h);
}

void ReplayMesh::flip(Edge e, std::vector<UndoEntry>* journal)
{
    mesh_.flip(e);
    if (journal)
    {
        const Halfedge h = SurfaceMesh::halfedge(e, 0);
        journal->push_back(UndoEntry{RecordType::flip, mesh_.from_vertex(h).idx, mesh_.to_vertex(h).idx, 0, 0, {}});
    }
}

void ReplayMesh::move(Vertex v, const VertexPos& p, std::vector<UndoEntry>* journal)
{
    if (journal)
    {
        UndoEntry e{RecordType::move, v.idx, 0, 0, 0, {}};
        save(e, v);
        journal->push_back(e);
    }
    set(v, p);
}

void ReplayMesh::undo(const UndoEntry& e)
{
    auto fail = [] { throw InvalidArgument("stream: cannot undo a record: the mesh is not in the state after it"); };
    switch (e.type)
    {
    case RecordType::vertex_split:
    {
        if (next_id_ == 0)
            fail();
        const Vertex nv(next_id_ - 1), kept(e.a);
        const Halfedge h = mesh_.find_halfedge(nv, kept);
        if (!h.is_valid() || !mesh_.is_collapse_ok(h))
            fail();
        mesh_.collapse(h);
        --next_id_;
        cells_.remove_last(nv.idx);
        set(kept, saved(e));
        share_ = std::int32_t(e.b);
        edge_share_ = std::int32_t(e.c);
        break;
    }
    case RecordType::edge_collapse:
    {
        const Vertex removed(e.a), into(e.b), wl(e.c), wr(e.d);
        if (e.a >= mesh_.vertices_size() || !mesh_.is_deleted(removed) || !is_live(e.b) ||
            (wl.is_valid() && !is_live(e.c)) || (wr.is_valid() && !is_live(e.d)))
            fail();
        const VertexPos p = saved(e);
        mesh_.vertex_split(into, wl, wr, p.p, removed); // SurfaceMesh::vertex_split checks the wings
        set(removed, p);
        break;
    }
    case RecordType::flip:
    {
        const Halfedge h = mesh_.find_halfedge(Vertex(e.a), Vertex(e.b));
        if (!h.is_valid() || !mesh_.is_flip_ok(SurfaceMesh::edge(h)))
            fail();
        mesh_.flip(SurfaceMesh::edge(h));
        break;
    }
    case RecordType::move:
        set(Vertex(e.a), saved(e));
        break;
    }
}

} // namespace meshres::stream::detail
