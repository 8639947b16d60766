// Copyright meshres developers. MIT licence.
// Range image of a synthetic scene (Johnson & Hebert 1998, Fig 13 and §4:
// "making each pixel in the range image a vertex and connecting pixels in
// adjacent rows and columns", "range discontinuities were eliminated by
// removing extremely long edges", specular reflections leave holes).

#include "tools/generators/detail.h"
#include "tools/generators/generators.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace meshres::gen {
namespace {

constexpr const char* kWho = "make_range_image";
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Ray
{
    Eigen::Vector3d o, d;
};

/// Smallest positive root of a t² + b t + c (a > 0) or +inf; the near root
/// only, since the ray starts outside every object.
double near_root(double a, double b, double c)
{
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0)
        return kInf;
    const double t = (-b - std::sqrt(disc)) / (2.0 * a);
    return t > 0.0 ? t : kInf;
}

/// Box on the floor rotated about y by the angle with cosine 0.8 and sine 0.6
/// (a Pythagorean pair: exact, no trigonometry).
double hit_box(const Ray& r, const Eigen::Vector3d& centre, const Eigen::Vector3d& half)
{
    constexpr double c = 0.8, s = 0.6;
    auto local = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(c * v.x() + s * v.z(), v.y(), -s * v.x() + c * v.z()); };
    const Eigen::Vector3d o = local(r.o - centre), d = local(r.d);
    double t0 = -kInf, t1 = kInf;
    for (int k = 0; k < 3; ++k) { // slab test
        if (std::abs(d[k]) < 1e-12) {
            if (std::abs(o[k]) > half[k])
                return kInf;
            continue;
        }
        double a = (-half[k] - o[k]) / d[k], b = (half[k] - o[k]) / d[k];
        if (a > b)
            std::swap(a, b);
        t0 = std::max(t0, a);
        t1 = std::min(t1, b);
    }
    return t0 <= t1 && t0 > 0.0 ? t0 : kInf;
}

/// Vertical cylinder standing on the floor, with a top cap.
double hit_cylinder(const Ray& r, double cx, double cz, double radius, double height)
{
    const double qx = r.o.x() - cx, qz = r.o.z() - cz;
    double t = near_root(r.d.x() * r.d.x() + r.d.z() * r.d.z(), 2.0 * (qx * r.d.x() + qz * r.d.z()),
                         qx * qx + qz * qz - radius * radius);
    if (t < kInf) {
        const double y = r.o.y() + t * r.d.y();
        if (y < 0.0 || y > height)
            t = kInf;
    }
    if (r.d.y() < 0.0) {
        const double tc = (height - r.o.y()) / r.d.y();
        const double x = qx + tc * r.d.x(), z = qz + tc * r.d.z();
        if (tc > 0.0 && x * x + z * z <= radius * radius)
            t = std::min(t, tc);
    }
    return t;
}

double hit_sphere(const Ray& r, const Eigen::Vector3d& centre, double radius)
{
    const Eigen::Vector3d q = r.o - centre;
    return near_root(r.d.squaredNorm(), 2.0 * q.dot(r.d), q.squaredNorm() - radius * radius);
}

/// The scene, world coordinates, y up: the floor y = 0 with a box, a
/// cylinder and a sphere standing on it. Returns the range along the ray.
double cast(const Ray& r)
{
    double t = r.d.y() < 0.0 ? -r.o.y() / r.d.y() : kInf;
    t = std::min(t, hit_box(r, {-0.75, 0.3, 0.1}, {0.32, 0.3, 0.24}));
    t = std::min(t, hit_cylinder(r, 0.8, -0.25, 0.28, 0.85));
    t = std::min(t, hit_sphere(r, {0.05, 0.33, 0.6}, 0.33));
    return t;
}

struct Disc
{
    double x, y, r;
};

/// Seeded non-overlapping discs (pixel units) inside the image, away from
/// its border, so each one is a separate boundary loop unless it happens to
/// meet an occlusion slit.
std::vector<Disc> place_holes(const RangeImageOptions& o, detail::Rng& rng)
{
    std::vector<Disc> holes;
    const double scale = double{o.hole_radius} * std::min(o.width, o.height);
    for (int attempt = 0; attempt < 100 * o.holes && static_cast<int>(holes.size()) < o.holes; ++attempt) {
        const double r = scale * rng.uniform(0.6, 1.4);
        const double x = rng.uniform(r + 2.0, o.width - 3.0 - r), y = rng.uniform(r + 2.0, o.height - 3.0 - r);
        if (r < 0.5 || x > o.width - 3.0 - r || y > o.height - 3.0 - r) // too small, or image too small
            continue;
        const bool apart = std::all_of(holes.begin(), holes.end(), [&](const Disc& h) {
            return (h.x - x) * (h.x - x) + (h.y - y) * (h.y - y) > (h.r + r + 3.0) * (h.r + r + 3.0);
        });
        if (apart)
            holes.push_back({x, y, r});
    }
    return holes;
}

