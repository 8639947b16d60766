// Copyright meshres developers. MIT licence.
#include "tools/meshres/cli_util.h"

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/mesh_io.h"
#include "core/metrics/edge_stats.h"
#include "core/metrics/hausdorff.h"
#include "core/metrics/quality.h"
#include "core/metrics/topology.h"
#include "core/repair.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace meshres::cli {

namespace {
double now_seconds()
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
} // namespace

LengthArg LengthArg::parse(const std::string& text, const std::string& option, bool allow_percent)
{
    LengthArg out;
    std::string num = text;
    if (!num.empty() && (num.back() == 'x' || num.back() == 'X'))
    {
        out.unit = Unit::resolution;
        num.pop_back();
    }
    else if (!num.empty() && num.back() == '%')
    {
        if (!allow_percent)
            throw InvalidArgument(option + ": a percentage is not accepted here (use a length or a multiple like 2x)");
        out.unit = Unit::diagonal_percent;
        num.pop_back();
    }
    const char* first = num.data();
    const char* last = num.data() + num.size();
    auto [ptr, ec] = std::from_chars(first, last, out.value);
    if (num.empty() || ec != std::errc() || ptr != last || !std::isfinite(out.value) || out.value < 0)
        throw InvalidArgument(option + ": '" + text + "' is not a non-negative length (examples: 0.01, 2x" +
                              std::string(allow_percent ? ", 0.5%" : "") + ")");
    return out;
}

double LengthArg::resolve(double resolution, double diagonal) const
{
    switch (unit)
    {
    case Unit::resolution:
        return value * resolution;
    case Unit::diagonal_percent:
        return value * 0.01 * diagonal;
    case Unit::absolute:
        break;
    }
    return value;
}

void ResolutionArgs::validate() const
{
    LengthArg::parse(resolution, "--resolution", false);
    if (!spread.empty())
        LengthArg::parse(spread, "--spread", false);
    LengthArg::parse(max_shape_change, "--max-shape-change", true);
}

ResolutionArgs::Lengths ResolutionArgs::resolve(const IndexedMesh& input) const
{
    const double median = edge_length_stats(input).median;
    const double diagonal = bbox_diagonal(input);
    Lengths l;
    l.resolution = LengthArg::parse(resolution, "--resolution", false).resolve(median, diagonal);
    l.spread = spread.empty() ? 0.5 * l.resolution
                              : LengthArg::parse(spread, "--spread", false).resolve(median, diagonal);
    l.max_shape_change = LengthArg::parse(max_shape_change, "--max-shape-change", true).resolve(median, diagonal);
    if (!(l.resolution > 0))
        throw InvalidArgument("--resolution must be positive");
    if (!(l.spread > 0))
        throw InvalidArgument("--spread must be positive");
    return l;
}

IndexedMesh load_mesh(const std::string& path, bool quiet)
{
    IndexedMesh mesh = read_mesh(path);
    RepairOptions ro;
    ro.file = path;
    const RepairReport rep = repair(mesh, ro);
    if (!quiet)
        for (const auto& w : rep.warnings())
            std::fprintf(stderr, "meshres: warning: %s: %s\n", path.c_str(), w.c_str());
    if (mesh.triangles.empty())
        throw InputError(path, "no usable triangles after removing degenerate faces");
    return mesh;
}

void check_mesh_output_path(const std::string& path)
{
    const auto format = format_from_extension(path);
    if (!format || !is_writable(*format))
        throw InvalidArgument(path + ": unsupported output format (use .obj, .ply, .off, .glb, .gltf or .drc)");
    if (std::filesystem::is_directory(path))
        throw InvalidArgument(path + ": is a directory");
}

void check_stream_output_path(const std::string& path, const std::string& input)
{
    // Checked before the build, which takes a while: a mesh file name is a
    // mistake (a stream is not a mesh any reader takes), and so is the input.
    if (format_from_extension(path))
        throw InvalidArgument(path + ": a stream is not a mesh file; name it .mrs");
    if (std::filesystem::is_directory(path))
        throw InvalidArgument(path + ": is a directory");
    std::error_code ec;
    if (std::filesystem::equivalent(path, input, ec))
        throw InvalidArgument(path + ": is the input file");
}

