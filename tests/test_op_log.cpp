// The op log: replaying it on the input reproduces the normalizer's output
// bit for bit, and undoing it on the output gives back the input (positions
// bit-exact, connectivity up to renumbering), on closed and bordered meshes
// with splits, collapses, flips and moves.

#include "core/error.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/normalize/normalizer.h"
#include "core/oplog/op_log.h"
#include "core/repair.h"
#include "tests/mesh_compare.h"
#include "tests/test_data.h"
#include "tools/generators/generators.h"

#include <doctest/doctest.h>

#include <cstring>
#include <string>

using namespace meshres;

namespace {

// Checks the round trips and returns the normalizer's report, so that a
// caller can require every kind of operation among its meshes.
NormalizeReport check_round_trips(const IndexedMesh& input, const std::string& name, double resolution_factor = 2.0)
{
    NormalizeOptions o = relative_normalize_options(input, resolution_factor, 0.002);
    OpLog log;
    o.observer = &log;
    SurfaceMesh mesh = build_surface_mesh(input);
    const NormalizeReport r = normalize(mesh, o);
    const IndexedMesh result = mesh.to_indexed();
    CAPTURE(name);
    REQUIRE(log.size() == r.splits + r.collapses + r.flips + r.moves);
    MESSAGE(name << ": " << r.splits << " splits, " << r.collapses << " collapses, " << r.flips << " flips, "
                 << r.moves << " moves");

    // Redo: the input plus the log is the output, handle for handle.
    SurfaceMesh replay = build_surface_mesh(input);
    log.apply(replay, 0, log.size());
    const IndexedMesh replayed = replay.to_indexed();
    REQUIRE(replayed.positions.size() == result.positions.size());
    CHECK(std::memcmp(replayed.positions.data(), result.positions.data(), 12 * result.positions.size()) == 0);
    CHECK(replayed.triangles == result.triangles);

    // Undo: the output minus the log is the input.
    log.revert(mesh, 0, log.size());
    std::string why;
    REQUIRE_MESSAGE(mesh.is_valid(&why), why);
    CHECK(test::canonical(mesh.to_indexed()) == test::canonical(input));

    // Both ways from the middle: undo the second half, redo it, same output.
    SurfaceMesh half = build_surface_mesh(input);
    log.apply(half, 0, log.size());
    log.revert(half, log.size() / 2, log.size());
    log.apply(half, log.size() / 2, log.size());
    CHECK(test::canonical(half.to_indexed()) == test::canonical(result));
    return r;
}

} // namespace

TEST_SUITE("oplog")
{
    TEST_CASE("redo and undo on generated meshes")
    {
        gen::SphereOptions so;
        so.frequency = 24;
        so.unevenness = 3.0f;
        so.bump_amplitude = 0.1f;
        const NormalizeReport a = check_round_trips(gen::make_sphere(so), "bumpy sphere");
        gen::RangeImageOptions ro;
        ro.width = 80;
        ro.height = 60;
        const NormalizeReport b = check_round_trips(gen::make_range_image(ro), "range image");
        gen::TerrainOptions to;
        to.size = 49;
        const NormalizeReport c = check_round_trips(gen::make_terrain(to), "terrain");
        // Refined to half the resolution: mostly splits (coarsening makes few).
        const NormalizeReport d = check_round_trips(gen::make_sphere(so), "bumpy sphere, refined", 0.5);
        // Every kind of record went through the round trips, many times.
        CHECK(a.splits + b.splits + c.splits + d.splits >= 1000);
        CHECK(a.collapses + b.collapses + c.collapses + d.collapses >= 1000);
        CHECK(a.flips + b.flips + c.flips + d.flips >= 100);
        CHECK(a.moves + b.moves + c.moves + d.moves >= 1000);
    }

    TEST_CASE("redo and undo on the shared meshes")
    {
        int found = 0;
        for (const char* name : {"fandisk.off", "elephant-with-holes.off", "cylinder_locally_refined.off"})
        {
            const auto path = test::shared_mesh(name);
            if (!path)
                continue;
            ++found;
            IndexedMesh m = read_mesh(*path);
            repair(m);
            check_round_trips(m, name);
        }
        if (!found)
            MESSAGE("skipped: no shared meshes");
    }

    TEST_CASE("a log that does not fit the mesh is refused, not followed")
    {
        gen::SphereOptions so;
        so.frequency = 12;
        so.unevenness = 3.0f;
        const IndexedMesh sphere = gen::make_sphere(so);
        NormalizeOptions o = relative_normalize_options(sphere, 2.0, 0.0);
        o.max_shape_change = 0.01;
        OpLog log;
        o.observer = &log;
        SurfaceMesh m = build_surface_mesh(sphere);
        normalize(m, o);
        REQUIRE(log.size() > 0);
        gen::CubeOptions co;
        SurfaceMesh other = build_surface_mesh(gen::make_cube(co));
        CHECK_THROWS_AS(log.apply(other, 0, log.size()), InvalidArgument);
        // a range outside the log is refused, not clamped
        SurfaceMesh fresh = build_surface_mesh(sphere);
        CHECK_THROWS_AS(log.apply(fresh, 0, log.size() + 1), InvalidArgument);
        CHECK_THROWS_AS(log.revert(m, 1, 0), InvalidArgument);
        CHECK(fresh.n_faces() == sphere.n_faces()); // nothing applied
    }
}
