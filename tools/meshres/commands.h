// Copyright meshres developers. MIT licence.
#pragma once
// Each subcommand registers its options on the CLI11 app and returns the
// function that runs it (exit code).

#include <CLI/CLI.hpp>

#include <functional>

namespace meshres::cli {

using Command = std::function<int()>;

Command add_normalize(CLI::App& app);
Command add_stats(CLI::App& app);
Command add_sample(CLI::App& app);
Command add_hierarchy(CLI::App& app);
Command add_build(CLI::App& app);
Command add_info(CLI::App& app);
Command add_extract(CLI::App& app);
Command add_export(CLI::App& app);

} // namespace meshres::cli