nlohmann::ordered_json mesh_stats_json(const IndexedMesh& mesh)
{
    const TopologySummary t = topology_summary(mesh);
    const EdgeLengthStats s = edge_length_stats(mesh);
    const QualityStats q = triangle_quality(mesh);
    nlohmann::ordered_json j;
    j["vertices"] = t.vertices;
    j["faces"] = t.faces;
    j["edges"] = t.edges;
    j["boundary_loops"] = t.boundary_loops;
    j["components"] = t.components;
    j["euler"] = t.euler;
    j["genus"] = t.genus;
    j["nonmanifold_edges"] = t.nonmanifold_edges;
    j["nonmanifold_vertices"] = t.nonmanifold_vertices;
    j["resolution"] = s.median;
    j["spread"] = s.spread;
    j["iqr_over_median"] = s.relative_spread();
    j["q1"] = s.q1;
    j["q3"] = s.q3;
    j["min_edge"] = s.min;
    j["max_edge"] = s.max;
    j["mean_edge"] = s.mean;
    j["min_angle_deg"] = q.min_angle_deg;
    j["small_angle_fraction"] = q.small_angle_fraction;
    j["degenerate_faces"] = q.degenerate_faces;
    j["bbox_diagonal"] = bbox_diagonal(mesh);
    return j;
}

void write_text(const std::string& path, const std::string& text) { write_file_atomically(path, text); }

void create_output_directory(const std::string& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir))
        throw OutputError("cannot create directory " + dir + (ec ? ": " + ec.message() : ""));
}

Progress::Progress(bool quiet) : quiet_(quiet), terminal_(isatty(fileno(stderr)) == 1), start_(now_seconds()) {}

void Progress::operator()(const std::string& what, std::size_t done, std::size_t pending)
{
    const double now = now_seconds();
    if (quiet_ || now - start_ < 1.0)
        return;
    if (terminal_)
    {
        std::fprintf(stderr, "\rmeshres: %s: %zu operations, %zu queued   ", what.c_str(), done, pending);
        printed_ = true;
        return;
    }
    // A log (CI, a pipe): whole lines, every 10 s, not carriage returns
    // that run together into one line.
    if (last_line_ > 0 && now - last_line_ < 10.0)
        return;
    std::fprintf(stderr, "meshres: %s: %zu operations, %zu queued\n", what.c_str(), done, pending);
    last_line_ = now;
}

void Progress::finish()
{
    if (printed_)
        std::fprintf(stderr, "\n");
    printed_ = false;
}

namespace {

// The names --placement takes: one table for the check and the lookup.
const std::vector<std::pair<std::string, CollapsePlacement>>& placement_names()
{
    static const std::vector<std::pair<std::string, CollapsePlacement>> names{
        {"plane", CollapsePlacement::plane_projection},
        {"midpoint", CollapsePlacement::midpoint},
        {"endpoint", CollapsePlacement::endpoint},
        {"hybrid", CollapsePlacement::hybrid}};
    return names;
}

} // namespace

void RoundsArgs::apply(HierarchyOptions& o) const
{
    o.normalize.rounds = level0;
    o.coarse_rounds = coarse;
}

void add_rounds_options(CLI::App& sub, RoundsArgs& value)
{
    const CLI::Validator at_least_one(
        [](std::string& v) {
            const bool digits = !v.empty() && v.find_first_not_of("0123456789") == std::string::npos;
            return digits && v.find_first_not_of('0') != std::string::npos ? std::string()
                                                                            : "must be 1 or more, not " + v;
        },
        "N>=1");
    sub.add_option("--rounds", value.level0,
                   "Normalizer rounds of level 0: 1 = splits and collapses only (a smaller stream to the input), "
                   "more = flips and relaxation between rounds (a more even level 0)")
        ->capture_default_str()
        ->check(at_least_one);
    sub.add_option("--coarse-rounds", value.coarse,
                   "Normalizer rounds of levels 1 and up: 1 = the paper's algorithm alone, 6-21% smaller at 14 "
                   "bits than 5 rounds and about as even on most meshes (README)")
        ->capture_default_str()
        ->check(at_least_one);
}

void add_placement_option(CLI::App& sub, std::string& value)
{
    std::vector<std::string> names;
    for (const auto& [name, placement] : placement_names())
        names.push_back(name);
    sub.add_option("--placement", value,
                   "Collapse placement: plane (the paper's equation 4), midpoint, endpoint (half-edge "
                   "collapses: coarser levels mostly keep the finer positions, so streams are smaller and replay "
                   "faster, with more thin triangles), or hybrid (half-edge collapses unless one would make a face "
                   "with an angle under 20 degrees that equation 4 would not: streams nearly as small, level 0's "
                   "triangles about as well shaped as with equation 4; see README)")
        ->check(CLI::IsMember(names))
        ->capture_default_str();
}

CollapsePlacement parse_placement(const std::string& value)
{
    const auto& names = placement_names();
    for (const auto& [name, placement] : names)
        if (name == value)
            return placement;
    std::string expected;
    for (std::size_t i = 0; i < names.size(); ++i)
        expected += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i].first;
    throw InvalidArgument("--placement " + value + ": expected " + expected);
}

} // namespace meshres::cli
