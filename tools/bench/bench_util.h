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

#include <sched.h>

namespace meshres::bench_util {

/// Keeps the process on the CPU it runs on and returns that CPU (-1 if the
/// system refuses). Measured on this 2-vCPU machine: femur replays at
/// 3.7-3.97 M records/s pinned to either CPU, but at 2.2-3.9 M unpinned,
/// when the scheduler moves the run to the other CPU and its cold caches.
inline int pin_to_current_cpu()
{
    const int cpu = sched_getcpu();
    if (cpu < 0)
        return -1;
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    return sched_setaffinity(0, sizeof set, &set) == 0 ? cpu : -1;
}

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
