// Copyright meshres developers. MIT licence.
// Marching-Cubes-like data (Johnson & Hebert 1998, Fig 11: a duck extracted
// from a volume by Marching Cubes, full of short edges). We polygonise a
// star-shaped implicit function with Marching Tetrahedra on the Kuhn
// subdivision (see marching_tetrahedra.h for why that is watertight), sweeping
// the grid one z-slab at a time: field values and per-grid-edge vertex ids are
// kept for two slices only, so memory is O(resolution²) besides the output,
// and blocks of cells proved (by interval arithmetic) to be away from the
// surface are skipped. The sweep runs twice — count, then emit — so the
// output is reserved exactly.

#include "tools/generators/detail.h"
#include "tools/generators/generators.h"
#include "tools/generators/marching_tetrahedra.h"

#include <algorithm>
#include <limits>

namespace meshres::gen {
namespace {

constexpr const char* kWho = "make_blob";

/// A smooth radial bump (amplitude > 0) or dent (< 0) centred on `dir`,
/// reaching zero where dir·u = cos_radius.
struct Bump
{
    Eigen::Vector3d dir;
    double cos_radius;
    double amplitude;
};

/// f(p) = |p| − R(p / |p|), negative inside, where R is a seeded ellipsoid's
/// radius times (1 + bumps). f grows strictly along every ray from the origin,
/// so its zero set is a star-shaped sphere: genus 0, one component.
class StarField
{
public:
    explicit StarField(const BlobOptions& o)
    {
        detail::Rng rng(o.seed);
        for (double& a : inv_axis2_) {
            const double axis = rng.uniform(0.75, 1.25);
            a = 1.0 / (axis * axis);
        }
        bumps_.reserve(static_cast<std::size_t>(o.bumps));
        for (int i = 0; i < o.bumps; ++i) {
            Bump b;
            b.dir = detail::random_direction(rng);
            b.cos_radius = rng.uniform(0.55, 0.9); // 25°–57° wide: several cells even at low resolution
            b.amplitude = rng.uniform(-0.3, 0.6);
            bumps_.push_back(b);
        }
        // Scale so the largest radius is 85 % of the half box. The maximum is
        // taken over the bump centres and a 6×24² cube-map of directions; the
        // 15 % margin covers what the sampling misses (and the box boundary is
        // forced outside regardless, so the surface is closed either way).
        double max_shape = 0.0;
        for (const Bump& b : bumps_)
            max_shape = std::max(max_shape, shape(b.dir));
        constexpr int m = 24;
        for (int axis = 0; axis < 3; ++axis)
            for (const double side : {-1.0, 1.0})
                for (int i = 0; i <= m; ++i)
                    for (int j = 0; j <= m; ++j) {
                        Eigen::Vector3d d;
                        d[axis] = side;
                        d[(axis + 1) % 3] = -1.0 + 2.0 * i / m;
                        d[(axis + 2) % 3] = -1.0 + 2.0 * j / m;
                        max_shape = std::max(max_shape, shape(d.normalized()));
                    }
        scale_ = 0.85 * 0.5 * o.size / max_shape;
    }

    double operator()(const Eigen::Vector3d& p) const
    {
        const double r = p.norm();
        if (r < 1e-9 * scale_)
            return -kMinShape * scale_; // the centre is inside; avoid dividing by ~0
        return r - scale_ * shape(p / r);
    }

    enum class Region { inside, outside, unknown };

