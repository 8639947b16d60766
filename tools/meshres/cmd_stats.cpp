// Copyright meshres developers. MIT licence.
// meshres stats: resolution, spread, quality, topology, optional Hausdorff.

#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/histogram_svg.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <memory>

namespace meshres::cli {

namespace {
struct StatsArgs
{
    std::string input, ref, histogram;
    bool json = false, quiet = false;
};

int run_stats(const StatsArgs& a)
{
    const IndexedMesh mesh = load_mesh(a.input, a.quiet);
    nlohmann::ordered_json j = mesh_stats_json(mesh);
    if (!a.ref.empty())
    {
        const IndexedMesh ref = load_mesh(a.ref, a.quiet);
        const HausdorffResult h = hausdorff(mesh, ref);
        j["hausdorff"] = h.distance;
        j["hausdorff_relative"] = h.distance / bbox_diagonal(ref);
        j["hausdorff_to_ref"] = h.a_to_b;
        j["hausdorff_from_ref"] = h.b_to_a;
    }
    if (!a.histogram.empty())
    {
        HistogramSvgOptions o;
        o.title = a.input;
        write_text(a.histogram, histogram_svg(edge_lengths(mesh), o));
    }
    if (a.json)
    {
        std::printf("%s\n", j.dump(2).c_str());
        return 0;
    }
    std::printf("%s\n", a.input.c_str());
    for (const auto& [k, v] : j.items())
        std::printf("  %-22s %s\n", k.c_str(), v.dump().c_str());
    return 0;
}
} // namespace

Command add_stats(CLI::App& app)
{
    auto args = std::make_shared<StatsArgs>();
    CLI::App* sub = app.add_subcommand("stats", "Print resolution, spread, quality and topology of a mesh");
    sub->add_option("input", args->input, "Mesh file")->required();
    sub->add_option("--ref", args->ref, "Reference mesh: adds the two-sided Hausdorff distance to it");
    sub->add_option("--histogram", args->histogram, "Write the edge-length histogram as SVG");
    sub->add_flag("--json", args->json, "Print one JSON object");
    sub->add_flag("-q,--quiet", args->quiet, "No warnings on stderr");
    return [args] { return run_stats(*args); };
}

} // namespace meshres::cli
