// Copyright meshres developers. MIT licence.
// meshres export: a stream's levels as glTF / GLB / Draco files and one
// MSFT_lod bundle (core/export/lod_export.h).

#include "core/error.h"
#include "core/export/lod_export.h"
#include "tools/meshres/cli_util.h"
#include "tools/meshres/commands.h"
#include "tools/meshres/stream_levels.h"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace meshres::cli {

namespace {

struct ExportArgs
{
    std::string input, out_dir, levels = "all", formats = "glb";
    bool draco = false, quantize = false, no_normals = false, no_bundle = false, quiet = false;
    DracoOptions draco_options;
};

std::vector<LevelFormat> parse_formats(const std::string& text)
{
    std::vector<LevelFormat> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = std::min(text.find(',', start), text.size());
        const std::string f = text.substr(start, comma - start);
        LevelFormat v;
        if (f == "glb")
            v = LevelFormat::glb;
        else if (f == "gltf")
            v = LevelFormat::gltf;
        else if (f == "drc")
            v = LevelFormat::drc;
        else
            throw InvalidArgument("--format: '" + f + "' is not one of glb, gltf, drc");
        if (std::find(out.begin(), out.end(), v) == out.end())
            out.push_back(v);
        start = comma + 1;
    }
    return out;
}

int run_export(const ExportArgs& a)
{
    LodExportOptions o;
    o.formats = parse_formats(a.formats);
    o.draco = a.draco;
    o.quantize = a.quantize;
    o.normals = !a.no_normals;
    o.bundle = !a.no_bundle;
    o.draco_options = a.draco_options;
    if (a.draco_options.position_bits < 1 || a.draco_options.position_bits > 30)
        throw InvalidArgument("--draco-position-bits must be 1..30");
    if (a.draco_options.compression_level < 0 || a.draco_options.compression_level > 10)
        throw InvalidArgument("--draco-level must be 0..10");
    const std::vector<unsigned> wanted = parse_level_list(a.levels);
    const std::vector<ExportLevel> levels = read_stream_levels(a.input, wanted);
    // Created only once the stream has been read: a bad input leaves nothing behind.
    create_output_directory(a.out_dir);
    const std::vector<ExportedFile> files = export_levels(a.out_dir, levels, o);
    if (!a.quiet)
        for (const ExportedFile& f : files)
            std::printf("%s: %llu bytes%s\n", f.path.string().c_str(), (unsigned long long)f.bytes,
                        f.level < 0 ? " (all levels, MSFT_lod)" : "");
    return 0;
}

} // namespace

Command add_export(CLI::App& app)
{
    auto args = std::make_shared<ExportArgs>();
    CLI::App* sub = app.add_subcommand(
        "export", "Export a stream's levels as glTF/GLB/Draco files and an MSFT_lod bundle (lods.glb)");
    sub->add_option("input", args->input, "Stream (.mrs)")->required();
    sub->add_option("--out-dir", args->out_dir, "Output directory (created if missing)")->required();
    sub->add_option("--levels", args->levels, "all, or a comma list of levels (0 = finest)")->capture_default_str();
    sub->add_option("--format", args->formats, "Per-level files: comma list of glb, gltf (+ .bin), drc")
        ->capture_default_str();
    sub->add_flag("--draco", args->draco, "glTF files: KHR_draco_mesh_compression");
    sub->add_flag("--quantize", args->quantize, "glTF files: KHR_mesh_quantization (int16 positions and normals; with --draco, coded losslessly by Draco)");
    sub->add_option("--draco-position-bits", args->draco_options.position_bits, "Draco position quantization bits")
        ->capture_default_str();
    sub->add_option("--draco-normal-bits", args->draco_options.normal_bits, "Draco normal quantization bits")
        ->capture_default_str();
    sub->add_option("--draco-level", args->draco_options.compression_level, "Draco compression level 0..10")
        ->capture_default_str();
    sub->add_flag("--no-normals", args->no_normals, "Write positions only");
    sub->add_flag("--no-bundle", args->no_bundle, "Do not write lods.glb");
    sub->add_flag("-q,--quiet", args->quiet, "Print nothing");
    return [args] { return run_export(*args); };
}

} // namespace meshres::cli
