// Copyright meshres developers. MIT licence.
// meshres build / info / extract: the progressive stream (stream/FORMAT.md).

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "stream/format.h"
#include "stream/replayer.h"
#include "stream/stream.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

namespace meshres::cli {

namespace {

struct BuildArgs
{
    std::string input, output;
    unsigned levels = 4;
    ResolutionArgs lengths;
    int quantize = 0;
    RoundsArgs rounds;
    std::string placement = "plane";
    bool stop_at_level0 = false;
    std::size_t tile_vertices = 0;
    bool fast_replay = false;
    bool quiet = false;
};

int run_build(const BuildArgs& a)
{
    if (a.quantize != 0 && (a.quantize < stream::kMinQuantizationBits || a.quantize > stream::kMaxQuantizationBits))
        throw InvalidArgument("--quantize " + std::to_string(a.quantize) + ": bits must be between " +
                              std::to_string(stream::kMinQuantizationBits) + " and " +
                              std::to_string(stream::kMaxQuantizationBits) + " (omit it for lossless float32)");
    if (a.fast_replay && a.quantize == 0)
        throw InvalidArgument("--fast-replay changes how quantized streams predict positions: it needs --quantize");
    a.lengths.validate();
    if (a.levels < 1 || a.levels > 16)
        throw InvalidArgument("--levels must be between 1 and 16");
    check_stream_output_path(a.output, a.input);
    const IndexedMesh input = load_mesh(a.input, a.quiet);
    const ResolutionArgs::Lengths l0 = a.lengths.resolve(input);
    HierarchyOptions o;
    o.resolution = l0.resolution;
    o.spread = l0.spread;
    o.max_shape_change = l0.max_shape_change;
    o.max_levels = a.levels;
    o.measure_hausdorff = false;
    a.rounds.apply(o);
    o.normalize.collapse.placement = parse_placement(a.placement);
    const Hierarchy h = on_input(a.input, [&] { return build_hierarchy(input, o); });
    stream::WriteOptions w;
    w.quantize_bits = a.quantize;
    w.down_to_input = !a.stop_at_level0;
    w.tile_vertices = a.tile_vertices;
    w.kept_prediction = a.fast_replay ? stream::KeptPrediction::mirror : stream::KeptPrediction::equation4;
    w.right_wing_by_opposition = !a.fast_replay;
    const std::string bytes = stream::encode(h, w);
    write_text(a.output, bytes);
    if (!a.quiet)
        std::printf("%s: %zu levels, %zu bytes, %.1f bits per input vertex (%s)\n", a.output.c_str(), h.levels.size(),
                    bytes.size(), 8.0 * double(bytes.size()) / double(input.n_vertices()),
                    a.quantize ? ("quantized to " + std::to_string(a.quantize) + " bits").c_str() : "lossless");
    return 0;
}

struct InfoArgs
{
    std::string input;
    bool json = false, allow_partial = false;
};

nlohmann::ordered_json level_json(std::uint16_t level)
{
    return level == stream::kInputLevel ? nlohmann::ordered_json("input") : nlohmann::ordered_json(level);
}

int run_info(const InfoArgs& a)
{
    stream::ReplayerOptions ro;
    ro.undo = false;
    stream::Replayer r = stream::Replayer::open(a.input, ro);
    const stream::StreamInfo& si = r.info();
    nlohmann::ordered_json j;
    j["file"] = a.input;
    j["version"] = stream::kVersion;
    j["levels"] = si.levels;
    j["blocks"] = si.blocks;
    j["records"] = si.records;
    j["complete"] = r.complete();
    if (si.quantization.enabled())
        j["quantization"] = {{"bits", si.quantization.bits}, {"step", si.quantization.step}};
    else
        j["quantization"] = nullptr;
    // Flag bit 1: the hierarchy mostly kept an endpoint per collapse (build --placement endpoint).
    j["split_modes"] = si.split_modes;
    if (si.quantization.enabled())
        j["kept_prediction"] = si.kept_by_equation4 ? "equation4" : "mirror";
    // Flag bit 3: mirrored splits rank their right wing by distance from the left one's opposite.
    j["right_wing"] = si.right_wing_by_opposition ? "opposite" : "offset";
    j["bbox"] = {{si.bbox_min[0], si.bbox_min[1], si.bbox_min[2]}, {si.bbox_max[0], si.bbox_max[1], si.bbox_max[2]}};
    if (!r.error().empty())
        j["error"] = r.error();
    j["states"] = nlohmann::ordered_json::array();
    std::uint64_t bytes = stream::kFileHeaderSize;
    std::uint32_t finest_vertices = 0;
    for (const auto& b : r.blocks())
    {
        bytes = b.offset + b.size;
        if (!b.ends_level)
            continue;
        // The block header has no spread: replay to the level and measure it
        // (the states come coarse to fine, so this is one pass of replay).
        const std::uint64_t record = b.first_record + b.records;
        if (!r.step_to(record))
            break; // only a crafted stream: error() says why
        const EdgeLengthStats es = edge_length_stats(r.extract());
        finest_vertices = b.vertices;
        nlohmann::ordered_json s;
        s["level"] = level_json(b.level);
        s["record"] = record;
        s["vertices"] = b.vertices;
        s["faces"] = b.faces;
        s["resolution"] = b.resolution;
        s["spread"] = es.spread;
        s["error"] = b.error;
        s["bytes"] = {b.offset, b.offset + b.size};
        // What it costs to reach this state from the start of the file.
        s["bits_per_vertex"] = b.vertices ? 8.0 * double(b.offset + b.size) / double(b.vertices) : 0.0;
        j["states"].push_back(s);
    }
    j["bytes"] = bytes;
    if (finest_vertices)
        j["bits_per_vertex"] = 8.0 * double(bytes) / double(finest_vertices); // per vertex of the finest state
    if (a.json)
    {
        std::printf("%s\n", j.dump(2).c_str());
        return 0;
    }
    std::printf("%s: version %u, %u levels, %u blocks, %llu records, %llu bytes, %s%s%s%s\n", a.input.c_str(),
                unsigned(stream::kVersion), si.levels, si.blocks, (unsigned long long)si.records,
                (unsigned long long)bytes,
                si.quantization.enabled() ? ("positions quantized to " + std::to_string(si.quantization.bits) +
                                             " bits (step " + std::to_string(si.quantization.step) + ")")
                                                .c_str()
                                          : "lossless float32 positions",
                si.quantization.enabled() && !si.kept_by_equation4 ? ", kept vertices by mirror image (--fast-replay)" : "",
                si.split_modes ? ", half-edge collapses (split modes)" : "", r.complete() ? "" : " (incomplete)");
    for (const auto& s : j["states"])
        std::printf("  level %-6s record %9s %8s vertices %8s faces  resolution %.6g  spread %.6g  error %.6g  "
                    "bytes %s  %.1f bits/vertex\n",
                    s["level"].dump().c_str(), s["record"].dump().c_str(), s["vertices"].dump().c_str(),
                    s["faces"].dump().c_str(), s["resolution"].get<double>(), s["spread"].get<double>(),
                    s["error"].get<double>(), s["bytes"].dump().c_str(), s["bits_per_vertex"].get<double>());
    if (j.contains("bits_per_vertex"))
        std::printf("  total %llu bytes, %.1f bits per vertex of the finest state\n", (unsigned long long)bytes,
                    j["bits_per_vertex"].get<double>());
    if (!r.error().empty())
        std::printf("  stopped: %s\n", r.error().c_str());
    // The report describes what is there; a stream that is truncated or
    // damaged is still an error unless a prefix is what the caller has.
    if (!r.complete())
    {
        const std::string why = r.error().empty() ? "incomplete" : r.error();
        if (!a.allow_partial)
            throw InputError(a.input, why + " (use --allow-partial to describe the states present)");
        std::fprintf(stderr, "meshres: warning: %s: %s\n", a.input.c_str(), why.c_str());
    }
    return 0;
}

struct ExtractArgs
{
    std::string input, output;
    std::optional<int> level;
    std::optional<double> resolution, max_error;
    std::optional<long long> vertices, faces;
    bool allow_partial = false, quiet = false;
};

int run_extract(const ExtractArgs& a)
{
    check_mesh_output_path(a.output);
    // The mesh must not replace the stream it comes from (nor, as a .gltf,
    // through its .bin).
    {
        std::error_code ec;
        const std::filesystem::path out(a.output), bin = std::filesystem::path(a.output).replace_extension(".bin");
        if (std::filesystem::equivalent(out, a.input, ec) ||
            (out.extension() == ".gltf" && std::filesystem::equivalent(bin, a.input, ec)))
            throw InvalidArgument(a.output + ": would replace the input stream " + a.input);
    }
    const int targets = int(a.level.has_value()) + int(a.resolution.has_value()) + int(a.vertices.has_value()) +
                        int(a.faces.has_value()) + int(a.max_error.has_value());
    if (targets > 1)
        throw InvalidArgument("--level, --resolution, --vertices, --faces and --max-error are mutually exclusive");
    if (a.resolution && !(*a.resolution > 0))
        throw InvalidArgument("--resolution must be a positive length");
    if ((a.vertices && *a.vertices < 0) || (a.faces && *a.faces < 0))
        throw InvalidArgument("--vertices and --faces must not be negative");
    if (a.max_error && !(*a.max_error >= 0))
        throw InvalidArgument("--max-error must be a non-negative length");

    // Searches step back and forth: only they need the undo journal.
    stream::ReplayerOptions ro;
    ro.undo = a.resolution || a.vertices || a.faces;
    stream::Replayer r = stream::Replayer::open(a.input, ro);
    const std::string indexed_error = r.error(); // what the index found: a truncated or damaged file
    bool warned = false;
    auto partial = [&](const std::string& why) {
        if (!a.allow_partial)
            throw InputError(a.input, why + " (use --allow-partial to use the states present)");
        warned = true;
        if (!a.quiet)
            std::fprintf(stderr, "meshres: warning: %s: %s; using the %zu of %u blocks present\n", a.input.c_str(),
                         why.c_str(), r.blocks().size(), r.info().blocks);
    };
    if (a.level)
    {
        if (*a.level < 0 || std::uint32_t(*a.level) >= r.info().levels)
            throw InvalidArgument("--level " + std::to_string(*a.level) + ": the stream has levels 0.." +
                                  std::to_string(int(r.info().levels) - 1));
        try
        {
            r.seek_level(std::uint16_t(*a.level));
        }
        catch (const InvalidArgument&)
        {
            partial(r.error().empty() ? "level " + std::to_string(*a.level) + " is not in the stream" : r.error());
            r.step_to(r.records_available());
        }
    }
    else
    {
        if (!r.complete())
            partial(r.error());
        if (a.resolution)
            r.seek_resolution(*a.resolution);
        else if (a.vertices)
            r.seek_vertices(std::size_t(*a.vertices));
        else if (a.faces)
            r.seek_faces(std::size_t(*a.faces));
        else if (a.max_error)
            r.seek_max_error(*a.max_error);
        else if (!r.step_to(r.records_available()))
            partial(r.error());
    }
    // A block can end in an error after its records applied (its counts
    // do not match them): the state is valid, the stream is not.
    if (!warned && r.error() != indexed_error)
        partial(r.error());
    const IndexedMesh m = r.extract();
    write_mesh(a.output, m);
    if (!a.quiet)
        std::printf("%s: record %llu of %llu, %zu vertices, %zu faces, resolution %.6g\n", a.output.c_str(),
                    (unsigned long long)r.position(), (unsigned long long)r.info().records, m.n_vertices(),
                    m.n_faces(), r.resolution());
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
    sub->add_option("--quantize", args->quantize,
                    "Position bits (8..30): positions on a grid over the bounding box, predictively coded; "
                    "default lossless float32");
    add_placement_option(*sub, args->placement);
    add_rounds_options(*sub, args->rounds);
    sub->add_flag("--stop-at-level-0", args->stop_at_level0,
                  "End the records at level 0: a smaller stream whose finest state is level 0, not the input");
    sub->add_option("--tile-vertices", args->tile_vertices,
                    "Order the records tile by tile, about N vertices each (e.g. 4096), so that replaying a large "
                    "mesh stays in cache: at 14 bits on meshes above 32k vertices, 1.2-1.7x the replay speed for 4-8% "
                    "more bytes; default 0, waves over the whole mesh")
        ->check(CLI::Validator(
            [](std::string& v) {
                return v.find_first_not_of("0123456789") == std::string::npos && !v.empty()
                           ? std::string()
                           : "must be 0 or a number of vertices, not " + v;
            },
            "N"));
    sub->add_flag("--fast-replay", args->fast_replay,
                  "Quantized streams: predict each split's kept vertex as the mirror image of the new one instead "
                  "of inverting equation 4, and name its right wing by its place in the ring: replay about 1.5x "
                  "faster, the levels 3-30% larger at 14 bits");
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_build(*args); };
}

Command add_info(CLI::App& app)
{
    auto args = std::make_shared<InfoArgs>();
    CLI::App* sub = app.add_subcommand(
        "info", "Describe a stream: per level, counts, resolution, spread (measured by replaying), error, byte range and bits per vertex");
    sub->add_option("input", args->input, "Stream (.mrs)")->required();
    sub->add_flag("--json", args->json, "Print one JSON object");
    sub->add_flag("--allow-partial", args->allow_partial,
                  "Exit 0 on a truncated or damaged stream (the states present are described either way)");
    return [args] { return run_info(*args); };
}

Command add_extract(CLI::App& app)
{
    auto args = std::make_shared<ExtractArgs>();
    CLI::App* sub = app.add_subcommand(
        "extract", "Decode a stream to a mesh (.obj .ply .off .glb .gltf .drc): the input, a level, or the state "
                   "closest to a resolution, vertex or face count, or error bound");
    sub->add_option("input", args->input, "Stream (.mrs)")->required();
    sub->add_option("-o,--output", args->output, "Output mesh")->required();
    sub->add_option("--level", args->level, "Level to extract (default: the finest state, the input)");
    sub->add_option("--resolution", args->resolution,
                    "The state whose median edge length is closest to this length (record granularity)");
    sub->add_option("--vertices", args->vertices,
                    "The first state with at least this many vertices (else the first with the most)");
    sub->add_option("--faces", args->faces, "The first state with at least this many faces (else the first with the most)");
    sub->add_option("--max-error", args->max_error,
                    "The coarsest state whose stored bound on the distance to the input is at most this (per block)");
    sub->add_flag("--allow-partial", args->allow_partial, "Use the states present in a truncated stream");
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_extract(*args); };
}

} // namespace meshres::cli
