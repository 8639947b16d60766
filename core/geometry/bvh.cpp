// Copyright meshres developers. MIT licence.
// Binned-SAH BVH construction (Wald 2007) and closest-point traversal
// (nearer child first, pruned by point-to-box distance; cf. Ericson,
// Real-Time Collision Detection, §6.2 and §5.1.3 for point-AABB distance).
#include "core/geometry/bvh.h"

#include "core/error.h"
#include "core/geometry/closest_point.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <string>
#include <thread>

namespace meshres {

namespace {

// Past this depth splits become object medians, which bound the total depth
// by kSahDepth + 32 and so the traversal stack below.
constexpr unsigned kSahDepth = 48;
constexpr unsigned kMaxDepth = kSahDepth + 34;
// Below this many triangles a second build thread costs more than it saves.
constexpr std::size_t kParallelBuildThreshold = 1u << 16;

// Plain aggregate (no member initializers) so that arrays of bins cost
// nothing to declare; start from Box::empty().
struct Box
{
    float lo[3];
    float hi[3];

    static Box empty()
    {
        constexpr float inf = std::numeric_limits<float>::infinity();
        return {{inf, inf, inf}, {-inf, -inf, -inf}};
    }

    void extend(const Box& b)
    {
        for (int k = 0; k < 3; ++k)
        {
            lo[k] = std::min(lo[k], b.lo[k]);
            hi[k] = std::max(hi[k], b.hi[k]);
        }
    }
    void extend(const float* p)
    {
        for (int k = 0; k < 3; ++k)
        {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    // Half the surface area; empty boxes give 0 (their count is 0 anyway).
    double half_area() const
    {
        const double dx = std::max(0.0f, hi[0] - lo[0]);
        const double dy = std::max(0.0f, hi[1] - lo[1]);
        const double dz = std::max(0.0f, hi[2] - lo[2]);
        return dx * dy + dy * dz + dz * dx;
    }
};

// Build-time record, kept in the order of the final slots so that binning and
// partitioning stream through memory instead of chasing an index array.
struct Prim
{
    Box box;
    float centroid[3]; // box centre times 2 (the factor cancels everywhere)
    std::uint32_t face;
};

struct Range
{
    std::uint32_t begin, end;
    Box box;  // bounds of the triangles
    Box cbox; // bounds of their centroids
};

struct Split
{
    std::uint32_t mid;
    Range left, right;
};

Range bound_range(const Prim* prims, std::uint32_t begin, std::uint32_t end)
{
    Range r{begin, end, Box::empty(), Box::empty()};
    for (std::uint32_t i = begin; i < end; ++i)
    {
        r.box.extend(prims[i].box);
        r.cbox.extend(prims[i].centroid);
    }
    return r;
}

int largest_axis(const Box& b)
{
    const float ex = b.hi[0] - b.lo[0], ey = b.hi[1] - b.lo[1], ez = b.hi[2] - b.lo[2];
    return ex >= ey && ex >= ez ? 0 : (ey >= ez ? 1 : 2);
}

Split median_split(Prim* prims, const Range& r)
{
    const int axis = largest_axis(r.cbox);
    const std::uint32_t mid = r.begin + (r.end - r.begin) / 2;
    std::nth_element(prims + r.begin, prims + mid, prims + r.end,
                     [axis](const Prim& x, const Prim& y) { return x.centroid[axis] < y.centroid[axis]; });
    return {mid, bound_range(prims, r.begin, mid), bound_range(prims, mid, r.end)};
}

Split sah_split(Prim* prims, const Range& r, unsigned n_bins)
{
    const int axis = largest_axis(r.cbox);
    const float c_lo = r.cbox.lo[axis];
    const float extent = r.cbox.hi[axis] - c_lo;
    if (!(extent > 0.0f)) // all centroids coincide: no plane separates them
        return median_split(prims, r);

    // The (1 - 1e-6) keeps the maximum centroid inside the last bin.
    const float scale = static_cast<float>(n_bins) * (1.0f - 1e-6f) / extent;
    const auto bin_of = [&](const Prim& p) {
        const float x = (p.centroid[axis] - c_lo) * scale;
        // Written so that NaN lands in bin 0 instead of being undefined behaviour.
        return x > 0.0f ? std::min(static_cast<unsigned>(x), n_bins - 1) : 0u;
    };

    // Only the bins in use are reset: clearing all 64 for each of the ~F/2
    // nodes would dominate the build.
    std::array<Box, 64> bin_box, bin_cbox;
    std::array<std::uint32_t, 64> bin_count;
    std::fill_n(bin_box.begin(), n_bins, Box::empty());
    std::fill_n(bin_cbox.begin(), n_bins, Box::empty());
    std::fill_n(bin_count.begin(), n_bins, 0u);
    for (std::uint32_t i = r.begin; i < r.end; ++i)
    {
        const unsigned b = bin_of(prims[i]);
        bin_box[b].extend(prims[i].box);
        bin_cbox[b].extend(prims[i].centroid);
        ++bin_count[b];
    }

    // Sweep from the right, then from the left, evaluating the SAH cost of
    // splitting between bin j-1 and bin j.
    std::array<double, 64> right_cost{};
    Box acc = Box::empty();
    std::uint32_t n_acc = 0;
    for (unsigned j = n_bins - 1; j > 0; --j)
    {
        acc.extend(bin_box[j]);
        n_acc += bin_count[j];
        right_cost[j] = acc.half_area() * n_acc;
    }
    double best_cost = std::numeric_limits<double>::infinity();
    unsigned best = 1;
    acc = Box::empty();
    n_acc = 0;
    for (unsigned j = 1; j < n_bins; ++j)
    {
        acc.extend(bin_box[j - 1]);
        n_acc += bin_count[j - 1];
        const double cost = acc.half_area() * n_acc + right_cost[j];
        if (cost < best_cost)
        {
            best_cost = cost;
            best = j;
        }
    }

    Prim* mid = std::partition(prims + r.begin, prims + r.end, [&](const Prim& p) { return bin_of(p) < best; });
    const auto m = static_cast<std::uint32_t>(mid - prims);
    if (m == r.begin || m == r.end) // cannot happen for a finite extent, but never build an empty child
        return median_split(prims, r);

    Split s{m, {r.begin, m, Box::empty(), Box::empty()}, {m, r.end, Box::empty(), Box::empty()}};
    for (unsigned j = 0; j < n_bins; ++j)
    {
        Range& side = j < best ? s.left : s.right;
        side.box.extend(bin_box[j]);
        side.cbox.extend(bin_cbox[j]);
    }
    return s;
}

detail::BvhNode make_node(const Box& box, std::uint32_t index, std::uint32_t count)
{
    return {{box.lo[0], box.lo[1], box.lo[2]}, {box.hi[0], box.hi[1], box.hi[2]}, index, count};
}

// Appends the subtree over `root` depth-first to `out` (left child directly
// after its parent; right child indices are positions in `out`). Returns the depth.
unsigned build_subtree(Prim* prims, const Range& root, unsigned root_depth, const BvhOptions& opt,
                       std::vector<detail::BvhNode>& out)
{
    struct Task
    {
        Range range;
        std::uint32_t parent; // node whose right child this is, or npos for a left child / root
        unsigned depth;
    };
    constexpr std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();
    std::vector<Task> stack;
    stack.push_back({root, npos, root_depth});
    unsigned max_depth = root_depth;
    while (!stack.empty())
    {
        const Task t = stack.back();
        stack.pop_back();
        const auto self = static_cast<std::uint32_t>(out.size());
        if (t.parent != npos)
            out[t.parent].index = self;
        out.push_back(make_node(t.range.box, t.range.begin, 0));
        max_depth = std::max(max_depth, t.depth);

        const std::uint32_t n = t.range.end - t.range.begin;
        if (n <= opt.leaf_size)
        {
            out[self].count = n;
            continue;
        }
        const Split s = t.depth < kSahDepth ? sah_split(prims, t.range, opt.bins) : median_split(prims, t.range);
        // Push right first so the left child is popped, and allocated, next.
        stack.push_back({s.right, self, t.depth + 1});
        stack.push_back({s.left, npos, t.depth + 1});
    }
    return max_depth;
}

} // namespace

TriangleBvh::TriangleBvh(const IndexedMesh& mesh, const BvhOptions& options)
{
    build(mesh.positions, mesh.triangles, options);
}

TriangleBvh::TriangleBvh(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
                         const BvhOptions& options)
{
    build(positions, triangles, options);
}

void TriangleBvh::build(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
                        const BvhOptions& options)
{
    if (options.leaf_size < 1 || options.leaf_size > 255)
        throw InvalidArgument("bvh: leaf_size must be in [1, 255], got " + std::to_string(options.leaf_size));
    if (options.bins < 2 || options.bins > 64)
        throw InvalidArgument("bvh: bins must be in [2, 64], got " + std::to_string(options.bins));
    if (triangles.size() >= std::numeric_limits<std::uint32_t>::max())
        throw InvalidArgument("bvh: too many triangles (" + std::to_string(triangles.size()) + ")");
    const auto n = static_cast<std::uint32_t>(triangles.size());
    if (n == 0)
        return;

    std::vector<Prim> prims(n);
    for (std::uint32_t f = 0; f < n; ++f)
    {
        Prim& p = prims[f];
        p.box = Box::empty();
        for (const std::uint32_t v : triangles[f])
        {
            if (v >= positions.size())
                throw InvalidArgument("bvh: face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                                      " but there are only " + std::to_string(positions.size()));
            p.box.extend(positions[v].data());
        }
        for (int k = 0; k < 3; ++k)
            p.centroid[k] = p.box.lo[k] + p.box.hi[k];
        p.face = f;
    }

    // Typical SAH trees with leaf_size 4 have 0.55-0.7 n nodes; reserving
    // generously costs address space only, the surplus is trimmed below.
    const auto node_estimate = [&](std::size_t count) { return 3 * count / options.leaf_size + 16; };
    nodes_.reserve(node_estimate(n));
    const Range root = bound_range(prims.data(), 0, n);
    if (n < kParallelBuildThreshold)
    {
        depth_ = build_subtree(prims.data(), root, 1, options, nodes_);
    }
    else
    {
        // Split the root here; the left subtree is built in place on this
        // thread while a worker builds the right one, which is then appended
        // with its child indices shifted.
        const Split s = sah_split(prims.data(), root, options.bins);
        std::vector<Node> right_nodes;
        unsigned right_depth = 0;
        std::exception_ptr right_error;
        std::thread worker([&] {
            try
            {
                right_nodes.reserve(node_estimate(s.right.end - s.right.begin));
                right_depth = build_subtree(prims.data(), s.right, 2, options, right_nodes);
            }
            catch (...) // e.g. bad_alloc: rethrown on the calling thread
            {
                right_error = std::current_exception();
            }
        });
        unsigned left_depth = 0;
        try
        {
            nodes_.push_back(make_node(root.box, 0, 0));
            left_depth = build_subtree(prims.data(), s.left, 2, options, nodes_);
        }
        catch (...)
        {
            worker.join();
            throw;
        }
        worker.join();
        if (right_error)
            std::rethrow_exception(right_error);
        const auto offset = static_cast<std::uint32_t>(nodes_.size());
        nodes_[0].index = offset;
        for (Node node : right_nodes)
        {
            if (node.count == 0)
                node.index += offset;
            nodes_.push_back(node);
        }
        depth_ = std::max(left_depth, right_depth);
    }

    // Slot order is final: keep the face ids, drop the build records, then
    // copy the coordinates, so the three never coexist.
    face_ids_.resize(n);
    for (std::uint32_t s = 0; s < n; ++s)
        face_ids_[s] = prims[s].face;
    std::vector<Prim>().swap(prims);
    if (nodes_.capacity() - nodes_.size() > nodes_.size() / 8)
        nodes_.shrink_to_fit();

    tris_.resize(n);
    for (std::uint32_t s = 0; s < n; ++s)
    {
        const Triangle& t = triangles[face_ids_[s]];
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k)
                tris_[s].v[3 * c + k] = positions[t[c]][k];
    }
}

std::size_t TriangleBvh::memory_bytes() const
{
    return nodes_.capacity() * sizeof(Node) + tris_.capacity() * sizeof(PackedTriangle) +
           face_ids_.capacity() * sizeof(std::uint32_t);
}

namespace {

// Squared distance from q to an axis-aligned box (0 inside).
inline double box_sq_distance(const float* lo, const float* hi, const Eigen::Vector3d& q)
{
    double d = 0.0;
    for (int k = 0; k < 3; ++k)
    {
        const double e = std::max({static_cast<double>(lo[k]) - q[k], 0.0, q[k] - static_cast<double>(hi[k])});
        d += e * e;
    }
    return d;
}

} // namespace

BvhHit TriangleBvh::closest_point(const Eigen::Vector3d& q, double max_sq) const
{
    BvhHit hit;
    if (nodes_.empty())
        return hit;
    double best = max_sq;

    struct Pending
    {
        std::uint32_t node;
        double sq_distance;
    };
    std::array<Pending, kMaxDepth> stack;
    unsigned sp = 0;

    std::uint32_t ni = 0;
    if (!(box_sq_distance(nodes_[0].lo, nodes_[0].hi, q) < best))
        return hit;
    for (;;)
    {
        const Node& node = nodes_[ni];
        if (node.count > 0)
        {
            for (std::uint32_t s = node.index, e = node.index + node.count; s < e; ++s)
            {
                const float* v = tris_[s].v;
                const TriangleClosestPoint cp =
                    closest_point_on_triangle(q, Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5]),
                                              Eigen::Vector3d(v[6], v[7], v[8]));
                if (cp.sq_distance < best)
                {
                    best = cp.sq_distance;
                    hit.face = s; // translated to a face index at the end
                    hit.point = cp.point;
                    hit.barycentric = cp.barycentric;
                }
            }
        }
        else
        {
            std::uint32_t near = ni + 1, far = node.index;
            double d_near = box_sq_distance(nodes_[near].lo, nodes_[near].hi, q);
            double d_far = box_sq_distance(nodes_[far].lo, nodes_[far].hi, q);
            if (d_far < d_near)
            {
                std::swap(near, far);
                std::swap(d_near, d_far);
            }
            if (d_near < best)
            {
                if (d_far < best)
                    stack[sp++] = {far, d_far};
                ni = near;
                continue;
            }
        }
        // Pop the next pending node that can still hold something closer.
        for (;;)
        {
            if (sp == 0)
            {
                if (hit.face != BvhHit::kNoFace)
                {
                    hit.face = face_ids_[hit.face];
                    hit.sq_distance = best;
                }
                return hit;
            }
            const Pending p = stack[--sp];
            if (p.sq_distance < best)
            {
                ni = p.node;
                break;
            }
        }
    }
}

} // namespace meshres
