// Copyright meshres developers. MIT licence.
// meshres normalize: length normalization of one mesh.

#include "core/error.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/histogram_svg.h"
#include "core/normalize/normalizer.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <memory>

namespace meshres::cli {

namespace {
struct NormalizeArgs
{
    std::string input, output, histogram;
    ResolutionArgs lengths;
    std::string placement = "plane";
    bool json = false, quiet = false;
};

int run_normalize(const NormalizeArgs& a)
{
    check_mesh_output_path(a.output);
    a.lengths.validate();
    IndexedMesh input = load_mesh(a.input, a.quiet);
    const EdgeLengthStats before = edge_length_stats(input);
    const ResolutionArgs::Lengths lengths = a.lengths.resolve(input);

    NormalizeOptions opt;
    opt.resolution = lengths.resolution;
    opt.spread = lengths.spread;
    opt.max_shape_change = lengths.max_shape_change;
    opt.collapse.placement = parse_placement(a.placement);
    Progress progress(a.quiet);
    opt.progress = [&](std::size_t done, std::size_t queued) { progress("normalize", done, queued); };

    SurfaceMesh mesh = build_surface_mesh(input);
    const std::size_t faces_before = input.n_faces();
    input = IndexedMesh{}; // not needed any more: keep the peak memory down
    const NormalizeReport r = on_input(a.input, [&] { return normalize(mesh, opt); });
    progress.finish();
    const IndexedMesh out = mesh.to_indexed();
    OutputFiles files; // the mesh and its histogram replace their files together
    write_mesh(files, a.output, out);
    const EdgeLengthStats after = edge_length_stats(out);
    if (!a.histogram.empty())
    {
        HistogramSvgOptions h;
        h.title = a.output;
        h.l_min = opt.resolution - 0.5 * opt.spread;
        h.l0 = opt.resolution;
        h.l_max = opt.resolution + 0.5 * opt.spread;
        files.add(a.histogram, histogram_svg(edge_lengths(out), h));
    }
    files.commit();

    nlohmann::ordered_json j;
    j["input"] = a.input;
    j["output"] = a.output;
    j["resolution_target"] = opt.resolution;
    j["spread_target"] = opt.spread;
    j["max_shape_change"] = opt.max_shape_change;
    j["splits"] = r.splits;
    j["collapses"] = r.collapses;
    j["flips"] = r.flips;
    j["moves"] = r.moves;
    j["rounds"] = r.rounds;
    j["seconds"] = r.seconds;
    j["max_accumulated_shape_change"] = r.max_accumulated_shape_change;
    j["faces_before"] = faces_before;
    j["faces_after"] = out.n_faces();
    j["resolution_before"] = before.median;
    j["resolution_after"] = after.median;
    j["spread_before"] = before.spread;
    j["spread_after"] = after.spread;
    j["operation_cap_reached"] = r.operation_cap_reached;
    if (a.json)
    {
        std::printf("%s\n", j.dump(2).c_str());
    }
    else
    {
        std::printf("%s -> %s\n", a.input.c_str(), a.output.c_str());
        std::printf("  splits %zu, collapses %zu, flips %zu, moves %zu (%u rounds), %.3f s\n", r.splits, r.collapses,
                    r.flips, r.moves, r.rounds, r.seconds);
        std::printf("  faces       %zu -> %zu\n", faces_before, out.n_faces());
        std::printf("  resolution  %.6g -> %.6g (target %.6g)\n", before.median, after.median, opt.resolution);
        std::printf("  spread      %.6g -> %.6g (iqr/median %.3f -> %.3f)\n", before.spread, after.spread,
                    before.relative_spread(), after.relative_spread());
        std::printf("  shape change bound %.6g (limit %.6g)\n", r.max_accumulated_shape_change, opt.max_shape_change);
    }
    if (r.operation_cap_reached && !a.quiet)
        std::fprintf(stderr, "meshres: warning: %s: stopped at the operation cap\n", a.input.c_str());
    return 0;
}
} // namespace

Command add_normalize(CLI::App& app)
{
    auto args = std::make_shared<NormalizeArgs>();
    CLI::App* sub = app.add_subcommand("normalize", "Normalize edge lengths to a target resolution");
    sub->add_option("input", args->input, "Input mesh (.obj .ply .off .stl .glb .gltf .drc)")->required();
    sub->add_option("-o,--output", args->output, "Output mesh (.obj .ply .off .glb .gltf .drc)")->required();
    sub->add_option("--resolution", args->lengths.resolution,
                    "Target median edge length L0: a length, or a multiple of the input's (2x)")
        ->capture_default_str();
    sub->add_option("--spread", args->lengths.spread,
                    "Accepted spread LD around L0 (edges within L0 +- LD/2 are kept); default L0/2");
    sub->add_option("--max-shape-change", args->lengths.max_shape_change,
                    "Bound C_MAX on the distance to the input: a length, Nx, or a percentage of the bounding-box "
                    "diagonal")
        ->capture_default_str();
    add_placement_option(*sub, args->placement);
    sub->add_option("--histogram", args->histogram, "Write the output's edge-length histogram as SVG");
    sub->add_flag("--json", args->json, "Print the summary as one JSON object");
    sub->add_flag("-q,--quiet", args->quiet, "No progress or warnings on stderr");
    return [args] { return run_normalize(*args); };
}

} // namespace meshres::cli
