// Copyright meshres developers. MIT licence.
#pragma once
// Levels of a progressive stream as ExportLevel, through the public stream
// API (shared by `meshres export` and bench_export).

#include "core/export/lod_export.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace meshres::cli {

/// Parses "all" or a comma list of level numbers ("0,2"). Returns the sorted,
/// de-duplicated levels, or an empty vector for "all".
/// \throws InvalidArgument for anything else.
std::vector<unsigned> parse_level_list(const std::string& text);

/// The number of levels in the stream at `path`. \throws InputError.
unsigned stream_level_count(const std::filesystem::path& path);

/// Decodes each of `levels` (empty: all) by stopping the decoder at it, and
/// measures each level's spread (the block header has no spread). Finest first.
/// The mesh's counts are checked against the level's block header.
/// \throws InputError        a bad or truncated stream (the level is not reached).
/// \throws InvalidArgument   a level the stream does not have.
std::vector<ExportLevel> read_stream_levels(const std::filesystem::path& path, std::vector<unsigned> levels);

} // namespace meshres::cli
