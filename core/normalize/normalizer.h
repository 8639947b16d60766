// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Length normalization (Johnson & Hebert 1998, §2): edge splits and
/// collapses, ordered by accumulated shape change × edge-length weight, bring
/// the median edge length to L0 and shrink the spread of edge lengths while
/// the two-sided distance to the input stays below C_MAX.

#include "core/indexed_mesh.h"
#include "core/normalize/observer.h"
#include "core/normalize/shape_change.h"
#include "core/surface_mesh.h"

#include <cstddef>
#include <functional>
#include <vector>

namespace meshres {

/// What one run leaves for the next on the same mesh (a hierarchy's next
/// level): per face, the bound on its distance to the original input and the
/// normal of the input face it descends from. Indexed by face handle.
struct NormalizeState
{
    std::vector<float> face_bound;                 ///< a length, in mesh units
    std::vector<Eigen::Vector3f> reference_normal; ///< unit
};

/// Parameters of `normalize`. All lengths are in the mesh's units.
struct NormalizeOptions
{
    double resolution = 0;       ///< L0, the target median edge length; > 0
    double spread = 0;           ///< LD: edges in [L0 − LD/2, L0 + LD/2] are left alone; in (0, 2 L0)
    double max_shape_change = 0; ///< C_MAX: bound on the two-sided Hausdorff distance to the input; >= 0
    CollapseRules collapse;      ///< placement and geometric limits of collapses
    /// Refuse collapses that create an edge longer than L_MAX (an addition to
    /// the paper: without it a collapse can create an edge that is split
    /// again, and flat regions, whose collapses cost nothing, can cycle).
    bool collapse_keeps_edges_below_max = true;
    /// Rounds of (drain the split/collapse queue, then flip edges and relax
    /// vertices). 1 = the paper's algorithm alone; more rounds even out
    /// the mesh further, every flip under the same C_MAX bound.
    unsigned rounds = 5;
    /// Tangential relaxation between rounds (an addition to the paper, as in
    /// isotropic remeshing), every move under the same C_MAX bound.
    bool relax = true;
    /// Relaxation moves may raise a face's bound only up to this fraction of
    /// C_MAX, in [0, 1] (so that the bound C_MAX holds). Bounds add up along chains of moves (each takes the max over
    /// its fan plus its own change), far faster than the true distance does,
    /// so unlimited relaxation can leave little budget for collapses in later
    /// rounds or levels. Measured: 0.5 helps hierarchies slightly but costs
    /// evenness (fandisk iqr/median 0.273 -> 0.293), so the default is 1.
    double relax_budget = 1.0;
    /// Edges bending more than this (degrees between face normals) are
    /// features: they are never flipped and their vertices never relaxed,
    /// so creases and corners keep their place. Collapses along them remain
    /// governed by the shape-change bound, as in the paper.
    double feature_angle_deg = 30.0;
    /// A re-measured collapse is applied at once when its key W·C exceeds the
    /// best queued key by at most this fraction of C_MAX (0 = strictly
    /// best-first). Measured on a 300k-triangle sphere: 0.01 halves the run
    /// time (762k -> 280k measurements) with iqr/median 0.177 against 0.171.
    double order_tolerance = 0.01;
    /// Hard cap on applied operations (0 = none). Whatever it is, each
    /// round's queue drain also stops after 8 × E + 1024 operations, E the
    /// larger of its starting edges and the edges of the input's area in
    /// equilateral triangles of side L0 (at most kMaxRefinement² times the
    /// starting edges). Reached only by pathological input; the report says so.
    std::size_t max_operations = 0;
    MeshOpObserver* observer = nullptr;
    /// When set: read as the starting state if it matches the mesh (else the
    /// run starts fresh, the mesh being its own input), written back at the
    /// end. Lets successive runs keep one bound against the first input.
    NormalizeState* state = nullptr;
    /// Called every ~65k operations with (operations so far, queue size).
    std::function<void(std::size_t, std::size_t)> progress;
};

/// What `normalize` did.
struct NormalizeReport
{
    std::size_t splits = 0;
    std::size_t collapses = 0;
    std::size_t flips = 0;
    std::size_t moves = 0;               ///< tangential relaxation moves
    unsigned rounds = 0;                 ///< queue drains run (see NormalizeOptions::rounds)
    std::size_t evaluations = 0;         ///< collapse measures computed
    std::size_t refused_collapses = 0;   ///< evaluations that found the collapse invalid or over C_MAX
    /// Refusals by reason, indexed by CollapseRefusal (0 = over C_MAX).
    std::size_t refused_by_reason[6] = {0, 0, 0, 0, 0, 0};
    double max_accumulated_shape_change = 0; ///< bound on the distance to the input (the first one when
                                             ///< a state is carried), <= C_MAX but for split roundings
    bool operation_cap_reached = false;
    double seconds = 0;
};

/// How far below the mesh's median edge length a target resolution may be
/// (16: up to 256 times the faces, which normalize() also checks by area).
/// Further, splits pile up in the same fans.
inline constexpr double kMaxRefinement = 16;

/// Normalizes `mesh` in place.
/// \pre mesh is a valid SurfaceMesh (see build_surface_mesh).
/// \throws InvalidArgument if resolution or spread is not positive and finite,
///         spread is not below 2 × resolution (L_MIN would be <= 0),
///         max_shape_change is negative or NaN, relax_budget is outside
///         [0, 1], order_tolerance is negative or not finite,
///         collapse.hybrid_min_angle_deg is outside [0, 60], or resolution is
///         more than kMaxRefinement times below the mesh's median edge length
///         (estimated from a sample of about 4,096 edges) or would make more
///         than kMaxRefinement² times its faces of its area (counted in
///         equilateral triangles of side L0).
/// The result is deterministic: the same mesh and options give the same
/// output, bit for bit, on any platform with IEEE double arithmetic, built
/// without FMA contraction (the library is, -ffp-contract=off) and with a
/// libm whose exp and cos round alike (they are not correctly rounded
/// everywhere).
///
/// Accumulated shape change (§2.5) is kept per face as a rigorous bound b(f)
/// on the distance between f and the input, in both directions: a collapse
/// gives every face of the new star max(b over EdgeStar) + D, where D bounds
/// the distance between EdgeStar and VertexStar; a split's faces inherit
/// their parent's b plus the float32 rounding of the midpoint (the paper's
/// split changes nothing; a stored one moves by up to half a unit in the
/// last place of its coordinates). An edge's C is that post-collapse value,
/// so C <= C_MAX enforces the user's promise: by the triangle inequality the
/// final mesh is within max b of the input, which is <= C_MAX but for the
/// roundings of splits after a face's last collapse (splits are never
/// refused: each adds at most about 5e-8 of the coordinates' magnitude).
/// (The paper adds D to per-edge totals, which misses error carried by faces
/// of the star whose edges were not in the previous VertexStar.)
NormalizeReport normalize(SurfaceMesh& mesh, const NormalizeOptions& options);

/// Options with lengths relative to `input`, as the command line states them
/// ("2x", "0.1%"): L0 = `resolution_factor` × its median edge length,
/// LD = L0 / 2, C_MAX = `diagonal_fraction` × its bounding-box diagonal.
NormalizeOptions relative_normalize_options(const IndexedMesh& input, double resolution_factor,
                                            double diagonal_fraction);

/// The edge-length weight of equation (6), W = exp(−(l − L0)² / LD²), with
/// the square the printed equation lost.
double edge_length_weight(double length, double resolution, double spread);

} // namespace meshres
