// Copyright meshres developers. MIT licence.
// meshres build / info / extract: the progressive stream (stream/FORMAT.md).

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/hausdorff.h"
#include "stream/format.h"
#include "stream/stream.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace meshres::cli {

namespace {

struct BuildArgs
{
    std::string input, output;
    unsigned levels = 4;
    ResolutionArgs lengths;
    int quantize = 0;
    unsigned rounds = 5;
    bool quiet = false;
};

int run_build(const BuildArgs& a)
{
    if (a.quantize != 0)
        throw InvalidArgument("--quantize: quantized streams are not implemented yet (lossless float32 only)");
    a.lengths.validate();
    if (a.levels < 1 || a.levels > 16)
        throw InvalidArgument("--levels must be between 1 and 16");
    const IndexedMesh input = load_mesh(a.input, a.quiet);
    const ResolutionArgs::Lengths l0 = a.lengths.resolve(input);
    HierarchyOptions o;
    o.resolution = l0.resolution;
    o.spread = l0.spread;
    o.max_shape_change = l0.max_shape_change;
    o.max_levels = a.levels;
    o.measure_hausdorff = false;
    o.normalize.rounds = std::max(1u, a.rounds);
    const Hierarchy h = build_hierarchy(input, o);
    const std::string bytes = stream::encode(h);
    write_text(a.output, bytes);
    if (!a.quiet)
        std::printf("%s: %zu levels, %zu bytes, %.1f bits per input vertex\n", a.output.c_str(), h.levels.size(),
                    bytes.size(), 8.0 * double(bytes.size()) / double(input.n_vertices()));
    return 0;
}

struct InfoArgs
{
    std::string input;
    bool json = false;
};

int run_info(const InfoArgs& a)
{
    stream::Decoder d = stream::read_file(a.input);
    nlohmann::ordered_json j;
    j["file"] = a.input;
    j["levels"] = d.level_count();
    j["blocks"] = d.block_count();
    j["records"] = d.record_count();
    j["complete"] = d.complete();
    if (!d.error().empty())
        j["error"] = d.error();
    j["states"] = nlohmann::ordered_json::array();
    std::uint64_t bytes = stream::kFileHeaderSize;
    std::uint32_t input_vertices = 0;
    for (const auto& b : d.blocks())
    {
        nlohmann::ordered_json s;
        s["level"] = b.level == stream::kInputLevel ? nlohmann::ordered_json("input") : nlohmann::ordered_json(b.level);
        s["whole_level"] = b.ends_level;
        s["vertices"] = b.vertices;
        s["faces"] = b.faces;
        s["resolution"] = b.resolution;
        s["error"] = b.error;
        s["bytes"] = {b.offset, b.offset + b.size};
        bytes = b.offset + b.size;
        input_vertices = b.vertices;
        if (b.ends_level)
            j["states"].push_back(s);
    }
    j["bytes"] = bytes;
    if (input_vertices)
        j["bits_per_vertex"] = 8.0 * double(bytes) / double(input_vertices);
    if (a.json)
    {
        std::printf("%s\n", j.dump(2).c_str());
        return 0;
    }
    std::printf("%s: %u levels, %u blocks, %llu records, %llu bytes%s\n", a.input.c_str(), d.level_count(),
                d.block_count(), (unsigned long long)d.record_count(), (unsigned long long)bytes,
                d.complete() ? "" : " (incomplete)");
    for (const auto& s : j["states"])
        std::printf("  level %-6s %8s vertices %8s faces  resolution %.6g  error %.6g  bytes %s\n",
                    s["level"].dump().c_str(), s["vertices"].dump().c_str(), s["faces"].dump().c_str(),
                    s["resolution"].get<double>(), s["error"].get<double>(), s["bytes"].dump().c_str());
    if (!d.error().empty())
        std::printf("  stopped: %s\n", d.error().c_str());
    return 0;
}

struct ExtractArgs
{
    std::string input, output;
    int level = -1;
    bool allow_partial = false, quiet = false;
};

int run_extract(const ExtractArgs& a)
{
    check_mesh_output_path(a.output);
    const std::uint16_t stop = a.level < 0 ? stream::kInputLevel : std::uint16_t(a.level);
    stream::Decoder d = stream::read_file(a.input, stop);
    if (a.level >= 0 && std::uint32_t(a.level) >= d.level_count())
        throw InvalidArgument("--level " + std::to_string(a.level) + ": the stream has levels 0.." +
                              std::to_string(int(d.level_count()) - 1));
    const bool reached = d.stopped() && d.error().empty();
    const bool full = a.level < 0 && d.complete();
    if (!reached && !full)
    {
        if (!a.allow_partial)
            throw InputError(a.input, d.error() + " (use --allow-partial to write the finest complete state)");
        if (!a.quiet)
            std::fprintf(stderr, "meshres: warning: %s: %s; writing the finest complete state (%zu of %u blocks)\n",
                         a.input.c_str(), d.error().c_str(), d.blocks().size(), d.block_count());
    }
    const IndexedMesh m = d.mesh().to_indexed();
    write_mesh(a.output, m);
    if (!a.quiet)
        std::printf("%s: %zu vertices, %zu faces\n", a.output.c_str(), m.n_vertices(), m.n_faces());
    return 0;
}

} // namespace

Command add_build(CLI::App& app)
{
    auto args = std::make_shared<BuildArgs>();
    CLI::App* sub = app.add_subcommand("build", "Build a progressive stream (.mrs) from a mesh");
    sub->add_option("input", args->input, "Input mesh")->required();
    sub->add_option("-o,--output", args->output, "Output stream (.mrs)")->required();
    sub->add_option("--levels", args->levels, "Hierarchy levels")->capture_default_str();
    sub->add_option("--resolution", args->lengths.resolution, "L0 of level 0")->capture_default_str();
    sub->add_option("--spread", args->lengths.spread, "LD of level 0; default L0/2");
    sub->add_option("--max-shape-change", args->lengths.max_shape_change, "C_0; level k allows 4^k·C_0")
        ->capture_default_str();
    sub->add_option("--quantize", args->quantize, "Position bits (not implemented yet)");
    sub->add_option("--rounds", args->rounds,
                    "Normalizer rounds per level: 1 = splits and collapses only (a much smaller stream), more = "
                    "flips and relaxation between rounds (more even levels)")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_build(*args); };
}

Command add_info(CLI::App& app)
{
    auto args = std::make_shared<InfoArgs>();
    CLI::App* sub = app.add_subcommand("info", "Describe a stream: levels, counts, resolution, error, byte ranges");
    sub->add_option("input", args->input, "Stream (.mrs)")->required();
    sub->add_flag("--json", args->json, "Print one JSON object");
    return [args] { return run_info(*args); };
}

Command add_extract(CLI::App& app)
{
    auto args = std::make_shared<ExtractArgs>();
    CLI::App* sub = app.add_subcommand("extract", "Decode a stream to a mesh (a level, or the input)");
    sub->add_option("input", args->input, "Stream (.mrs)")->required();
    sub->add_option("-o,--output", args->output, "Output mesh (.obj .ply .off .glb .gltf .drc)")->required();
    sub->add_option("--level", args->level, "Level to extract (default: the finest state, the input)");
    sub->add_flag("--allow-partial", args->allow_partial, "Write the finest complete state of a truncated stream");
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_extract(*args); };
}

} // namespace meshres::cli
