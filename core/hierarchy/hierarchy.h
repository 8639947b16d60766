// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The multiresolution hierarchy of Johnson & Hebert §4: level 0 normalizes
/// the input to L0, and level k normalizes level k−1 to 2^k·L0 (spread
/// 2^k·LD), so that the resolution doubles per level. The accumulated shape
/// change is carried from level to level, so level k stays within C_k of
/// the *input*. One op log spans all levels; a level is a prefix of it.

#include "core/indexed_mesh.h"
#include "core/metrics/edge_stats.h"
#include "core/normalize/normalizer.h"
#include "core/oplog/op_log.h"

#include <cstddef>
#include <vector>

namespace meshres {

/// Parameters of `build_hierarchy`. Lengths are absolute, in mesh units.
struct HierarchyOptions
{
    double resolution = 0;       ///< L0 of level 0; > 0
    double spread = 0;           ///< LD of level 0; > 0
    double max_shape_change = 0; ///< C_0; level k allows C_k = C_0 · growth^k
    /// C_k grows with the square of the level's resolution by default
    /// (×4 per level): a chord of length L across a surface of curvature κ
    /// strays κL²/8 from it, so edges twice as long on the same curved
    /// surface need four times the distance. With ×2 (linear) the curved
    /// parts cannot coarsen and the median stops doubling: measured on a
    /// 72k-triangle bumpy sphere, ratios 1.75, 1.55, 1.49 with ×2 against
    /// 2.005, 1.997, 2.021 with ×4 (tools/bench/bench_hierarchy).
    double shape_change_growth = 4.0; ///< > 0
    /// Levels to build, at most (>= 1); fewer when a level is too small to go on (min_faces).
    unsigned max_levels = 8;
    /// Stop after a level with fewer faces than this, or that could not
    /// coarsen its predecessor (no collapse applied): it is too small to go on.
    std::size_t min_faces = 100;
    bool measure_hausdorff = true; ///< measure each level against the input (dense sampling)
    /// Level 0 takes NormalizeOptions::rounds (flips and relaxation between
    /// rounds make the even sampling); levels 1 and up take these. 1, the
    /// default, is the paper's algorithm alone. A coarse level starts from a
    /// level already even, where more rounds barely even it further, and
    /// every flip and relaxation move they make is a record a stream must
    /// undo: measured on the nine shared meshes at 14 bits (README), one round
    /// instead of 5 made the levels' stream 6–21% smaller, and left them about
    /// as even on all but the cylinder.
    unsigned coarse_rounds = 1;
    NormalizeOptions normalize; ///< rules, rounds of level 0, ...; lengths and observer are set per level
};

struct HierarchyLevel
{
    double resolution_target = 0, spread_target = 0, max_shape_change = 0; ///< L_k, LD_k, C_k
    std::size_t op_end = 0;   ///< records [0, op_end) of the log reach this level
    std::size_t vertices = 0, faces = 0;
    EdgeLengthStats edges;    ///< measured resolution (median), spread, ...
    double bound = 0;         ///< the normalizer's bound on the distance to the input
    double hausdorff = -1;    ///< measured two-sided distance to the input (-1 if not measured)
};

struct Hierarchy
{
    IndexedMesh input;
    OpLog log;
    std::vector<HierarchyLevel> levels;
};

/// Options with lengths relative to `input`, as the command line's defaults
/// give them: L0 = 2 × its median edge length, LD = L0 / 2, C_0 =
/// `diagonal_fraction` × its bounding-box diagonal, at most `levels` levels.
HierarchyOptions relative_hierarchy_options(const IndexedMesh& input, double diagonal_fraction, unsigned levels);

/// Builds the levels. \pre input as for build_surface_mesh.
/// \throws InvalidArgument on non-positive L0 or LD, negative C_0, a
///        shape_change_growth not positive and finite, max_levels of 0, as
///        normalize() on a level's options (e.g. a target more than
///        kMaxRefinement times below the mesh's resolution), or when a level
///        stops at the normalizer's operation cap (NormalizeOptions::max_operations).
Hierarchy build_hierarchy(const IndexedMesh& input, const HierarchyOptions& options);

/// Level k's mesh, replayed from the input: bit-identical to the level built.
/// \throws InvalidArgument if k is out of range.
IndexedMesh extract_level(const Hierarchy& hierarchy, std::size_t k);

} // namespace meshres
