// Copyright meshres developers. MIT licence.
// Benchmark surface: a class-I geodesic sphere (icosahedron, each face split
// into f² triangles, vertices shared along the 30 icosahedron edges), with an
// optional smooth reparametrisation that makes edge lengths vary across the
// surface and optional low-frequency radial bumps. Also hosts make_sample(),
// the dispatcher behind `meshres sample`.

#include "tools/generators/detail.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace meshres::gen {
namespace {

constexpr const char* kWho = "make_sphere";

struct RadialBump
{
    Eigen::Vector3d dir;
    double weight;
};

/// The analytic surface: direction warp + radius function, from the seed.
class SphereShape
{
public:
    explicit SphereShape(const SphereOptions& o) : radius_(o.radius), amplitude_(o.bump_amplitude)
    {
        detail::Rng rng(o.seed);
        pole_ = detail::random_direction(rng);
        // Radially projecting the unit sphere shifted by k·pole scales lengths
        // by 1/(1+k) at the pole and 1/(1−k) opposite: ratio = (1+k)/(1−k).
        shift_ = (o.unevenness - 1.0) / (o.unevenness + 1.0);
        double total = 0.0;
        for (int i = 0; i < o.bumps; ++i) {
            const Eigen::Vector3d d = detail::random_direction(rng);
            const double w = rng.uniform(-1.0, 1.0);
            bumps_.push_back({d, w});
            total += std::abs(w);
        }
        if (total > 0.0)
            for (RadialBump& b : bumps_)
                b.weight /= total; // |Σ| <= 1, so the radius stays within radius·(1 ± amplitude)
    }

    /// Where the (unit) icosphere direction u ends up on the surface.
    Eigen::Vector3d place(const Eigen::Vector3d& u) const
    {
        const Eigen::Vector3d w = (u + shift_ * pole_).normalized(); // |shift| < 1: a diffeomorphism
        return radius_at(w) * w;
    }

