// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The position grid of a quantized stream: one step for all three axes,
/// (largest extent of the header's bounding box) / (2^bits − 1), from the
/// box's minimum corner. Grid coordinates are integers in [0, 2^bits);
/// positions are computed from them in double and rounded once to float, so
/// every reader produces the same floats.

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

namespace meshres::stream {

/// Integer grid coordinates of a vertex.
using GridPoint = Eigen::Matrix<std::int64_t, 3, 1>;

struct Quantization
{
    int bits = 0;                          ///< 0: lossless float32 positions
    Eigen::Vector3d origin = Eigen::Vector3d::Zero();
    double step = 1;                       ///< grid spacing, same on every axis

    bool enabled() const { return bits > 0; }
    std::int64_t max_coordinate() const { return (std::int64_t(1) << bits) - 1; }

    /// The nearest grid point, clamped to the grid.
    GridPoint to_grid(const Eigen::Vector3f& p) const
    {
        GridPoint q;
        for (int i = 0; i < 3; ++i)
        {
            const double t = std::nearbyint((double(p[i]) - origin[i]) / step);
            q[i] = t <= 0 ? 0 : t >= double(max_coordinate()) ? max_coordinate() : std::int64_t(t);
        }
        return q;
    }
    Eigen::Vector3f to_position(const GridPoint& q) const
    {
        return {float(origin[0] + double(q[0]) * step), float(origin[1] + double(q[1]) * step),
                float(origin[2] + double(q[2]) * step)};
    }
    /// `p` snapped to the grid: what a quantized stream stores for it.
    Eigen::Vector3f snap(const Eigen::Vector3f& p) const { return enabled() ? to_position(to_grid(p)) : p; }
    bool in_range(const GridPoint& q) const
    {
        return q.minCoeff() >= 0 && q.maxCoeff() <= max_coordinate();
    }

    /// The grid over a bounding box. \pre 1 <= bits <= 30, finite box.
    static Quantization over_box(int bits, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi)
    {
        Quantization g;
        g.bits = bits;
        g.origin = lo.cast<double>();
        const double extent = (hi.cast<double>() - g.origin).maxCoeff();
        g.step = extent > 0 ? extent / double((std::int64_t(1) << bits) - 1) : 1.0;
        return g;
    }
};

} // namespace meshres::stream
