// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Private helpers shared by the generators: a portable PRNG and option checks.
/// Not installed; include only from tools/generators/*.cpp.

#include "core/error.h"
#include "tools/generators/generators.h"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <string>

namespace meshres::gen::detail {

/// SplitMix64 finaliser (Steele, Lea & Flood 2014, constants from Vigna's
/// reference code): a bijective 64-bit mix, also used as a lattice hash.
inline std::uint64_t mix64(std::uint64_t x)
{
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
}

/// SplitMix64 generator with our own integer→float conversions, so a seed
/// gives the same stream on every platform (std::*_distribution does not).
class Rng
{
public:
    explicit Rng(std::uint64_t seed) : state_(seed) {}

    std::uint64_t next()
    {
        state_ += 0x9e3779b97f4a7c15ULL;
        return mix64(state_);
    }
    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    /// Uniform in [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [0, n), n > 0 (multiply-shift; bias below 2^-32).
    std::uint32_t below(std::uint32_t n)
    {
        return static_cast<std::uint32_t>(((next() >> 32) * n) >> 32);
    }

private:
    std::uint64_t state_;
};

/// A uniformly distributed unit vector (rejection sampling; only sqrt, which
/// IEEE 754 rounds exactly, so the result is portable).
inline Eigen::Vector3d random_direction(Rng& rng)
{
    for (;;) {
        // Separate statements: the order of evaluating function arguments is
        // unspecified (GCC and Clang differ), which would change the stream.
        const double x = rng.uniform(-1, 1);
        const double y = rng.uniform(-1, 1);
        const double z = rng.uniform(-1, 1);
        const Eigen::Vector3d v(x, y, z);
        const double n2 = v.squaredNorm();
        if (n2 > 1e-4 && n2 <= 1.0)
            return v / std::sqrt(n2);
    }
}

/// Throws InvalidArgument("WHO: WHAT") unless `ok`.
inline void require(bool ok, const char* who, const std::string& what)
{
    if (!ok)
        throw InvalidArgument(std::string(who) + ": " + what);
}

/// Checks lo <= v <= hi, rejecting NaN; names the option in the message.
inline void require_range(double v, double lo, double hi, const char* who, const char* name)
{
    require(v >= lo && v <= hi, who,
            std::string(name) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                "] (got " + std::to_string(v) + ")");
}

/// Checks a predicted output size against max_triangles (computed in double
/// so the caller's products cannot overflow before we look at them).
inline void require_budget(double triangles, double vertices, const char* who)
{
    require(triangles <= static_cast<double>(max_triangles) && vertices <= static_cast<double>(max_triangles), who,
            "output would have " + std::to_string(static_cast<long double>(triangles)) +
                " triangles; at most " + std::to_string(max_triangles) + " are supported (32-bit indices)");
}

/// Smoothstep of degree 5 (C2): 0 at x <= 0, 1 at x >= 1.
inline double smootherstep(double x)
{
    if (x <= 0.0)
        return 0.0;
    if (x >= 1.0)
        return 1.0;
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}

} // namespace meshres::gen::detail