    /// Whether f has one sign on the whole box [lo, hi], by interval
    /// arithmetic on every factor of shape(); never wrong, may say unknown.
    /// Boxes touching the sampling box boundary (forced outside) and boxes
    /// around the origin are never called inside.
    Region classify(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, bool on_boundary) const
    {
        Interval sq[3];
        for (int j = 0; j < 3; ++j)
            sq[j] = lo[j] >= 0.0   ? Interval{lo[j] * lo[j], hi[j] * hi[j]}
                    : hi[j] <= 0.0 ? Interval{hi[j] * hi[j], lo[j] * lo[j]}
                                   : Interval{0.0, std::max(lo[j] * lo[j], hi[j] * hi[j])};
        const Interval d2{sq[0].lo + sq[1].lo + sq[2].lo, sq[0].hi + sq[1].hi + sq[2].hi};
        if (d2.lo <= 1e-12 * scale_ * scale_)
            return Region::unknown;
        const Interval dist{std::sqrt(d2.lo), std::sqrt(d2.hi)};

        // Ellipsoid factor 1/sqrt(Σ k_j u_j²), the sum a weighted mean of the k_j.
        const auto [k_min, k_max] = std::minmax({inv_axis2_[0], inv_axis2_[1], inv_axis2_[2]});
        double n_lo = 0.0, n_hi = 0.0;
        for (int j = 0; j < 3; ++j)
            n_lo += inv_axis2_[j] * sq[j].lo, n_hi += inv_axis2_[j] * sq[j].hi;
        const Interval q{std::max(k_min, n_lo / d2.hi), std::min(k_max, n_hi / d2.lo)};
        const Interval ellipsoid{1.0 / std::sqrt(q.hi), 1.0 / std::sqrt(q.lo)};

        Interval bumps{1.0, 1.0};
        for (const Bump& b : bumps_) {
            double dot_lo = 0.0, dot_hi = 0.0;
            for (int j = 0; j < 3; ++j) {
                const double a = b.dir[j] * lo[j], c = b.dir[j] * hi[j];
                dot_lo += std::min(a, c), dot_hi += std::max(a, c);
            }
            const double c_lo = dot_lo / (dot_lo >= 0.0 ? dist.hi : dist.lo);
            const double c_hi = dot_hi / (dot_hi >= 0.0 ? dist.lo : dist.hi);
            const double p_lo = profile(b, c_lo), p_hi = profile(b, c_hi); // profile is monotone
            bumps.lo += b.amplitude * (b.amplitude >= 0.0 ? p_lo : p_hi);
            bumps.hi += b.amplitude * (b.amplitude >= 0.0 ? p_hi : p_lo);
        }
        const double r_lo = scale_ * ellipsoid.lo * std::max(bumps.lo, kMinShape);
        const double r_hi = scale_ * ellipsoid.hi * std::max(bumps.hi, kMinShape);
        constexpr double slack = 1e-9; // far above the rounding error of operator()
        if (dist.lo > r_hi * (1.0 + slack))
            return Region::outside;
        if (dist.hi < r_lo * (1.0 - slack) && !on_boundary)
            return Region::inside;
        return Region::unknown;
    }

private:
    struct Interval
    {
        double lo, hi;
    };
    static constexpr double kMinShape = 0.3; // keeps dents from pinching through

    /// Bump profile as a function of cos(angle to the bump centre): C2, non-decreasing.
    static double profile(const Bump& b, double c)
    {
        return c > b.cos_radius ? detail::smootherstep((c - b.cos_radius) / (1.0 - b.cos_radius)) : 0.0;
    }

    /// Radius in unit direction u before scaling.
    double shape(const Eigen::Vector3d& u) const
    {
        const double ellipsoid = 1.0 / std::sqrt(u.cwiseAbs2().dot(Eigen::Vector3d(inv_axis2_[0], inv_axis2_[1], inv_axis2_[2])));
        double s = 1.0;
        for (const Bump& b : bumps_)
            s += b.amplitude * profile(b, u.dot(b.dir));
        return ellipsoid * std::max(s, kMinShape);
    }

    std::array<double, 3> inv_axis2_{};
    std::vector<Bump> bumps_;
    double scale_ = 1.0;
};

/// One pass of the sweep. The grid is cut into blocks of kBlock³ cells;
/// blocks that StarField::classify() proves to lie on one side of the surface
/// are skipped, so only a band of blocks around the surface is sampled and
/// polygonised (work about proportional to the surface, not the volume). Within a
/// layer of blocks the sweep goes slab by slab; vertex ids live in per-slice
/// arrays indexed by grid edge, reset through a list of the slots used.
/// With Emit = false it only counts the vertices and triangles the emitting
/// pass will produce (same code path, so the counts are exact).
template <bool Emit>
class Polygonizer
{
public:
    Polygonizer(const BlobOptions& o, const StarField& field, IndexedMesh* out)
        : field_(field), out_(out), res_(o.resolution), side_(res_ + 1), half_(0.5 * o.size),
          step_(o.size / static_cast<double>(o.resolution))
    {
        const std::size_t plane = static_cast<std::size_t>(side_) * side_;
        for (Slice* slice : {&values_lo_, &values_hi_}) {
            slice->values.resize(plane);
            slice->stamp.assign(plane, -1);
        }
        edges_lo_.slots.assign(plane * 3, kNone);
        edges_hi_.slots.assign(plane * 3, kNone);
        edges_cross_.slots.assign(plane * 4, kNone);
    }

