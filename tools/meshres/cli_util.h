// Copyright meshres developers. MIT licence.
#pragma once
// Helpers shared by the meshres subcommands: unit parsing, loading with
// repair, summaries as JSON.

#include "core/error.h"
#include "core/hierarchy/hierarchy.h"
#include "core/indexed_mesh.h"
#include "core/normalize/shape_change.h"

#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <string>

namespace meshres::cli {

/// A length given on the command line: absolute ("0.01"), a multiple of the
/// input's resolution ("2x"), or a percentage of its bounding-box diagonal
/// ("0.5%", only where `allow_percent`).
struct LengthArg
{
    enum class Unit { absolute, resolution, diagonal_percent } unit = Unit::absolute;
    double value = 0;

    /// \throws InvalidArgument naming `option` when `text` is malformed or negative.
    static LengthArg parse(const std::string& text, const std::string& option, bool allow_percent);
    double resolve(double resolution, double diagonal) const;
};

/// The L0 / LD / C_MAX options shared by normalize, hierarchy and build.
struct ResolutionArgs
{
    std::string resolution = "2x"; ///< L0
    std::string spread;            ///< LD; empty = L0 / 2
    std::string max_shape_change = "0.1%";

    /// Parses all three so that bad values fail before any work. \throws InvalidArgument.
    void validate() const;
    struct Lengths
    {
        double resolution, spread, max_shape_change;
    };
    /// Absolute lengths for `input`. \throws InvalidArgument.
    Lengths resolve(const IndexedMesh& input) const;
};

/// `--placement plane|midpoint|endpoint|hybrid` (CollapsePlacement) on `sub`.
void add_placement_option(CLI::App& sub, std::string& value);
/// The CollapsePlacement a checked --placement value names.
CollapsePlacement parse_placement(const std::string& value);

/// Normalizer rounds of a hierarchy: of level 0, and of levels 1 and up.
struct RoundsArgs
{
    unsigned level0 = 5, coarse = 1; ///< NormalizeOptions::rounds and HierarchyOptions::coarse_rounds
    /// Sets both in `o`, at least 1 each.
    void apply(HierarchyOptions& o) const;
};
/// Adds --rounds and --coarse-rounds.
void add_rounds_options(CLI::App& sub, RoundsArgs& value);

/// Reads a mesh, repairs what can be repaired (printing one warning line per
/// repair to stderr unless quiet) and refuses what cannot.
/// \throws InputError naming the file.
IndexedMesh load_mesh(const std::string& path, bool quiet);

/// Fails early (before a long computation) if `path` has no writable mesh extension.
/// \throws InvalidArgument.
void check_mesh_output_path(const std::string& path);

/// \throws InvalidArgument when `path` has a mesh file's extension, is a
/// directory, or is the file `input`.
void check_stream_output_path(const std::string& path, const std::string& input);

/// Runs `work` on the mesh read from `path`; an InvalidArgument it throws
/// (a target the mesh cannot take, such as one far below its resolution)
/// comes out naming the file.
template <class Work>
auto on_input(const std::string& path, Work&& work)
{
    try
    {
        return work();
    }
    catch (const InvalidArgument& e)
    {
        throw InvalidArgument(path + ": " + e.what());
    }
}

/// Everything `meshres stats --json` reports about one mesh.
nlohmann::ordered_json mesh_stats_json(const IndexedMesh& mesh);

/// Writes `text` to `path` atomically. \throws OutputError.
void write_text(const std::string& path, const std::string& text);

/// Creates `dir` (and its parents) unless it is already a directory.
/// \throws OutputError naming it and the system's reason.
void create_output_directory(const std::string& dir);

/// Progress reporter on stderr: prints only when a run takes long enough to
/// need it (1 s), and nothing when quiet. On a terminal one line is
/// rewritten; otherwise a line is added every 10 s.
class Progress
{
public:
    explicit Progress(bool quiet);
    void operator()(const std::string& what, std::size_t done, std::size_t pending);
    void finish();

private:
    bool quiet_;
    bool terminal_;
    double start_;
    double last_line_ = 0; // when the last whole line went out (not on a terminal)
    bool printed_ = false;
};

} // namespace meshres::cli
