// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// A bounding volume hierarchy over a triangle soup for closest-point
/// queries (point-to-surface distance).
///
/// Built top-down with binned surface-area-heuristic splits (Wald, "On fast
/// Construction of SAH-based Bounding Volume Hierarchies", IEEE Symposium on
/// Interactive Ray Tracing 2007), falling back to object-median splits when
/// the SAH cannot separate the primitives or the tree gets deep. Nodes live
/// in one flat depth-first array (the left child directly follows its
/// parent), leaves hold up to `leaf_size` triangles whose float coordinates
/// are copied in leaf order so a query touches contiguous memory and the BVH
/// does not keep a reference to the mesh.
///
/// Memory: 32 bytes per node (~0.5–0.8 nodes per triangle) plus 40 bytes per
/// triangle, i.e. roughly 56–66 bytes per input triangle once built; the
/// build peaks at about 70 bytes per triangle.

#include "core/indexed_mesh.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace meshres {

namespace detail {
/// A BVH node: bounds plus either a triangle range (leaf) or the right child.
struct BvhNode
{
    float lo[3];
    float hi[3];
    std::uint32_t index; ///< leaf: first slot; interior: right child (left child is this + 1)
    std::uint32_t count; ///< leaf: number of triangles (> 0); interior: 0
};
} // namespace detail

/// Build parameters for TriangleBvh.
struct BvhOptions
{
    /// Maximum triangles per leaf (1..255). Small leaves mean more nodes
    /// (32 bytes each) but fewer triangle tests per visited leaf.
    unsigned leaf_size = 4;
    /// SAH bins per split (2..64); 16 is the usual quality/speed balance.
    unsigned bins = 16;
};

/// Result of TriangleBvh::closest_point.
struct BvhHit
{
    static constexpr std::uint32_t kNoFace = std::numeric_limits<std::uint32_t>::max();

    /// Squared distance to `point` (length unit squared); +inf when nothing was found.
    double sq_distance = std::numeric_limits<double>::infinity();
    /// Index into the triangle array the BVH was built from, or kNoFace.
    std::uint32_t face = kNoFace;
    /// Closest point on that face (undefined when face == kNoFace).
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    /// Barycentric coordinates of `point` with respect to the face's corners, in order.
    Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();

    bool found() const { return face != kNoFace; }
};

/// Closest-point acceleration structure over the faces of a triangle mesh.
/// Immutable after construction; `closest_point` is const and thread-safe.
class TriangleBvh
{
public:
    /// An empty BVH: every query returns a hit with found() == false.
    TriangleBvh() = default;

    /// Builds over all faces of `mesh` (degenerate faces included; they are
    /// handled exactly by closest_point_on_triangle). Copies what it needs:
    /// `mesh` may be destroyed afterwards.
    /// \throws InvalidArgument if a triangle refers to a vertex index >= n_vertices(),
    ///         if there are >= 2^32 - 1 faces, or if options are out of range.
    explicit TriangleBvh(const IndexedMesh& mesh, const BvhOptions& options = {});

    /// Same, from raw arrays. Face indices reported by queries are indices into `triangles`.
    /// \throws InvalidArgument as above.
    TriangleBvh(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
                const BvhOptions& options = {});

    /// Closest point on the surface to `q`, considering only points strictly
    /// closer than sqrt(max_sq). Pass a known upper bound (e.g. the distance to
    /// a nearby face) as `max_sq` to prune more; if nothing is strictly closer
    /// the hit has found() == false. Coordinates in the mesh's length unit.
    /// Ties between faces at the same distance are resolved arbitrarily.
    BvhHit closest_point(const Eigen::Vector3d& q,
                         double max_sq = std::numeric_limits<double>::infinity()) const;

    std::size_t n_faces() const { return face_ids_.size(); }
    std::size_t n_nodes() const { return nodes_.size(); }
    bool empty() const { return face_ids_.empty(); }
    /// Depth of the tree (root alone = 1); queries keep at most this many pending nodes.
    unsigned depth() const { return depth_; }
    /// Heap bytes owned by this object.
    std::size_t memory_bytes() const;

private:
    using Node = detail::BvhNode;
    struct PackedTriangle
    {
        float v[9]; ///< a, b, c
    };
    static_assert(sizeof(Node) == 32);
    static_assert(sizeof(PackedTriangle) == 36);

    void build(std::span<const Eigen::Vector3f> positions, std::span<const Triangle> triangles,
               const BvhOptions& options);

    std::vector<Node> nodes_;
    std::vector<PackedTriangle> tris_;       ///< triangle coordinates in leaf order
    std::vector<std::uint32_t> face_ids_;    ///< original face index per slot
    unsigned depth_ = 0;
};

} // namespace meshres
