// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The shape-change measure of an edge collapse (Johnson & Hebert 1998, §2.3–2.4)
/// and the placement of the new vertex (their equation 4).
///
/// The paper measures D(M1, M2) (eqs. 2–3) between EdgeStar(e) and
/// VertexStar(v) from vertex-to-face distances only. That misses maxima
/// inside faces (the distance to a triangle set is not convex), so it is not
/// an upper bound. We compute instead a rigorous upper bound on the two-sided
/// Hausdorff distance between the two stars: both are projected along the
/// star's mean normal, where each must be a graph (no fold, no flipped face),
/// and the vertical gap |z_old − z_new| is evaluated at every vertex of the
/// overlay of the two projected triangulations (the vertices of both stars
/// and every crossing of an old edge with a new edge). The gap is linear on
/// each overlay cell, so its maximum over the star is attained there, and the
/// vertical correspondence is a bijection, which bounds the Hausdorff
/// distance both ways. In flat regions the bound is exactly zero, as the
/// paper wants; across creases it exceeds the true distance by at most
/// 1/cos of the angle between the crease faces and the projection direction.
/// On a boundary collapse the projected domains differ by thin slivers; points
/// there are measured by exact point-to-triangle distance (the paper's rule).

#include "core/surface_mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace meshres {

/// Where the vertex produced by a collapse goes.
enum class CollapsePlacement
{
    /// Equation (4): the mean of the projections of the edge midpoint onto the
    /// planes of the EdgeStar faces. Falls back to the midpoint when no face
    /// has a usable normal or the result strays more than one edge length.
    plane_projection,
    /// The edge midpoint (the paper's Figure 6 baseline).
    midpoint,
    /// A half-edge collapse: the vertex stays at one endpoint, the one of the
    /// two that bounds the shape change lower; equation (4) when neither is
    /// allowed and at least one was refused because a new edge would be
    /// too long. Not the paper's: it
    /// lets a progressive stream code most positions once, as progressive mesh
    /// coders do, because coarser levels then mostly keep finer positions.
    endpoint,
    /// A half-edge collapse as `endpoint` when its new faces keep their
    /// smallest angle at least min(CollapseRules::hybrid_min_angle_deg, the
    /// smallest angle equation (4)'s new faces would have); equation (4)
    /// otherwise. Not the paper's: a stream then codes most positions once,
    /// as with `endpoint`, while the thin faces half-edge collapses make (an
    /// endpoint's spokes reach across the removed vertex's fan) go to
    /// equation (4).
    hybrid,
};

/// Geometric validity limits for a collapse.
struct CollapseRules
{
    CollapsePlacement placement = CollapsePlacement::plane_projection;
    /// A collapse is refused when any face of the new star turns its normal by
    /// more than this angle (degrees) from the same face before the collapse.
    double max_normal_change_deg = 45.0;
    /// A collapse is refused when twice the area of a new face (the norm of
    /// its cross product) is below this fraction of the squared longest
    /// edge of the star (zero-area guard).
    double min_relative_area = 1e-10;
    /// Refine equation (4)'s point along the projection direction to the
    /// height that minimises the shape-change bound (interior collapses;
    /// the bound is convex in that height). An addition to the paper; off by
    /// default: measured 2-4% fewer faces for about twice the time.
    bool optimize_height = false;
    /// A collapse is refused when it creates an edge longer than this
    /// (absolute length; infinity disables). The normalizer sets L_MAX so that
    /// a collapse never creates an edge that must be split again.
    double max_new_edge_length = std::numeric_limits<double>::infinity();
    /// CollapsePlacement::hybrid: a half-edge collapse whose new faces keep
    /// every angle at least this large (degrees) is taken without comparing
    /// it with equation (4). Measured on the shared meshes: 15 gives 14-bit
    /// levels 2.5-6.3% smaller and level 0 more faces with an angle under 20
    /// degrees (camel 7.1% -> 8.8%, equation (4): 5.9%).
    double hybrid_min_angle_deg = 20.0;
};

/// Why a collapse was refused.
enum class CollapseRefusal : std::uint8_t
{
    none,
    topology,       ///< SurfaceMesh::is_collapse_ok failed (link condition, hole, ...)
    long_edge,      ///< a new edge would exceed max_new_edge_length
    fold,           ///< a star is not a graph over the mean plane (folded or flipped face)
    normal_change,  ///< a face normal would turn more than max_normal_change_deg
    degenerate,     ///< a new face would have (near) zero area
};

/// The outcome of evaluating one collapse.
struct CollapseCandidate
{
    Halfedge halfedge;         ///< from_vertex is removed, to_vertex is kept
    Eigen::Vector3f position;  ///< where the kept vertex goes (float32, as stored)
    double shape_change = std::numeric_limits<double>::infinity(); ///< upper bound on D(EdgeStar, VertexStar)
    bool ok = false;           ///< false: topology or geometry forbids the collapse
    CollapseRefusal refusal = CollapseRefusal::topology;
};

/// Reusable buffers so that evaluation allocates nothing in the steady state.
struct ShapeChangeScratch
{
    std::vector<Vertex> ring;
    std::vector<Face> old_faces;
    std::vector<Eigen::Vector3d> pts;
    std::vector<Eigen::Vector2d> uv;
    std::vector<double> z;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> stamp; // vertex -> (generation, local index)
    std::uint32_t generation = 0;
};

/// Evaluates collapsing edge `e`: chooses the direction (an interior vertex
/// collapses into a boundary one), the new position, checks topology
/// (`SurfaceMesh::is_collapse_ok`) and geometry (`CollapseRules`), and bounds
/// the shape change. Never modifies the mesh.
/// `reference_normals`, when not empty, holds per face the unit normal of the
/// input face it descends from; a collapse is also refused when a new face
/// turns more than 90° from it, so that small turns cannot add up to a flip.
CollapseCandidate evaluate_collapse(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                                    ShapeChangeScratch& scratch,
                                    const std::vector<Eigen::Vector3f>& reference_normals = {});

/// The outcome of evaluating an edge flip.
struct FlipCandidate
{
    bool ok = false;
    double shape_change = std::numeric_limits<double>::infinity(); ///< bound on D(before, after)
};

/// Evaluates flipping interior edge e: topology (`SurfaceMesh::is_flip_ok`),
/// the same geometric rules as a collapse (no fold, no face turning more
/// than the limit or more than 90° from its reference normal, no zero area),
/// and the exact vertical-overlay bound, which for a flip is the gap between
/// the two diagonals where they cross in projection.
FlipCandidate evaluate_flip(const SurfaceMesh& mesh, Edge e, const CollapseRules& rules,
                            const std::vector<Eigen::Vector3f>& reference_normals = {});

/// The outcome of evaluating a vertex move.
struct MoveCandidate
{
    bool ok = false;
    double shape_change = std::numeric_limits<double>::infinity(); ///< bound on D(before, after)
};

/// Evaluates moving interior vertex v to `target` (tangential relaxation):
/// the same rules and vertical-overlay bound as a collapse, over the one-ring.
/// Boundary vertices are refused (the boundary curve is kept).
MoveCandidate evaluate_move(const SurfaceMesh& mesh, Vertex v, const Eigen::Vector3f& target,
                            const CollapseRules& rules, ShapeChangeScratch& scratch,
                            const std::vector<Eigen::Vector3f>& reference_normals = {});

} // namespace meshres
