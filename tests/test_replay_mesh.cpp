// The reader's mesh (stream/replay_mesh.h) on its own. Streams round-trip
// whatever plane the writer and reader agree on, so only a direct check
// shows that the fan plane a record is coded against is its fan's: Newell's
// normal of the ring, computed here from the grid points, on closed meshes
// and on boundary vertices, whose polygon passes through the vertex itself.

#include "stream/replay_mesh.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <stdexcept>
#include <string>
#include <vector>

using namespace meshres;
using namespace meshres::stream;
using namespace meshres::stream::detail;

namespace {

// The base mesh snapped to a 14-bit grid over its bounding box, as a reader
// starts from it.
ReplayMesh quantized_replay_mesh(const IndexedMesh& in, int bits)
{
    const auto [lo, hi] = position_bounds(in.positions);
    const Quantization q = bits > 0 ? Quantization::over_box(bits, lo, hi) : Quantization{};
    IndexedMesh base = in;
    std::vector<GridPoint> grid;
    for (Eigen::Vector3f& p : base.positions)
    {
        if (q.enabled())
            grid.push_back(q.to_grid(p));
        p = q.snap(p);
    }
    ReplayMesh m;
    m.reset(base, grid, q, SplitPrediction::per_split);
    return m;
}

// Newell's area vector of the polygon through `points`, closed.
Eigen::Matrix<std::int64_t, 3, 1> newell(const std::vector<GridPoint>& points)
{
    Eigen::Matrix<std::int64_t, 3, 1> n = Eigen::Matrix<std::int64_t, 3, 1>::Zero();
    for (std::size_t i = 0; i < points.size(); ++i)
    {
        const GridPoint& p = points[i];
        const GridPoint& q = points[(i + 1) % points.size()];
        n[0] += (p[1] - q[1]) * (p[2] + q[2]);
        n[1] += (p[2] - q[2]) * (p[0] + q[0]);
        n[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    return n;
}

} // namespace

TEST_SUITE("replay mesh")
{
    TEST_CASE("the fan plane of every vertex is Newell's normal of its ring, through the vertex on a boundary")
    {
        gen::TerrainOptions terrain;
        terrain.size = 33;
        gen::RangeImageOptions range;
        range.width = 64;
        range.height = 48;
        gen::SphereOptions sphere;
        sphere.frequency = 8;
        sphere.unevenness = 2.0f;
        const std::pair<const char*, IndexedMesh> meshes[] = {{"terrain", gen::make_terrain(terrain)},
                                                              {"range image", gen::make_range_image(range)},
                                                              {"uneven sphere", gen::make_sphere(sphere)}};
        for (const auto& [name, in] : meshes)
        {
            CAPTURE(std::string(name));
            ReplayMesh m = quantized_replay_mesh(in, 14);
            std::size_t checked = 0, on_boundary = 0, mismatches = 0;
            for (std::uint32_t i = 0; i < m.mesh().vertices_size(); ++i)
            {
                const Vertex v(i);
                if (m.mesh().is_deleted(v) || m.mesh().is_isolated(v))
                    continue;
                const auto ring = m.ring(v);
                std::vector<GridPoint> polygon;
                const bool boundary = m.mesh().is_boundary(v);
                if (boundary)
                    polygon.push_back(m.position(v).q);
                for (const Halfedge h : ring)
                    polygon.push_back(m.position(m.mesh().to_vertex(h)).q);
                const auto n = newell(polygon);
                int axis = 0;
                for (int k = 1; k < 3; ++k)
                    if (std::abs(n[k]) > std::abs(n[axis]))
                        axis = k;
                const FanPlane plane = m.fan_plane();
                bool same = plane.axis == (n[axis] == 0 ? -1 : axis);
                for (int k = 0; same && plane.axis >= 0 && k < 3; ++k)
                    same = plane.slope[k] == (k == axis ? 0.0 : double(n[k]) / double(n[axis]));
                mismatches += !same;
                ++checked;
                on_boundary += boundary;
            }
            MESSAGE(std::string(name) << ": " << checked << " vertices, " << on_boundary << " on a boundary");
            CHECK(checked == m.mesh().n_vertices());
            CHECK(mismatches == 0);
            if (std::string(name) != "uneven sphere")
                CHECK(on_boundary > 0);
        }
    }

    TEST_CASE("a ring walked for connectivity only cannot feed the fan plane or a prediction")
    {
        gen::SphereOptions sphere;
        sphere.frequency = 6;
        ReplayMesh q = quantized_replay_mesh(gen::make_sphere(sphere), 12);
        const Vertex v(0);
        const std::size_t n = q.ring(v, ReplayMesh::RingFor::connectivity).size();
        REQUIRE(n >= 3);
        CHECK_THROWS_AS(q.fan_plane(), std::logic_error);
        CHECK_THROWS_AS(q.predict_new(0, 2, KeptVertex::stays, q.position(v)), std::logic_error);
        q.ring(v);
        CHECK(q.fan_plane().axis >= 0);
        CHECK_NOTHROW(q.predict_new(0, 2, KeptVertex::stays, q.position(v)));

        // Lossless streams have no fan plane, whatever the ring was for.
        ReplayMesh lossless = quantized_replay_mesh(gen::make_sphere(sphere), 0);
        lossless.ring(v, ReplayMesh::RingFor::connectivity);
        CHECK(lossless.fan_plane().axis == -1);
    }
}
