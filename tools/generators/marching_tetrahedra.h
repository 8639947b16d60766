// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// Case tables for Marching Tetrahedra on the Kuhn (Freudenthal) subdivision
/// of a grid cube into 6 tetrahedra that share the main diagonal 0→7
/// (Bloomenthal, "An Implicit Surface Polygonizer", Graphics Gems IV, 1994;
/// Treece, Prager & Gee, "Regularised marching tetrahedra", 1999).
///
/// Why this is watertight: the subdivision is the same in every cell, so two
/// cells sharing a face cut it along the same diagonal; the piecewise-linear
/// interpolant is therefore continuous and, when no grid value equals the iso
/// level, its level set is a closed 2-manifold whose pieces (one triangle or
/// one quad per tetrahedron) meet edge-to-edge on the tetrahedra's faces.
///
/// Cube corner c in [0, 8) has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
/// Every tetrahedron edge joins two corners whose bit sets are nested, so it
/// is identified by its lower corner and the direction lo ^ hi in [1, 8).
/// Private to tools/generators.

#include <array>
#include <bit>
#include <cstdint>

namespace meshres::gen::detail {

/// A tetrahedron edge as two cube corners, `lo`'s bits a subset of `hi`'s.
struct TetEdge
{
    std::uint8_t lo = 0, hi = 0;
};

/// The 0, 1 or 2 triangles of one tetrahedron for one inside/outside pattern,
/// each a triple of edges carrying its vertices, CCW seen from the outside.
struct TetCase
{
    std::uint8_t n_triangles = 0;
    std::array<std::array<TetEdge, 3>, 2> triangles{};
};

/// cases[t][m]: tetrahedron t, m bit k set when tetrahedron vertex k is inside.
struct TetTables
{
    std::array<std::array<std::uint8_t, 4>, 6> tets{}; // positively oriented corners
    std::array<std::array<TetCase, 16>, 6> cases{};
};

constexpr TetEdge tet_edge(std::uint8_t a, std::uint8_t b)
{
    // nested bit sets: the one with fewer bits is the lower corner
    return std::popcount(unsigned{a}) < std::popcount(unsigned{b}) ? TetEdge{a, b} : TetEdge{b, a};
}

constexpr TetTables make_tet_tables()
{
    TetTables t;
    constexpr std::array<std::array<int, 3>, 6> axis_orders{
        {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}}}; // 3 even, then 3 odd
    for (int k = 0; k < 6; ++k) {
        // Path 0 → 7 adding one axis at a time; orientation = parity of the order.
        const auto& ax = axis_orders[static_cast<std::size_t>(k)];
        const auto v1 = static_cast<std::uint8_t>(1 << ax[0]);
        const auto v2 = static_cast<std::uint8_t>(v1 | (1 << ax[1]));
        t.tets[static_cast<std::size_t>(k)] = k < 3 ? std::array<std::uint8_t, 4>{0, v1, v2, 7}
                                                    : std::array<std::uint8_t, 4>{0, v2, v1, 7};
    }
    for (std::size_t k = 0; k < 6; ++k) {
        const auto& v = t.tets[k];
        for (int m = 1; m < 15; ++m) {
            // Order tet vertices as (inside..., outside...), or for three inside
            // (outside, inside...); make it an even permutation so that the
            // first vertex's edges come out CCW seen from beyond the face
            // opposite it (positive tetrahedron).
            std::array<int, 4> p{};
            int n_in = 0, w = 0;
            for (int i = 0; i < 4; ++i)
                n_in += (m >> i) & 1;
            const bool lead_inside = n_in != 3;
            for (int pass = 0; pass < 2; ++pass)
                for (int i = 0; i < 4; ++i)
                    if ((((m >> i) & 1) != 0) == (lead_inside == (pass == 0)))
                        p[static_cast<std::size_t>(w++)] = i;
            int inversions = 0;
            for (int i = 0; i < 4; ++i)
                for (int j = i + 1; j < 4; ++j)
                    inversions += p[static_cast<std::size_t>(i)] > p[static_cast<std::size_t>(j)];
            if (inversions % 2 != 0) {
                const int tmp = p[2];
                p[2] = p[3];
                p[3] = tmp;
            }
            auto e = [&](int i, int j) {
                return tet_edge(v[static_cast<std::size_t>(p[static_cast<std::size_t>(i)])],
                                v[static_cast<std::size_t>(p[static_cast<std::size_t>(j)])]);
            };
            TetCase& c = t.cases[k][static_cast<std::size_t>(m)];
            if (n_in == 1) { // normal points away from the inside vertex p0
                c.n_triangles = 1;
                c.triangles[0] = {e(0, 1), e(0, 2), e(0, 3)};
            } else if (n_in == 3) { // p0 is outside: reverse
                c.n_triangles = 1;
                c.triangles[0] = {e(0, 1), e(0, 3), e(0, 2)};
            } else { // p0, p1 inside: quad (p0p2, p0p3, p1p3, p1p2)
                c.n_triangles = 2;
                c.triangles[0] = {e(0, 2), e(0, 3), e(1, 3)};
                c.triangles[1] = {e(0, 2), e(1, 3), e(1, 2)};
            }
        }
    }
    return t;
}

inline constexpr TetTables tet_tables = make_tet_tables();

} // namespace meshres::gen::detail
