// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Two-sided Hausdorff distance between triangle meshes by exact
/// point-to-surface queries (BVH) at vertices, edge midpoints and stratified
/// area-proportional samples, refined until the maximum stops growing —
/// the measurement Metro performs (Cignoni, Rocchini & Scopigno, "Metro:
/// measuring error on simplified surfaces", Computer Graphics Forum 17(2), 1998).

#include "core/geometry/bvh.h"
#include "core/indexed_mesh.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace meshres {

/// Sampling parameters. Results depend only on these and the meshes (not on
/// the thread count), except for the last bits of the means.
struct HausdorffOptions
{
    /// Seed of the deterministic sample generator (splitmix64).
    std::uint64_t seed = 0x6d657368726573ull;
    /// Stop adding sample rounds when a round raises the maximum by less than
    /// this fraction of it.
    double tolerance = 1e-4;
    /// First round size is max(F, min_samples) face samples; every later round
    /// adds as many as were taken so far (the total doubles).
    std::size_t min_samples = 10'000;
    /// Cap on the face samples per direction; 0 means max(8 F, 1'000'000).
    /// The first round always takes at least one sample per face.
    std::size_t max_samples = 0;
    /// false: vertices and edge midpoints only (cheap, but misses maxima inside faces).
    bool sample_faces = true;
    /// Hill-climb inside the face of the farthest sample to sharpen the maximum
    /// (every evaluated point lies on the mesh, so this never overestimates).
    bool refine = true;
    /// Worker threads; 0 = hardware concurrency.
    unsigned threads = 0;
};

/// One direction, from X to Y: sup over x in X of d(x, Y), estimated from below.
struct DirectedHausdorff
{
    double max = 0.0;  ///< largest distance found (length unit of the meshes)
    /// Area-weighted mean of d(x, Y) over X, (1/|X|) ∫_X d(x, Y) dA, estimated
    /// from the face samples (stratified per face, weighted by face area).
    /// Without face sampling, the plain mean over vertices and edge midpoints.
    double mean = 0.0;
    Eigen::Vector3d where = Eigen::Vector3d::Zero();   ///< the point of X at distance `max`
    Eigen::Vector3d closest = Eigen::Vector3d::Zero(); ///< its closest point on Y
    std::size_t face_samples = 0; ///< area samples taken
    std::size_t queries = 0;      ///< all point-to-surface queries (vertices, midpoints, samples, refinement)
    unsigned rounds = 0;          ///< sampling rounds run
};

/// Two-sided result. Distances in the meshes' length unit.
struct HausdorffResult
{
    double distance = 0.0;    ///< max(a_to_b, b_to_a): the Hausdorff distance
    double a_to_b = 0.0;      ///< sup over a of d(a, B)
    double b_to_a = 0.0;      ///< sup over b of d(b, A)
    double mean_a_to_b = 0.0; ///< see DirectedHausdorff::mean
    double mean_b_to_a = 0.0;
    std::size_t samples = 0;  ///< point-to-surface queries in both directions
    /// Where `distance` is attained: on A when a_to_b >= b_to_a, else on B.
    Eigen::Vector3d where = Eigen::Vector3d::Zero();
    DirectedHausdorff forward;  ///< A to B in full
    DirectedHausdorff backward; ///< B to A in full
};

/// Directed distance from `from` to `to`, reusing a BVH built over `to`.
///
/// Evaluates, exactly (closest point on triangle): every vertex of `from`
/// referenced by a face, the midpoint of every edge, then rounds of
/// stratified random samples (every face at least one per round, the rest in
/// proportion to area) until the maximum changes by less than
/// `options.tolerance` relative or the sample cap is hit, then refines the
/// farthest sample. The result is a lower bound of the true directed
/// Hausdorff distance that is exact when the maximum is at a vertex or edge
/// midpoint and otherwise converges with the sample density.
/// \throws InvalidArgument if either mesh has no face, if `to_bvh` has a different
///         face count than `to`, for out-of-range vertex indices or bad options.
DirectedHausdorff directed_hausdorff(const IndexedMesh& from, const IndexedMesh& to, const TriangleBvh& to_bvh,
                                     const HausdorffOptions& options = {});

/// Two-sided Hausdorff distance (builds one BVH per mesh; ~60 bytes per face).
/// \throws InvalidArgument as directed_hausdorff.
HausdorffResult hausdorff(const IndexedMesh& a, const IndexedMesh& b, const HausdorffOptions& options = {});

/// Length of the diagonal of the axis-aligned bounding box of the vertices
/// referenced by faces (of all positions when there are no faces); 0 for an
/// empty mesh. The usual scale for reporting Hausdorff distances as a percentage.
/// \throws InvalidArgument for out-of-range vertex indices.
double bbox_diagonal(const IndexedMesh& mesh);

} // namespace meshres
