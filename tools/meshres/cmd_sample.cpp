// Copyright meshres developers. MIT licence.
// meshres sample: the paper's four kinds of data, generated.

#include "core/io/mesh_io.h"
#include "tools/generators/generators.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <memory>

namespace meshres::cli {

namespace {
struct SampleArgs
{
    std::string kind, output;
    std::size_t triangles = 100000;
    std::uint64_t seed = 1;
    bool quiet = false;
};

int run_sample(const SampleArgs& a)
{
    check_mesh_output_path(a.output);
    const IndexedMesh m = gen::make_sample(a.kind, a.triangles, a.seed);
    write_mesh(a.output, m);
    if (!a.quiet)
        std::printf("%s: %s, %zu vertices, %zu triangles\n", a.output.c_str(), a.kind.c_str(), m.n_vertices(),
                    m.n_faces());
    return 0;
}
} // namespace

Command add_sample(CLI::App& app)
{
    auto args = std::make_shared<SampleArgs>();
    CLI::App* sub = app.add_subcommand(
        "sample", "Generate test data: cube (uneven polyhedral), blob (marching cubes), range (range image with "
                  "holes), terrain (DEM), sphere (smooth)");
    sub->add_option("kind", args->kind, "cube | blob | range | terrain | sphere")->required();
    sub->add_option("-o,--output", args->output, "Output mesh (.obj .ply .off .glb .gltf .drc)")->required();
    sub->add_option("-n,--triangles", args->triangles, "Approximate triangle count (up to millions)")
        ->capture_default_str();
    sub->add_option("--seed", args->seed, "Random seed")->capture_default_str();
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_sample(*args); };
}

} // namespace meshres::cli