/// Pixel grid triangles: quad (i, j) has L = (i,j)(i+1,j)(i+1,j+1) and
/// U = (i,j)(i+1,j+1)(i,j+1), index 2·(i·(W−1)+j) + {0, 1}.
class PixelTriangles
{
public:
    PixelTriangles(std::uint32_t width, std::uint32_t height)
        : w_(width), h_(height), alive_(2 * std::size_t{width - 1} * (height - 1), 0)
    {
    }

    std::size_t size() const { return alive_.size(); }
    std::uint8_t& alive(std::size_t t) { return alive_[t]; }
    std::uint8_t alive(std::size_t t) const { return alive_[t]; }

    std::array<std::uint32_t, 3> vertices(std::size_t t) const
    {
        const auto q = static_cast<std::uint32_t>(t / 2);
        const std::uint32_t i = q / (w_ - 1), j = q % (w_ - 1);
        const std::uint32_t a = i * w_ + j;
        return t % 2 == 0 ? std::array<std::uint32_t, 3>{a, a + w_, a + w_ + 1} : std::array<std::uint32_t, 3>{a, a + w_ + 1, a + 1};
    }

    /// The 6 triangle slots around pixel v in counter-clockwise order, each
    /// sharing an edge with the next; -1 where outside the image.
    std::array<std::int64_t, 6> ring(std::uint32_t v) const
    {
        const int w = static_cast<int>(w_), h = static_cast<int>(h_);
        const int i = static_cast<int>(v / w_), j = static_cast<int>(v % w_);
        auto slot = [&](int qi, int qj, int upper) -> std::int64_t {
            if (qi < 0 || qj < 0 || qi >= h - 1 || qj >= w - 1)
                return -1;
            return 2 * (std::int64_t{qi} * (w - 1) + qj) + upper;
        };
        return {slot(i - 1, j, 0), slot(i - 1, j - 1, 1), slot(i - 1, j - 1, 0),
                slot(i, j - 1, 1),  slot(i, j, 0),         slot(i, j, 1)};
    }

private:
    std::uint32_t w_, h_;
    std::vector<std::uint8_t> alive_;
};

/// Removes triangles until the live triangles around every pixel form one
/// fan (one arc of the ring): the largest arc is kept, ties to the first.
/// Removing a triangle can split its other corners' fans, so those are
/// re-examined; this terminates because triangles are only ever removed.
void keep_one_fan_per_vertex(PixelTriangles& tris, std::uint32_t n_pixels)
{
    std::vector<std::uint32_t> todo(n_pixels);
    std::vector<std::uint8_t> queued(n_pixels, 1);
    for (std::uint32_t v = 0; v < n_pixels; ++v)
        todo[v] = n_pixels - 1 - v; // pop in increasing order
    while (!todo.empty()) {
        const std::uint32_t v = todo.back();
        todo.pop_back();
        queued[v] = 0;
        const auto ring = tris.ring(v);
        std::array<bool, 6> live{};
        for (int k = 0; k < 6; ++k)
            live[k] = ring[k] >= 0 && tris.alive(static_cast<std::size_t>(ring[k]));
        int best_start = -1, best_len = 0, arcs = 0;
        for (int k = 0; k < 6; ++k) {
            if (!live[k] || live[(k + 5) % 6])
                continue; // not the start of an arc
            ++arcs;
            int len = 0;
            while (len < 6 && live[(k + len) % 6])
                ++len;
            if (len > best_len)
                best_len = len, best_start = k;
        }
        if (arcs <= 1)
            continue; // one open fan, or a full ring (no arc start), or nothing
        for (int k = 0; k < 6; ++k) {
            const bool in_best = (k - best_start + 6) % 6 < best_len;
            if (!live[k] || in_best)
                continue;
            const auto t = static_cast<std::size_t>(ring[k]);
            tris.alive(t) = 0;
            for (const std::uint32_t u : tris.vertices(t))
                if (u != v && !queued[u]) {
                    queued[u] = 1;
                    todo.push_back(u);
                }
        }
    }
}

void validate(const RangeImageOptions& o)
{
    detail::require(o.width >= 2 && o.height >= 2, kWho,
                    "width and height must be >= 2 (got " + std::to_string(o.width) + "x" + std::to_string(o.height) + ")");
    const double pixels = double(o.width) * o.height;
    detail::require_budget(2.0 * pixels, pixels, kWho);
    detail::require(o.discontinuity_factor > 1.0f && o.discontinuity_factor <= 1000.0f, kWho,
                    "discontinuity_factor must be in (1, 1000]");
    detail::require(o.holes >= 0 && o.holes <= 1000, kWho, "holes must be in [0, 1000] (got " + std::to_string(o.holes) + ")");
    detail::require_range(o.hole_radius, 0.0, 0.25, kWho, "hole_radius");
    detail::require_range(o.noise, 0.0, 1.0, kWho, "noise");
}

} // namespace

