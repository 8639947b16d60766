// Copyright meshres developers. MIT licence.
// meshres hierarchy: the paper's §4 hierarchy, one mesh, stats file and
// histogram per level (like its Figures 11-14).

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/histogram_svg.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace meshres::cli {

namespace {
struct HierarchyArgs
{
    std::string input, out_dir;
    unsigned levels = 4;
    ResolutionArgs lengths;
    std::string placement = "plane";
    RoundsArgs rounds;
    bool json = false, quiet = false;
};

int run_hierarchy(const HierarchyArgs& a)
{
    a.lengths.validate();
    if (a.levels < 1 || a.levels > 16)
        throw InvalidArgument("--levels must be between 1 and 16");
    create_output_directory(a.out_dir);
    const IndexedMesh input = load_mesh(a.input, a.quiet);
    const ResolutionArgs::Lengths l0 = a.lengths.resolve(input);
    HierarchyOptions o;
    o.resolution = l0.resolution;
    o.spread = l0.spread;
    o.max_shape_change = l0.max_shape_change;
    o.max_levels = a.levels;
    o.normalize.collapse.placement = parse_placement(a.placement);
    a.rounds.apply(o);
    const Hierarchy h = on_input(a.input, [&] { return build_hierarchy(input, o); });

    OutputFiles files; // every level's files and the summary replace theirs together
    nlohmann::ordered_json summary;
    summary["input"] = a.input;
    summary["levels"] = nlohmann::ordered_json::array();
    for (std::size_t k = 0; k < h.levels.size(); ++k)
    {
        const HierarchyLevel& l = h.levels[k];
        const IndexedMesh mesh = extract_level(h, k);
        const std::string base = (std::filesystem::path(a.out_dir) / ("level_" + std::to_string(k))).string();
        write_mesh(files, base + ".ply", mesh);
        HistogramSvgOptions hs;
        hs.title = "level " + std::to_string(k);
        hs.l_min = l.resolution_target - 0.5 * l.spread_target;
        hs.l0 = l.resolution_target;
        hs.l_max = l.resolution_target + 0.5 * l.spread_target;
        files.add(base + ".svg", histogram_svg(edge_lengths(mesh), hs));
        nlohmann::ordered_json j = mesh_stats_json(mesh);
        j["level"] = k;
        j["resolution_target"] = l.resolution_target;
        j["spread_target"] = l.spread_target;
        j["max_shape_change"] = l.max_shape_change;
        j["shape_change_bound"] = l.bound;
        j["hausdorff_to_input"] = l.hausdorff;
        files.add(base + ".json", j.dump(2) + "\n");
        summary["levels"].push_back(j);
        if (!a.json)
            std::printf("level %zu: %zu faces, resolution %.6g (target %.6g), iqr/median %.3f, hausdorff %.6g "
                        "(C_k %.6g) -> %s.ply\n",
                        k, l.faces, l.edges.median, l.resolution_target, l.edges.relative_spread(), l.hausdorff,
                        l.max_shape_change, base.c_str());
    }
    files.add(std::filesystem::path(a.out_dir) / "hierarchy.json", summary.dump(2) + "\n");
    files.commit();
    if (a.json)
        std::printf("%s\n", summary.dump(2).c_str());
    return 0;
}
} // namespace

Command add_hierarchy(CLI::App& app)
{
    auto args = std::make_shared<HierarchyArgs>();
    CLI::App* sub = app.add_subcommand(
        "hierarchy", "Build the resolution hierarchy (L doubles per level); write each level with stats and histogram");
    sub->add_option("input", args->input, "Input mesh")->required();
    sub->add_option("--out-dir", args->out_dir, "Directory for level_K.{ply,json,svg} and hierarchy.json")
        ->required();
    sub->add_option("--levels", args->levels, "Number of levels (fewer when a level is too small to go on)")
        ->capture_default_str();
    sub->add_option("--resolution", args->lengths.resolution, "L0 of level 0: a length or a multiple (2x)")
        ->capture_default_str();
    sub->add_option("--spread", args->lengths.spread, "LD of level 0; default L0/2");
    sub->add_option("--max-shape-change", args->lengths.max_shape_change,
                    "C_0 (level k allows 4^k·C_0): a length, Nx, or a percentage of the diagonal")
        ->capture_default_str();
    add_placement_option(*sub, args->placement);
    add_rounds_options(*sub, args->rounds);
    sub->add_flag("--json", args->json, "Print the summary as JSON");
    sub->add_flag("-q,--quiet", args->quiet, "No warnings on stderr");
    return [args] { return run_hierarchy(*args); };
}

} // namespace meshres::cli
