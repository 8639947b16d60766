// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// What the benchmark programs share: how they load a mesh and the relative
/// hierarchy settings they measure with.

#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/repair.h"

#include <filesystem>

namespace meshres::bench_util {

/// A mesh file as the benchmarks measure it: read, then repaired.
/// \throws InputError as read_mesh does.
inline IndexedMesh read_repaired(const std::filesystem::path& path)
{
    IndexedMesh m = read_mesh(path);
    repair(m);
    return m;
}

/// relative_hierarchy_options() without Hausdorff measurement (the
/// benchmarks time the build).
inline HierarchyOptions relative_hierarchy_options(const IndexedMesh& in, double c0_fraction, unsigned levels)
{
    HierarchyOptions o = meshres::relative_hierarchy_options(in, c0_fraction, levels);
    o.measure_hausdorff = false;
    return o;
}

} // namespace meshres::bench_util