    void run()
    {
        for (int z0 = 0; z0 < res_; z0 += kBlock) {
            const int z1 = std::min(res_, z0 + kBlock);
            find_blocks(z0, z1);
            sample(z0, values_lo_); // the previous layer may have sampled other points of slice z0
            for (int z = z0; z < z1; ++z) {
                sample(z + 1, values_hi_);
                for (const Block& b : blocks_)
                    for (int y = b.y0; y < b.y1; ++y)
                        for (int x = b.x0; x < b.x1; ++x)
                            cell(x, y, z);
                std::swap(values_lo_, values_hi_);
                edges_lo_.clear();
                std::swap(edges_lo_, edges_hi_);
                edges_cross_.clear();
            }
        }
    }

    std::uint64_t n_vertices() const { return n_vertices_; }
    std::uint64_t n_triangles() const { return n_triangles_; }

private:
    static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    static constexpr int kBlock = 4;

    /// Field values on one grid slice; stamp[i] is the slice whose value
    /// values[i] holds (-1: none).
    struct Slice
    {
        std::vector<double> values;
        std::vector<int> stamp;
    };

    /// Cells [x0, x1) × [y0, y1) of the current layer of blocks.
    struct Block
    {
        int x0, x1, y0, y1;
    };

    /// Vertex ids by grid edge for one slice (or between two), and which
    /// slots are set, so resetting costs O(vertices) rather than O(slice).
    struct EdgeSlots
    {
        std::vector<std::uint32_t> slots;
        std::vector<std::size_t> used;
        void clear()
        {
            for (const std::size_t i : used)
                slots[i] = kNone;
            used.clear();
        }
    };

    Eigen::Vector3d grid_point(int x, int y, int z) const
    {
        return {-half_ + x * step_, -half_ + y * step_, -half_ + z * step_};
    }

    /// The undecided blocks of layer [z0, z1): first 4×4 groups of blocks,
    /// then the blocks of the undecided groups.
    void find_blocks(int z0, int z1)
    {
        blocks_.clear();
        auto undecided = [&](int x0, int x1, int y0, int y1) {
            const bool on_boundary = x0 == 0 || y0 == 0 || z0 == 0 || x1 == res_ || y1 == res_ || z1 == res_;
            return field_.classify(grid_point(x0, y0, z0), grid_point(x1, y1, z1), on_boundary) == StarField::Region::unknown;
        };
        constexpr int group = 4 * kBlock;
        for (int gy = 0; gy < res_; gy += group)
            for (int gx = 0; gx < res_; gx += group) {
                if (!undecided(gx, std::min(res_, gx + group), gy, std::min(res_, gy + group)))
                    continue;
                for (int y0 = gy; y0 < std::min(res_, gy + group); y0 += kBlock)
                    for (int x0 = gx; x0 < std::min(res_, gx + group); x0 += kBlock) {
                        const Block b{x0, std::min(res_, x0 + kBlock), y0, std::min(res_, y0 + kBlock)};
                        if (undecided(b.x0, b.x1, b.y0, b.y1))
                            blocks_.push_back(b);
                    }
            }
    }

    /// Field values at slice z for the grid points of the current blocks,
    /// each computed once per slice (`stamp` remembers which slice it holds).
    void sample(int z, Slice& slice)
    {
        for (const Block& b : blocks_)
            for (int y = b.y0; y <= b.y1; ++y)
                for (int x = b.x0; x <= b.x1; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * side_ + x;
                    if (slice.stamp[i] == z)
                        continue;
                    double f = field_(grid_point(x, y, z));
                    // On the box boundary force outside so the surface is closed.
                    if (x == 0 || y == 0 || z == 0 || x == res_ || y == res_ || z == res_)
                        f = std::max(f, step_);
                    slice.values[i] = f;
                    slice.stamp[i] = z;
                }
    }

    /// A value exactly at the iso level counts as outside, so every vertex is
    /// strictly inside its grid edge and never shared by two edges.
    static bool inside(double f) { return f < 0.0; }

    double value(int x, int y, unsigned corner) const
    {
        const auto& v = ((corner & 4) != 0 ? values_hi_ : values_lo_).values;
        return v[static_cast<std::size_t>(y + ((corner >> 1) & 1)) * side_ + x + (corner & 1)];
    }

