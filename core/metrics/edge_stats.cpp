// Copyright meshres developers. MIT licence.
// Edge-length statistics (Johnson & Hebert 1998, §2): unique edges by sorting
// packed 64-bit keys, quantiles by selection (Hyndman & Fan 1996, type 7).
#include "core/metrics/edge_stats.h"

#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace meshres {

std::vector<std::pair<std::uint32_t, std::uint32_t>> unique_edges(const IndexedMesh& mesh)
{
    const std::size_t nv = mesh.positions.size();
    // One packed key (min << 32 | max) per face side; sorting keys is several
    // times faster and leaner than a map of pairs.
    std::vector<std::uint64_t> keys;
    keys.reserve(3 * mesh.triangles.size());
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    {
        const Triangle& t = mesh.triangles[f];
        for (int c = 0; c < 3; ++c)
        {
            const std::uint32_t i = t[c], j = t[(c + 1) % 3];
            if (i >= nv || j >= nv)
                throw InvalidArgument("face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(std::max(i, j)) + " but there are only " + std::to_string(nv));
            if (i == j)
                continue;
            keys.push_back(static_cast<std::uint64_t>(std::min(i, j)) << 32 | std::max(i, j));
        }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges(keys.size());
    for (std::size_t e = 0; e < keys.size(); ++e)
        edges[e] = {static_cast<std::uint32_t>(keys[e] >> 32), static_cast<std::uint32_t>(keys[e])};
    return edges;
}

std::vector<double> edge_lengths(const IndexedMesh& mesh)
{
    const auto edges = unique_edges(mesh);
    std::vector<double> lengths(edges.size());
    for (std::size_t e = 0; e < edges.size(); ++e)
        lengths[e] = (mesh.positions[edges[e].first].cast<double>() - mesh.positions[edges[e].second].cast<double>())
                         .norm();
    return lengths;
}

double quantile_type7(std::vector<double>& values, double p)
{
    if (!(p >= 0.0 && p <= 1.0))
        throw InvalidArgument("quantile: p must be in [0, 1], got " + std::to_string(p));
    if (values.empty())
        return 0.0;
    const double h = static_cast<double>(values.size() - 1) * p;
    const auto k = static_cast<std::size_t>(std::floor(h));
    const auto kth = values.begin() + static_cast<std::ptrdiff_t>(k);
    std::nth_element(values.begin(), kth, values.end());
    const double lo = *kth;
    if (k + 1 >= values.size())
        return lo;
    // After nth_element everything right of k is >= x_k, so x_{k+1} is their minimum.
    const double hi = *std::min_element(kth + 1, values.end());
    return lo + (h - static_cast<double>(k)) * (hi - lo);
}

EdgeLengthStats edge_length_stats(std::span<const double> lengths)
{
    EdgeLengthStats s;
    s.count = lengths.size();
    if (lengths.empty())
        return s;
    std::vector<double> v(lengths.begin(), lengths.end());
    const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
    s.min = *mn;
    s.max = *mx;
    double sum = 0.0;
    for (const double x : v)
        sum += x;
    s.mean = sum / static_cast<double>(v.size());
    s.median = quantile_type7(v, 0.5);
    s.q1 = quantile_type7(v, 0.25);
    s.q3 = quantile_type7(v, 0.75);
    s.spread = s.q3 - s.q1;
    return s;
}

EdgeLengthStats edge_length_stats(const IndexedMesh& mesh)
{
    const std::vector<double> lengths = edge_lengths(mesh);
    return edge_length_stats(std::span<const double>(lengths));
}

EdgeLengthStats edge_length_stats(const SurfaceMesh& mesh)
{
    std::vector<double> lengths;
    lengths.reserve(mesh.n_edges());
    for (std::uint32_t e = 0; e < mesh.edges_size(); ++e)
        if (!mesh.is_deleted(Edge(e)))
            lengths.push_back(mesh.edge_length(Edge(e)));
    return edge_length_stats(std::span<const double>(lengths));
}

} // namespace meshres
