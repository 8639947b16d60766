// Copyright meshres developers. MIT licence.
// Digital elevation map (Johnson & Hebert 1998, Fig 14: a DEM with a prominent
// ridge, triangulated by connecting pixels in adjacent rows and columns).
// Heights are fractional Brownian motion of value noise (Musgrave, "Texturing
// and Modeling", ch. 16: octaves of lattice noise with amplitude gain 2^−H)
// plus one sharp-crested curved ridge.

#include "tools/generators/detail.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <cmath>

namespace meshres::gen {
namespace {

constexpr const char* kWho = "make_terrain";

/// Seeded value in [-1, 1) at integer lattice point (ix, iy).
double lattice_value(std::int64_t ix, std::int64_t iy, std::uint64_t salt)
{
    const std::uint64_t h =
        detail::mix64(salt ^ detail::mix64(static_cast<std::uint64_t>(ix) * 0x9e3779b97f4a7c15ULL ^
                                           detail::mix64(static_cast<std::uint64_t>(iy) + 0x632be59bd9b4e019ULL)));
    return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

/// Value noise: lattice values blended with the C2 quintic fade.
double value_noise(double x, double y, std::uint64_t salt)
{
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double sx = detail::smootherstep(x - fx), sy = detail::smootherstep(y - fy);
    const double v00 = lattice_value(ix, iy, salt), v10 = lattice_value(ix + 1, iy, salt);
    const double v01 = lattice_value(ix, iy + 1, salt), v11 = lattice_value(ix + 1, iy + 1, salt);
    const double a = v00 + sx * (v10 - v00), b = v01 + sx * (v11 - v01);
    return a + sy * (b - a);
}

struct Octave
{
    double frequency, amplitude, offset_x, offset_y;
    std::uint64_t salt;
};

/// A curved line with a sharp crest: height (1 − |d|/width)² at distance d.
struct Ridge
{
    Eigen::Vector2d centre, along, across;
    double curvature, width;
    std::uint64_t salt;

    double operator()(const Eigen::Vector2d& p) const
    {
        const Eigen::Vector2d q = p - centre;
        const double s = q.dot(along);
        const double d = std::abs(q.dot(across) + curvature * s * s) / width;
        if (d >= 1.0)
            return 0.0;
        const double crest = 0.65 + 0.35 * value_noise(3.0 * s + 17.0, 0.5, salt); // crest height varies along
        return crest * (1.0 - d) * (1.0 - d);
    }
};

void validate(const TerrainOptions& o)
{
    detail::require(o.size >= 2, kWho, "size must be >= 2 (got " + std::to_string(o.size) + ")");
    detail::require(o.extent > 0.0f && std::isfinite(o.extent), kWho, "extent must be positive and finite");
    detail::require_range(o.height, 0.0, 10.0, kWho, "height");
    detail::require(o.roughness > 0.0f && o.roughness < 1.0f, kWho, "roughness must be in (0, 1)");
    detail::require_range(o.ridge, 0.0, 10.0, kWho, "ridge");
    const double s = o.size;
    detail::require_budget(2.0 * (s - 1.0) * (s - 1.0), s * s, kWho);
}

} // namespace

IndexedMesh make_terrain(const TerrainOptions& o)
{
    validate(o);
    detail::Rng rng(o.seed);
    const auto n = static_cast<std::uint32_t>(o.size);
    const double cells = n - 1;

    // Octaves from 2 lattice cells across the map down to about 2 grid cells.
    std::vector<Octave> octaves;
    double total_amplitude = 0.0;
    for (double freq = 2.0, amp = 1.0; octaves.empty() || freq <= 0.5 * cells; freq *= 2.0, amp *= o.roughness) {
        octaves.push_back({freq, amp, rng.uniform(0, 1024), rng.uniform(0, 1024), rng.next()});
        total_amplitude += amp;
    }
    Ridge ridge;
    {
        // Braced lists evaluate left to right, so the draws below are ordered.
        Eigen::Vector2d dir;
        do
            dir = Eigen::Vector2d{rng.uniform(-1, 1), rng.uniform(-1, 1)};
        while (dir.squaredNorm() < 0.01 || dir.squaredNorm() > 1.0);
        ridge.along = dir.normalized();
        ridge.across = {-ridge.along.y(), ridge.along.x()};
        ridge.centre = Eigen::Vector2d{rng.uniform(0.35, 0.65), rng.uniform(0.35, 0.65)};
        ridge.curvature = rng.uniform(-1.0, 1.0);
        ridge.width = rng.uniform(0.08, 0.14);
        ridge.salt = rng.next();
    }
    const double ridge_amplitude = 0.7 * o.ridge * total_amplitude;

    std::vector<double> z(std::size_t{n} * n);
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = 0; j < n; ++j) {
            const Eigen::Vector2d p(j / cells, i / cells); // unit square
            double h = 0.0;
            for (const Octave& oct : octaves)
                h += oct.amplitude * value_noise(p.x() * oct.frequency + oct.offset_x, p.y() * oct.frequency + oct.offset_y, oct.salt);
            if (ridge_amplitude > 0.0)
                h += ridge_amplitude * ridge(p);
            z[std::size_t{i} * n + j] = h;
        }
    const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
    const double z_min = *lo, range = *hi - *lo;
    const double z_scale = range > 0.0 ? o.height * o.extent / range : 0.0;

    IndexedMesh mesh;
    mesh.positions.reserve(std::size_t{n} * n);
    mesh.triangles.reserve(2 * std::size_t{n - 1} * (n - 1));
    for (std::uint32_t i = 0; i < n; ++i)
        for (std::uint32_t j = 0; j < n; ++j)
            mesh.positions.emplace_back(static_cast<float>(o.extent * (j / cells - 0.5)),
                                        static_cast<float>(o.extent * (i / cells - 0.5)),
                                        static_cast<float>((z[std::size_t{i} * n + j] - z_min) * z_scale));
    for (std::uint32_t i = 0; i + 1 < n; ++i)
        for (std::uint32_t j = 0; j + 1 < n; ++j) {
            const std::uint32_t a = i * n + j, b = a + 1, c = a + n + 1, d = a + n; // row i+1 is +y
            mesh.triangles.push_back({a, b, c});
            mesh.triangles.push_back({a, c, d});
        }
    return mesh;
}

} // namespace meshres::gen
