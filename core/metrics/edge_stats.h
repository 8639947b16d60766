// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Edge-length statistics: the paper's *mesh resolution* (the median edge
/// length) and *edge length spread* (upper minus lower quartile), Johnson &
/// Hebert 1998, §2 and Figure 2.

#include "core/indexed_mesh.h"
#include "core/surface_mesh.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace meshres {

/// Summary of a set of edge lengths (all lengths in the mesh's length unit).
///
/// Quantiles use linear interpolation between order statistics, Hyndman &
/// Fan (1996) type 7 (the default of R, NumPy and Excel's QUARTILE.INC): for
/// sorted x_0..x_{n-1}, Q(p) = x_k + (h - k)(x_{k+1} - x_k) with h = (n - 1)p,
/// k = floor(h).
struct EdgeLengthStats
{
    std::size_t count = 0; ///< number of edges; when 0 every other field is 0
    double min = 0.0;
    double q1 = 0.0;     ///< lower quartile, Q(0.25)
    double median = 0.0; ///< Q(0.5): the paper's mesh *resolution*
    double q3 = 0.0;     ///< upper quartile, Q(0.75)
    double max = 0.0;
    double mean = 0.0;
    double spread = 0.0; ///< q3 - q1: the paper's edge length *spread*

    /// spread / median, the scale-free evenness measure; 0 when median == 0.
    double relative_spread() const { return median > 0.0 ? spread / median : 0.0; }
};

/// Unique undirected edges of `mesh` as (i, j) vertex pairs with i < j, sorted.
/// An edge shared by several faces appears once; pairs with i == j (from faces
/// that repeat a vertex index) are not edges and are skipped.
/// \throws InvalidArgument if a face refers to a vertex index >= n_vertices().
std::vector<std::pair<std::uint32_t, std::uint32_t>> unique_edges(const IndexedMesh& mesh);

/// Length of every unique undirected edge (see unique_edges), in the order of
/// unique_edges, computed in double from the float positions.
/// \throws InvalidArgument if a face refers to a vertex index >= n_vertices().
std::vector<double> edge_lengths(const IndexedMesh& mesh);

/// Statistics of arbitrary lengths (need not be sorted). O(n) expected time.
/// Non-finite values are not rejected and make the result meaningless.
EdgeLengthStats edge_length_stats(std::span<const double> lengths);

/// Statistics of the unique undirected edges of `mesh`; `median` is its resolution.
/// \throws InvalidArgument if a face refers to a vertex index >= n_vertices().
EdgeLengthStats edge_length_stats(const IndexedMesh& mesh);

/// Statistics of the live edges of `mesh`: the same as of its to_indexed()
/// (every live edge bounds a live face), without building it or sorting
/// edges, in O(edges) expected time. Only `mean` may differ, in its last
/// bits (another summation order).
EdgeLengthStats edge_length_stats(const SurfaceMesh& mesh);

/// Type-7 quantile (see EdgeLengthStats) of `values` for p in [0, 1].
/// Reorders `values` (partial selection). Returns 0 for an empty vector.
/// \throws InvalidArgument if p is outside [0, 1].
double quantile_type7(std::vector<double>& values, double p);

} // namespace meshres
