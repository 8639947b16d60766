#pragma once
// Connectivity compared up to renumbering: each triangle as its three vertex
// positions (bit patterns), rotated to start at the smallest, sorted. Exact
// for meshes whose vertex positions are distinct.

#include "core/indexed_mesh.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace meshres::test {

using CanonicalTriangle = std::array<std::array<std::uint32_t, 3>, 3>;

inline std::vector<CanonicalTriangle> canonical(const IndexedMesh& x)
{
    std::vector<CanonicalTriangle> out;
    out.reserve(x.triangles.size());
    auto bits = [&](std::uint32_t v) {
        std::array<std::uint32_t, 3> b;
        std::memcpy(b.data(), x.positions[v].data(), 12);
        return b;
    };
    for (const auto& t : x.triangles)
    {
        CanonicalTriangle c{bits(t[0]), bits(t[1]), bits(t[2])};
        const auto first = std::min_element(c.begin(), c.end()) - c.begin();
        std::rotate(c.begin(), c.begin() + first, c.end());
        out.push_back(c);
    }
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace meshres::test