    /// Surface radius in unit direction w.
    double radius_at(const Eigen::Vector3d& w) const
    {
        double b = 0.0;
        for (const RadialBump& bump : bumps_) {
            const double c = 0.5 * (1.0 + w.dot(bump.dir)); // in [0, 1]; c⁴ is one smooth lobe
            b += bump.weight * (c * c) * (c * c);
        }
        return radius_ * (1.0 + amplitude_ * b);
    }

private:
    double radius_, amplitude_, shift_ = 0.0;
    Eigen::Vector3d pole_;
    std::vector<RadialBump> bumps_;
};

void validate(const SphereOptions& o)
{
    detail::require(o.radius > 0.0f && std::isfinite(o.radius), kWho, "radius must be positive and finite");
    detail::require(o.frequency >= 1, kWho, "frequency must be >= 1 (got " + std::to_string(o.frequency) + ")");
    detail::require_range(o.bump_amplitude, 0.0, 0.5, kWho, "bump_amplitude");
    detail::require(o.bumps >= 0 && o.bumps <= 64, kWho, "bumps must be in [0, 64] (got " + std::to_string(o.bumps) + ")");
    detail::require_range(o.unevenness, 1.0, 100.0, kWho, "unevenness");
    const double f = o.frequency;
    detail::require_budget(20.0 * f * f, 10.0 * f * f + 2.0, kWho);
}

// Icosahedron with outward CCW faces.
const std::array<std::array<std::uint32_t, 3>, 20> kIcoFaces{{
    {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
    {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
    {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1},
}};

std::array<Eigen::Vector3d, 12> icosahedron_vertices()
{
    const double p = 0.5 * (1.0 + std::sqrt(5.0));
    return {{{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
             {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}}};
}

/// The 30 icosahedron edges, each (a, b) with a < b, in first-seen order.
std::vector<std::array<std::uint32_t, 2>> icosahedron_edges()
{
    std::vector<std::array<std::uint32_t, 2>> edges;
    for (const auto& f : kIcoFaces)
        for (int k = 0; k < 3; ++k) {
            const std::array<std::uint32_t, 2> e{std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])};
            if (std::find(edges.begin(), edges.end(), e) == edges.end())
                edges.push_back(e);
        }
    return edges;
}

} // namespace

SphereOptions benchmark_sphere_options(std::size_t triangles)
{
    SphereOptions so;
    so.bump_amplitude = 0.1f;
    so.unevenness = 3.0f;
    so.frequency = 1;
    while (20ull * std::uint64_t(so.frequency) * std::uint64_t(so.frequency) < triangles)
        ++so.frequency;
    return so;
}

IndexedMesh make_sphere(const SphereOptions& o)
{
    validate(o);
    const SphereShape shape(o);
    const auto f = static_cast<std::uint32_t>(o.frequency);
    const auto corners = icosahedron_vertices();
    const auto edges = icosahedron_edges();
    const std::uint32_t per_edge = f - 1;
    const std::uint32_t per_face = f >= 2 ? (f - 1) * (f - 2) / 2 : 0;
    const std::uint32_t edge_base = 12, face_base = 12 + 30 * per_edge;

    IndexedMesh mesh;
    mesh.positions.reserve(10 * std::size_t{f} * f + 2);
    mesh.triangles.reserve(20 * std::size_t{f} * f);
    auto add = [&](const Eigen::Vector3d& planar) { mesh.positions.push_back(shape.place(planar.normalized()).cast<float>()); };

    // Vertices: 12 corners, then f−1 per edge from its lower corner, then the
    // face interiors row by row — each point computed exactly once.
    for (const auto& c : corners)
        add(c);
    for (const auto& e : edges)
        for (std::uint32_t k = 1; k < f; ++k)
            add(corners[e[0]] + (double(k) / f) * (corners[e[1]] - corners[e[0]]));
    for (const auto& face : kIcoFaces) {
        const Eigen::Vector3d &a = corners[face[0]], &b = corners[face[1]], &c = corners[face[2]];
        for (std::uint32_t j = 1; j + 1 < f; ++j)
            for (std::uint32_t i = 1; i + j < f; ++i)
                add(a + (double(i) / f) * (b - a) + (double(j) / f) * (c - a));
    }

    for (std::uint32_t fi = 0; fi < 20; ++fi) {
        const auto& face = kIcoFaces[fi];
        // Vertex k in [1, f) of the edge from corner u to corner v.
        auto on_edge = [&](std::uint32_t u, std::uint32_t v, std::uint32_t k) {
            const std::array<std::uint32_t, 2> key{std::min(u, v), std::max(u, v)};
            const auto e = static_cast<std::uint32_t>(std::find(edges.begin(), edges.end(), key) - edges.begin());
            return edge_base + e * per_edge + (u < v ? k : f - k) - 1;
        };
        // Face point A + i/f (B − A) + j/f (C − A), i + j <= f.
        auto at = [&](std::uint32_t i, std::uint32_t j) -> std::uint32_t {
            if (i == 0 && j == 0)
                return face[0];
            if (i == f)
                return face[1];
            if (j == f)
                return face[2];
            if (j == 0)
                return on_edge(face[0], face[1], i);
            if (i == 0)
                return on_edge(face[0], face[2], j);
            if (i + j == f)
                return on_edge(face[1], face[2], j);
            const std::uint32_t row = (j - 1) * (f - 1) - (j - 1) * j / 2; // rows 1..j−1 hold f−1−j' each
            return face_base + fi * per_face + row + (i - 1);
        };
        for (std::uint32_t j = 0; j < f; ++j)
            for (std::uint32_t i = 0; i + j < f; ++i) {
                mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
                if (i + j + 2 <= f)
                    mesh.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
            }
    }
    return mesh;
}

float sphere_surface_radius(const SphereOptions& o, const Eigen::Vector3f& direction)
{
    validate(o);
    const Eigen::Vector3d d = direction.cast<double>();
    detail::require(d.squaredNorm() > 0.0 && d.allFinite(), "sphere_surface_radius", "direction must be non-zero and finite");
    return static_cast<float>(SphereShape(o).radius_at(d.normalized()));
}

// ---- make_sample -------------------------------------------------------------

std::vector<std::string> sample_kinds() { return {"cube", "blob", "range", "terrain", "sphere"}; }

namespace {

int rounded_root(double x) { return static_cast<int>(std::min(std::sqrt(std::max(x, 0.0)) + 0.5, 1e9)); }

} // namespace

IndexedMesh make_sample(std::string_view kind, std::size_t approx_triangles, std::uint64_t seed)
{
    detail::require(approx_triangles > 0 && approx_triangles <= max_triangles, "make_sample",
                    "approx_triangles must be in [1, " + std::to_string(max_triangles) + "]");
    const double t = static_cast<double>(approx_triangles);
    if (kind == "cube") // 12·n² triangles
        return make_cube({.n = std::max(1, rounded_root(t / 12.0)), .uneven = true, .seed = seed});
    if (kind == "blob") {
        // Triangles grow as resolution²; calibrate on a coarse pilot grid.
        // At least resolution 8 (about 700 triangles), where the default blob
        // is still reliably genus 0; at most 2048 (about 5·10^7 triangles).
        constexpr int pilot = 24;
        BlobOptions o{.resolution = pilot, .seed = seed};
        const double pilot_triangles = static_cast<double>(make_blob(o).n_faces());
        o.resolution = static_cast<int>(std::clamp(pilot * std::sqrt(t / pilot_triangles) + 0.5, 8.0, 2048.0));
        return make_blob(o);
    }
    if (kind == "range") {
        // 2 triangles per pixel; about 8 % are lost to discontinuities and holes.
        const int w = std::max(4, rounded_root(t / (2.0 * 0.92) * 4.0 / 3.0));
        return make_range_image({.width = w, .height = std::max(3, (3 * w + 2) / 4), .seed = seed});
    }
    if (kind == "terrain") // 2·(size−1)² triangles
        return make_terrain({.size = std::max(2, rounded_root(t / 2.0) + 1), .seed = seed});
    if (kind == "sphere") // 20·f² triangles
        return make_sphere({.frequency = std::max(1, rounded_root(t / 20.0)), .bump_amplitude = 0.1f,
                            .unevenness = 4.0f, .seed = seed});
    std::string valid;
    for (const auto& k : sample_kinds())
        valid += (valid.empty() ? "" : ", ") + k;
    throw InvalidArgument("make_sample: unknown kind '" + std::string(kind) + "' (valid: " + valid + ")");
}

} // namespace meshres::gen
