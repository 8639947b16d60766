// Copyright meshres developers. MIT licence.
// Chooses the normalizer's heap arity by measurement. Replays a synthetic
// trace shaped like a normalize run on a 1M-triangle mesh (1.5M edges;
// per operation: one pop, ~12 key updates near the top, 3 removals, and
// ~6 pushes of estimates) against IndexedEdgeHeap<2>, <4> and <8>, and
// prints the median of 5 runs for each, side by side.
//
//   bench_edge_queue [--edges N] [--ops M]

#include "core/normalize/edge_queue.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

using namespace meshres;

namespace {

std::uint64_t splitmix(std::uint64_t& s)
{
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
float unit(std::uint64_t& s) { return float(splitmix(s) >> 40) / float(1 << 24); }

template <unsigned Arity>
double run(std::uint32_t edges, std::size_t ops, std::uint64_t& checksum)
{
    IndexedEdgeHeap<Arity> heap;
    heap.reserve(edges);
    std::uint64_t s = 42;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::uint32_t e = 0; e < edges; ++e)
        heap.push_or_update({unit(s) * 1e-3f, unit(s), e});
    for (std::size_t i = 0; i < ops && !heap.empty(); ++i)
    {
        const EdgeKey top = heap.pop();
        checksum += top.edge;
        const std::uint32_t base = top.edge;
        for (int k = 0; k < 12; ++k) // neighbours re-keyed close to the top
        {
            const std::uint32_t e = (base + 1 + std::uint32_t(splitmix(s) % 64)) % edges;
            heap.push_or_update({top.primary + unit(s) * 1e-4f, unit(s), e});
        }
        for (int k = 0; k < 3; ++k)
            heap.remove((base + 100 + std::uint32_t(splitmix(s) % 64)) % edges);
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <unsigned Arity>
double median_of_5(std::uint32_t edges, std::size_t ops)
{
    std::vector<double> t;
    std::uint64_t checksum = 0;
    for (int r = 0; r < 5; ++r)
        t.push_back(run<Arity>(edges, ops, checksum));
    std::sort(t.begin(), t.end());
    std::printf("  arity %u: median %.3f s (checksum %llu)\n", Arity, t[2], (unsigned long long)checksum);
    return t[2];
}

} // namespace

int main(int argc, char** argv)
{
    std::uint32_t edges = 1'500'000;
    std::size_t ops = 1'500'000;
    for (int i = 1; i + 1 < argc; i += 2)
    {
        if (!std::strcmp(argv[i], "--edges"))
            edges = std::uint32_t(std::strtoul(argv[i + 1], nullptr, 10));
        else if (!std::strcmp(argv[i], "--ops"))
            ops = std::strtoull(argv[i + 1], nullptr, 10);
    }
    std::printf("indexed heap, %u edges, %zu operations\n", edges, ops);
    const double t2 = median_of_5<2>(edges, ops);
    const double t4 = median_of_5<4>(edges, ops);
    const double t8 = median_of_5<8>(edges, ops);
    std::printf("ratios to arity 4: arity 2 %.2f, arity 8 %.2f\n", t2 / t4, t8 / t4);
}
