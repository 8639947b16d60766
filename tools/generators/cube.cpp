// Copyright meshres developers. MIT licence.
// The polyhedral test object of Johnson & Hebert 1998, Figs 9–10: a cube whose
// faces are quad grids. The vertices are the surface points of an
// (n+1)³ lattice, numbered slab by slab so no (n+1)³ table is needed.

#include "tools/generators/detail.h"
#include "tools/generators/generators.h"

#include <array>
#include <numeric>
#include <utility>

namespace meshres::gen {
namespace {

constexpr const char* kWho = "make_cube";

/// Grid-line coordinates along one axis: n+1 increasing values from -half to
/// half. Uneven: interval widths are a seeded permutation of a linear ramp
/// 1 … ratio, so widest/narrowest is exactly `ratio`.
std::vector<float> axis_ticks(int n, double half, bool uneven, double ratio, detail::Rng& rng)
{
    std::vector<double> width(static_cast<std::size_t>(n), 1.0);
    if (uneven && n > 1) {
        std::vector<int> rank(static_cast<std::size_t>(n));
        std::iota(rank.begin(), rank.end(), 0);
        for (int i = n - 1; i > 0; --i) // Fisher–Yates
            std::swap(rank[static_cast<std::size_t>(i)], rank[rng.below(static_cast<std::uint32_t>(i + 1))]);
        for (int i = 0; i < n; ++i)
            width[static_cast<std::size_t>(i)] = 1.0 + (ratio - 1.0) * rank[static_cast<std::size_t>(i)] / (n - 1);
    }
    const double total = std::accumulate(width.begin(), width.end(), 0.0);
    std::vector<float> ticks(static_cast<std::size_t>(n) + 1);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        ticks[static_cast<std::size_t>(i)] = static_cast<float>(-half + 2.0 * half * sum / total);
        sum += width[static_cast<std::size_t>(i)];
    }
    ticks[static_cast<std::size_t>(n)] = static_cast<float>(half); // exact, not rounded from the sum
    return ticks;
}

/// Numbering of the surface points of the lattice {0..n}³: the full bottom
/// slab k = 0, then a ring of 4n points per interior slab, then the top slab.
struct SurfaceLattice
{
    std::uint32_t n;

    std::uint32_t slab() const { return (n + 1) * (n + 1); }
    std::uint32_t count() const { return 2 * slab() + (n - 1) * 4 * n; }

    /// Position of (i, j) on the boundary of the (n+1)² square, walking
    /// counter-clockwise from (0, 0).
    std::uint32_t ring(std::uint32_t i, std::uint32_t j) const
    {
        if (j == 0)
            return i; // i in [0, n)
        if (i == n)
            return n + j; // j in [0, n)
        if (j == n)
            return 2 * n + (n - i); // i in (0, n]
        return 3 * n + (n - j);     // i == 0, j in (0, n]
    }
    /// Inverse of ring().
    std::pair<std::uint32_t, std::uint32_t> ring_point(std::uint32_t p) const
    {
        if (p < n)
            return {p, 0};
        if (p < 2 * n)
            return {n, p - n};
        if (p < 3 * n)
            return {n - (p - 2 * n), n};
        return {0, n - (p - 3 * n)};
    }

    std::uint32_t index(const std::array<std::uint32_t, 3>& p) const
    {
        const auto [i, j, k] = p;
        if (k == 0)
            return j * (n + 1) + i;
        if (k == n)
            return slab() + (n - 1) * 4 * n + j * (n + 1) + i;
        return slab() + (k - 1) * 4 * n + ring(i, j);
    }
};

void validate(const CubeOptions& o)
{
    detail::require(o.size > 0.0f && std::isfinite(o.size), kWho, "size must be positive and finite");
    detail::require(o.n >= 1, kWho, "n must be >= 1 (got " + std::to_string(o.n) + ")");
    detail::require_range(o.uneven_ratio, 1.0, 1000.0, kWho, "uneven_ratio");
    const double n = o.n;
    detail::require_budget(12.0 * n * n, 6.0 * n * n + 2.0, kWho);
}

} // namespace

IndexedMesh make_cube(const CubeOptions& o)
{
    validate(o);
    const auto n = static_cast<std::uint32_t>(o.n);
    const SurfaceLattice lattice{n};
    detail::Rng rng(o.seed);

    std::array<std::vector<float>, 3> ticks;
    for (auto& t : ticks)
        t = axis_ticks(o.n, 0.5 * o.size, o.uneven, o.uneven_ratio, rng);

    IndexedMesh mesh;
    mesh.positions.reserve(lattice.count());
    mesh.triangles.reserve(12 * std::size_t{n} * n);

    // Positions in index order (see SurfaceLattice).
    auto emit = [&](std::uint32_t i, std::uint32_t j, std::uint32_t k) {
        mesh.positions.emplace_back(ticks[0][i], ticks[1][j], ticks[2][k]);
    };
    for (std::uint32_t k = 0; k <= n; ++k) {
        if (k == 0 || k == n) {
            for (std::uint32_t j = 0; j <= n; ++j)
                for (std::uint32_t i = 0; i <= n; ++i)
                    emit(i, j, k);
        } else {
            for (std::uint32_t p = 0; p < 4 * n; ++p) {
                const auto [i, j] = lattice.ring_point(p);
                emit(i, j, k);
            }
        }
    }

    // Face on axis a at lattice coordinate `side`, parametrised by the next two
    // axes (b, c) = (a+1, a+2): e_b × e_c = e_a, so (u, v)-CCW quads face +a and
    // must be reversed on the side at 0.
    for (std::uint32_t a = 0; a < 3; ++a) {
        for (const std::uint32_t side : {0u, n}) {
            const std::uint32_t b = (a + 1) % 3, c = (a + 2) % 3;
            auto at = [&](std::uint32_t u, std::uint32_t v) {
                std::array<std::uint32_t, 3> p{};
                p[a] = side;
                p[b] = u;
                p[c] = v;
                return lattice.index(p);
            };
            for (std::uint32_t v = 0; v < n; ++v) {
                for (std::uint32_t u = 0; u < n; ++u) {
                    std::array<std::uint32_t, 4> q{at(u, v), at(u + 1, v), at(u + 1, v + 1), at(u, v + 1)};
                    if (side == 0)
                        std::swap(q[1], q[3]);
                    const bool flip = o.uneven && (rng.next() >> 63) != 0;
                    if (!flip) { // diagonal q0–q2
                        mesh.triangles.push_back({q[0], q[1], q[2]});
                        mesh.triangles.push_back({q[0], q[2], q[3]});
                    } else { // diagonal q1–q3
                        mesh.triangles.push_back({q[0], q[1], q[3]});
                        mesh.triangles.push_back({q[1], q[2], q[3]});
                    }
                }
            }
        }
    }
    return mesh;
}

} // namespace meshres::gen
