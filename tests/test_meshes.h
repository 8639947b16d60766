#pragma once
// Small analytic meshes shared by the tests.

#include "core/indexed_mesh.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>

namespace meshres::test {

/// nx × ny quads over [0, sx] × [0, sy] at height z, each split along its
/// (i, j)-(i+1, j+1) diagonal into two counter-clockwise triangles (seen
/// from +z); `keep(i, j)` can drop quad (i, j).
inline IndexedMesh grid(int nx, int ny, double sx = 1.0, double sy = 1.0, double z = 0.0,
                        const std::function<bool(int, int)>& keep = nullptr)
{
    IndexedMesh m;
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i)
            m.positions.emplace_back(float(sx * i / nx), float(sy * j / ny), float(z));
    const auto v = [&](int i, int j) { return std::uint32_t(j * (nx + 1) + i); };
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
        {
            if (keep && !keep(i, j))
                continue;
            m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
            m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
        }
    return m;
}

/// A UV sphere: poles plus (rings - 1) x segments vertices, outward normals.
inline IndexedMesh uv_sphere(int rings, int segments, double radius = 1.0)
{
    IndexedMesh m;
    m.positions.emplace_back(0.f, 0.f, float(radius));
    for (int r = 1; r < rings; ++r)
    {
        const double th = std::numbers::pi * r / rings;
        for (int s = 0; s < segments; ++s)
        {
            const double ph = 2 * std::numbers::pi * s / segments;
            m.positions.emplace_back(float(radius * std::sin(th) * std::cos(ph)),
                                     float(radius * std::sin(th) * std::sin(ph)), float(radius * std::cos(th)));
        }
    }
    m.positions.emplace_back(0.f, 0.f, float(-radius));
    const auto ring = [&](int r, int s) { return std::uint32_t(1 + (r - 1) * segments + (s % segments)); };
    const auto south = std::uint32_t(m.positions.size() - 1);
    for (int s = 0; s < segments; ++s)
        m.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
    for (int r = 1; r < rings - 1; ++r)
        for (int s = 0; s < segments; ++s)
        {
            m.triangles.push_back({ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)});
            m.triangles.push_back({ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)});
        }
    for (int s = 0; s < segments; ++s)
        m.triangles.push_back({south, ring(rings - 1, s + 1), ring(rings - 1, s)});
    return m;
}

} // namespace meshres::test
