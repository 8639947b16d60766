// The base mesh codec (stream/FORMAT.md, "Base payload"): round trips on
// meshes with boundaries, several components, handles and a high-valence
// vertex; the gates the decoded faces imply and the references to vertices
// a face closes against; and sections that do not describe a mesh.

#include "core/surface_mesh.h"
#include "stream/base_codec.h"
#include "test_meshes.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
using meshres::test::uv_sphere;
namespace sd = meshres::stream::detail;

namespace {

Quantization grid_for(const IndexedMesh& m, int bits)
{
    Eigen::Vector3f lo = m.positions.front(), hi = lo;
    for (const Eigen::Vector3f& p : m.positions)
    {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    return bits ? Quantization::over_box(bits, lo, hi) : Quantization{};
}

// A fan of `n` triangles around one vertex, closed into a cone: the apex has
// valence n, more than BaseFront keeps per vertex.
IndexedMesh cone(int n)
{
    IndexedMesh m;
    m.positions.push_back({0, 0, 1});
    m.positions.push_back({0, 0, 0});
    for (int i = 0; i < n; ++i)
        m.positions.push_back({float(std::cos(6.283185307179586 * i / n)), float(std::sin(6.283185307179586 * i / n)), 0});
    for (int i = 0; i < n; ++i)
    {
        const std::uint32_t a = 2 + std::uint32_t(i), b = 2 + std::uint32_t((i + 1) % n);
        m.triangles.push_back({0, a, b});
        m.triangles.push_back({1, b, a});
    }
    return m;
}

// Two meshes side by side, as one mesh of two components.
IndexedMesh disjoint(const IndexedMesh& a, const IndexedMesh& b)
{
    IndexedMesh m = a;
    const std::uint32_t off = std::uint32_t(a.positions.size());
    for (const Eigen::Vector3f& p : b.positions)
        m.positions.push_back(p + Eigen::Vector3f(5, 0, 0));
    for (auto t : b.triangles)
        m.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
    return m;
}

std::size_t gate_bits(const std::vector<std::string>& s) { return 8 * s[kSecGates].size(); }

} // namespace

TEST_SUITE("stream")
{
    TEST_CASE("base codec: round trips, implied gates and closing references")
    {
        gen::RangeImageOptions ro; // holes: boundary loops
        gen::CubeOptions co;
        const std::vector<std::pair<std::string, IndexedMesh>> meshes = {
            {"uv sphere", uv_sphere(12, 24)},
            {"range image with holes", gen::make_range_image(ro)},
            {"cube", gen::make_cube(co)},
            {"cone of valence 40", cone(40)},
            {"two components", disjoint(uv_sphere(6, 8), cone(12))},
        };
        for (const auto& entry : meshes)
            for (const int bits : {0, 12})
            {
                const std::string& name = entry.first; // not a structured binding: CAPTURE is a lambda (clang 14)
                const IndexedMesh& mesh = entry.second;
                CAPTURE(name);
                CAPTURE(bits);
                const Quantization q = grid_for(mesh, bits);
                sd::BaseMesh coded, decoded;
                std::vector<std::uint32_t> id;
                const auto sections = sd::encode_base(mesh, q, coded, id);
                std::string why;
                REQUIRE(sd::decode_base(sections, std::uint32_t(mesh.n_vertices()), std::uint32_t(mesh.n_faces()), q,
                                        decoded, why));
                // The reader's mesh is the writer's, bit for bit.
                CHECK(decoded.mesh.triangles == coded.mesh.triangles);
                CHECK(decoded.mesh.positions == coded.mesh.positions);
                CHECK(decoded.grid == coded.grid);
                // And it is the input renumbered: each face maps to an input face.
                REQUIRE(id.size() == mesh.n_vertices());
                std::vector<std::array<std::uint32_t, 3>> mapped;
                for (auto t : mesh.triangles)
                {
                    std::array<std::uint32_t, 3> r = {id[t[0]], id[t[1]], id[t[2]]};
                    std::rotate(r.begin(), std::min_element(r.begin(), r.end()), r.end());
                    mapped.push_back(r);
                }
                std::vector<std::array<std::uint32_t, 3>> got;
                for (auto t : decoded.mesh.triangles)
                {
                    std::array<std::uint32_t, 3> r = {t[0], t[1], t[2]};
                    std::rotate(r.begin(), std::min_element(r.begin(), r.end()), r.end());
                    got.push_back(r);
                }
                std::sort(mapped.begin(), mapped.end());
                std::sort(got.begin(), got.end());
                CHECK(got == mapped);
                for (std::size_t v = 0; v < mesh.n_vertices(); ++v)
                    CHECK((decoded.mesh.positions[id[v]] - q.snap(mesh.positions[v])).norm() == 0.0f);
                // Gates: one bit per edge across which the face is not yet
                // decoded. On a closed mesh every face past the roots takes a 1,
                // and every 0 is a hole or a face found later.
                const double faces = double(mesh.n_faces());
                const double refs = double(sections[kSecRefs].size());
                MESSAGE(name << ": at most " << gate_bits(sections) / faces << " gate bits and " << refs / faces
                             << " reference bytes per face");
                CHECK(gate_bits(sections) <= 8 * std::ceil((1.25 * faces + 8) / 8));
                CHECK(refs <= 1.05 * faces + 3);
            }
    }

    TEST_CASE("base codec: closing references are cheaper than back-references")
    {
        // A closed 2,000-face sphere: about half the faces close against a
        // vertex they share with the front; naming it among a few candidates
        // takes one small byte instead of a distance back.
        const IndexedMesh s = uv_sphere(25, 40);
        const Quantization q = grid_for(s, 14);
        sd::BaseMesh coded;
        std::vector<std::uint32_t> id;
        const auto sections = sd::encode_base(s, q, coded, id);
        std::size_t news = 0, closing = 0, back = 0;
        for (unsigned char c : sections[kSecRefs])
            (c == 0 ? news : c <= 3 ? closing : back) += 1;
        MESSAGE(news << " new vertices, " << closing << " references to a candidate or near, " << back << " others");
        CHECK(news == s.n_vertices());
        CHECK(back * 20 < closing);
        // Implied gates: at most one explicit gate bit per face.
        CHECK(gate_bits(sections) <= 8 * ((s.n_faces() + 7) / 8));
    }

    TEST_CASE("base codec: sections that do not describe an oriented manifold are refused")
    {
        const IndexedMesh s = uv_sphere(6, 8);
        const Quantization q = grid_for(s, 10);
        sd::BaseMesh coded, out;
        std::vector<std::uint32_t> id;
        const auto good = sd::encode_base(s, q, coded, id);
        const std::uint32_t V = std::uint32_t(s.n_vertices()), F = std::uint32_t(s.n_faces());
        std::string why;
        // Every single-byte change of the references either fails or decodes
        // to a mesh with no face repeating a directed edge.
        for (std::size_t i = 0; i < good[kSecRefs].size(); ++i)
            for (const unsigned char b : {0, 1, 2, 3, 9, 127})
            {
                auto bad = good;
                bad[kSecRefs][i] = char(b);
                if (sd::decode_base(bad, V, F, q, out, why))
                {
                    CHECK_NOTHROW(build_surface_mesh(out.mesh));
                }
                else
                    CHECK(!why.empty());
            }
        // A root face whose three references name the same vertex twice.
        auto twice = good;
        twice[kSecRefs][1] = char(1); // v1 = v0
        CHECK_FALSE(sd::decode_base(twice, V, F, q, out, why));
        // Gates past the end, counts the sections cannot hold.
        auto cut = good;
        cut[kSecGates].clear();
        CHECK_FALSE(sd::decode_base(cut, V, F, q, out, why));
        CHECK_FALSE(sd::decode_base(good, V, 1u << 30, q, out, why));
        CHECK_FALSE(sd::decode_base(good, V + 1, F, q, out, why));
    }
}
