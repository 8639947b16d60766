// Copyright meshres developers. MIT licence.
// Hierarchy of normalized meshes (Johnson & Hebert 1998, §4): each level
// doubles the target resolution of the previous one.

#include "core/hierarchy/hierarchy.h"

#include "core/error.h"
#include "core/metrics/hausdorff.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace meshres {

HierarchyOptions relative_hierarchy_options(const IndexedMesh& input, double diagonal_fraction, unsigned levels)
{
    const NormalizeOptions n = relative_normalize_options(input, 2.0, diagonal_fraction);
    HierarchyOptions o;
    o.resolution = n.resolution;
    o.spread = n.spread;
    o.max_shape_change = n.max_shape_change;
    o.max_levels = levels;
    return o;
}

Hierarchy build_hierarchy(const IndexedMesh& input, const HierarchyOptions& options)
{
    if (!(options.resolution > 0) || !(options.spread > 0) || !(options.max_shape_change >= 0))
        throw InvalidArgument("hierarchy: resolution and spread must be positive, max shape change >= 0");
    if (!(options.shape_change_growth > 0) || !std::isfinite(options.shape_change_growth))
        throw InvalidArgument("hierarchy: shape_change_growth must be positive and finite");
    if (options.max_levels < 1)
        throw InvalidArgument("hierarchy: max_levels must be at least 1");
    Hierarchy h;
    h.input = input;
    SurfaceMesh mesh = build_surface_mesh(input);
    NormalizeState state;
    for (unsigned k = 0; k < options.max_levels; ++k)
    {
        const double scale = std::ldexp(1.0, int(k));
        NormalizeOptions o = options.normalize;
        o.resolution = scale * options.resolution;
        o.spread = scale * options.spread;
        o.max_shape_change = options.max_shape_change * std::pow(options.shape_change_growth, double(k));
        if (k > 0)
            o.rounds = std::max(1u, options.coarse_rounds);
        o.observer = &h.log;
        o.state = &state;
        const NormalizeReport r = normalize(mesh, o);
        // The cap stops a target far below the mesh's resolution; the next
        // level would then refine again (twice the target is still far
        // below), growing the mesh level by level instead of coarsening it.
        // The median it started from is measured already (the previous
        // level's), or is the input's: no sort of every edge per level.
        if (r.operation_cap_reached)
        {
            const double before = k == 0 ? edge_length_stats(input).median : h.levels.back().edges.median;
            char why[160];
            std::snprintf(why, sizeof why, "the target resolution %g is too far below the mesh's (median edge %g)",
                          o.resolution, before);
            throw InvalidArgument("level " + std::to_string(k) + ": the normalizer stopped at its operation cap: " + why);
        }

        HierarchyLevel level;
        level.resolution_target = o.resolution;
        level.spread_target = o.spread;
        level.max_shape_change = o.max_shape_change;
        level.op_end = h.log.size();
        level.bound = r.max_accumulated_shape_change;
        const IndexedMesh m = mesh.to_indexed();
        level.vertices = m.n_vertices();
        level.faces = m.n_faces();
        level.edges = edge_length_stats(mesh);
        if (options.measure_hausdorff)
            level.hausdorff = hausdorff(m, input).distance;
        h.levels.push_back(level);
        if (level.faces < options.min_faces || (k > 0 && r.collapses == 0))
            break;
    }
    return h;
}

IndexedMesh extract_level(const Hierarchy& h, std::size_t k)
{
    if (k >= h.levels.size())
        throw InvalidArgument("level " + std::to_string(k) + " does not exist (the hierarchy has " +
                              std::to_string(h.levels.size()) + ")");
    SurfaceMesh mesh = build_surface_mesh(h.input);
    h.log.apply(mesh, 0, h.levels[k].op_end);
    return mesh.to_indexed();
}

} // namespace meshres