IndexedMesh make_range_image(const RangeImageOptions& o)
{
    validate(o);
    detail::Rng rng(o.seed);
    const auto w = static_cast<std::uint32_t>(o.width), h = static_cast<std::uint32_t>(o.height);
    const std::uint32_t n_pixels = w * h;

    // Orthographic sensor looking down along (0, −0.6, −0.8), image rows
    // going down the 'up' axis; square pixels, 3.2 units across.
    const Eigen::Vector3d view(0.0, -0.6, -0.8), right(1.0, 0.0, 0.0), up(0.0, 0.8, -0.6);
    const Eigen::Vector3d centre = Eigen::Vector3d(0.0, 0.35, 0.0) - 10.0 * view;
    const double pitch = 3.2 / w;

    const std::vector<Disc> holes = place_holes(o, rng);
    std::vector<Eigen::Vector3f> points(n_pixels);
    std::vector<std::uint8_t> valid(n_pixels, 0);
    for (std::uint32_t i = 0; i < h; ++i)
        for (std::uint32_t j = 0; j < w; ++j) {
            const double px = j + 0.5, py = i + 0.5;
            const bool dropped = std::any_of(holes.begin(), holes.end(), [&](const Disc& d) {
                return (px - d.x) * (px - d.x) + (py - d.y) * (py - d.y) < d.r * d.r;
            });
            const double noise = o.noise > 0.0f ? o.noise * pitch * rng.uniform(-1.0, 1.0) : 0.0;
            const Ray ray{centre + (px - 0.5 * w) * pitch * right + (0.5 * h - py) * pitch * up, view};
            const double t = cast(ray);
            if (dropped || !(t < kInf))
                continue;
            points[i * w + j] = (ray.o + (t + noise) * ray.d).cast<float>();
            valid[i * w + j] = 1;
        }

    // Median 3-D distance between 4-neighbours, from at most ~2M samples.
    std::vector<float> spacing;
    const std::uint32_t row_step = std::max<std::uint32_t>(1, n_pixels / (1u << 20));
    for (std::uint32_t i = 0; i < h; i += row_step)
        for (std::uint32_t j = 0; j < w; ++j) {
            const std::uint32_t v = i * w + j;
            if (!valid[v])
                continue;
            if (j + 1 < w && valid[v + 1])
                spacing.push_back((points[v + 1] - points[v]).norm());
            if (i + 1 < h && valid[v + w])
                spacing.push_back((points[v + w] - points[v]).norm());
        }
    float median = 0.0f;
    if (!spacing.empty()) {
        const auto mid = spacing.begin() + static_cast<std::ptrdiff_t>(spacing.size() / 2);
        std::nth_element(spacing.begin(), mid, spacing.end());
        median = *mid;
    }
    const float max_edge = o.discontinuity_factor * median;

    PixelTriangles tris(w, h);
    for (std::size_t t = 0; t < tris.size(); ++t) {
        const auto v = tris.vertices(t);
        if (!valid[v[0]] || !valid[v[1]] || !valid[v[2]])
            continue;
        bool short_edges = true;
        for (int k = 0; k < 3; ++k)
            short_edges = short_edges && (points[v[k]] - points[v[(k + 1) % 3]]).norm() <= max_edge;
        tris.alive(t) = short_edges ? 1 : 0;
    }
    keep_one_fan_per_vertex(tris, n_pixels);

    // Compact: keep referenced pixels in scan order.
    std::vector<std::uint32_t> remap(n_pixels, std::numeric_limits<std::uint32_t>::max());
    std::size_t n_faces = 0;
    for (std::size_t t = 0; t < tris.size(); ++t)
        if (tris.alive(t)) {
            ++n_faces;
            for (const std::uint32_t v : tris.vertices(t))
                remap[v] = 0;
        }
    std::uint32_t n_vertices = 0;
    for (auto& r : remap)
        if (r == 0)
            r = n_vertices++;
    IndexedMesh mesh;
    mesh.positions.reserve(n_vertices);
    mesh.triangles.reserve(n_faces);
    for (std::uint32_t v = 0; v < n_pixels; ++v)
        if (remap[v] != std::numeric_limits<std::uint32_t>::max())
            mesh.positions.push_back(points[v]);
    for (std::size_t t = 0; t < tris.size(); ++t)
        if (tris.alive(t)) {
            const auto v = tris.vertices(t);
            mesh.triangles.push_back({remap[v[0]], remap[v[1]], remap[v[2]]});
        }
    return mesh;
}

} // namespace meshres::gen