    void cell(int x, int y, int z)
    {
        std::array<double, 8> f{};
        unsigned mask = 0;
        for (unsigned c = 0; c < 8; ++c) {
            f[c] = value(x, y, c);
            mask |= static_cast<unsigned>(inside(f[c])) << c;
        }
        if (mask == 0 || mask == 255)
            return;
        for (std::size_t t = 0; t < 6; ++t) {
            const auto& tet = detail::tet_tables.tets[t];
            unsigned m = 0;
            for (unsigned k = 0; k < 4; ++k)
                m |= ((mask >> tet[k]) & 1u) << k;
            const detail::TetCase& tc = detail::tet_tables.cases[t][m];
            for (unsigned k = 0; k < tc.n_triangles; ++k) {
                const auto& tri = tc.triangles[k];
                const Triangle face{vertex(x, y, z, tri[0], f), vertex(x, y, z, tri[1], f), vertex(x, y, z, tri[2], f)};
                ++n_triangles_;
                if constexpr (Emit)
                    out_->triangles.push_back(face);
            }
        }
    }

    /// The vertex on tetrahedron edge `e` of cell (x, y, z), created on first use.
    std::uint32_t vertex(int x, int y, int z, detail::TetEdge e, const std::array<double, 8>& f)
    {
        const unsigned dir = e.lo ^ e.hi;
        const int gx = x + (e.lo & 1), gy = y + ((e.lo >> 1) & 1);
        const std::size_t cell2d = static_cast<std::size_t>(gy) * side_ + gx;
        EdgeSlots& slots = (dir & 4) != 0 ? edges_cross_ : ((e.lo & 4) != 0 ? edges_hi_ : edges_lo_);
        const std::size_t index = (dir & 4) != 0 ? cell2d * 4 + (dir & 3) : cell2d * 3 + dir - 1;
        std::uint32_t& slot = slots.slots[index];
        if (slot != kNone)
            return slot;
        slot = static_cast<std::uint32_t>(n_vertices_++);
        slots.used.push_back(index);
        if constexpr (Emit) {
            // Always interpolate from the lower corner, so the result does not
            // depend on which cell gets here first. The two values straddle
            // the iso level, so the denominator is non-zero; the clamp keeps
            // vertices off grid points (no zero-area faces).
            const double f_lo = f[e.lo], f_hi = f[e.hi];
            const double t = std::clamp(f_lo / (f_lo - f_hi), 0.01, 0.99);
            const Eigen::Vector3d p_lo = grid_point(gx, gy, z + ((e.lo >> 2) & 1));
            const Eigen::Vector3d p_hi = grid_point(x + (e.hi & 1), y + ((e.hi >> 1) & 1), z + ((e.hi >> 2) & 1));
            out_->positions.push_back((p_lo + t * (p_hi - p_lo)).cast<float>());
        }
        return slot;
    }

    const StarField& field_;
    IndexedMesh* out_;
    int res_, side_;
    double half_, step_;
    std::vector<Block> blocks_;                 // undecided blocks of the current layer
    Slice values_lo_, values_hi_;               // field at slices z, z+1 (current blocks only)
    EdgeSlots edges_lo_, edges_hi_;             // in-slice edges at z, z+1: dir 1, 2, 3
    EdgeSlots edges_cross_;                     // edges from slice z to z+1: dir 4…7
    std::uint64_t n_vertices_ = 0, n_triangles_ = 0;
};

void validate(const BlobOptions& o)
{
    detail::require(o.size > 0.0f && std::isfinite(o.size), kWho, "size must be positive and finite");
    detail::require(o.resolution >= 4 && o.resolution <= 2048, kWho,
                    "resolution must be in [4, 2048] (got " + std::to_string(o.resolution) + ")");
    detail::require(o.bumps >= 0 && o.bumps <= 20, kWho, "bumps must be in [0, 20] (got " + std::to_string(o.bumps) + ")");
}

} // namespace

IndexedMesh make_blob(const BlobOptions& o)
{
    validate(o);
    const StarField field(o);

    Polygonizer<false> counter(o, field, nullptr);
    counter.run();
    detail::require_budget(static_cast<double>(counter.n_triangles()), static_cast<double>(counter.n_vertices()), kWho);

    IndexedMesh mesh;
    mesh.positions.reserve(counter.n_vertices());
    mesh.triangles.reserve(counter.n_triangles());
    Polygonizer<true> emitter(o, field, &mesh);
    emitter.run();
    return mesh;
}

} // namespace meshres::gen
