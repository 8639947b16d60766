#pragma once
// Small analytic meshes shared by the metric and geometry tests.

#include "core/indexed_mesh.h"

#include <cmath>
#include <cstdint>
#include <numbers>

namespace meshres::test {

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
