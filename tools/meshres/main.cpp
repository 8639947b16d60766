// Copyright meshres developers. MIT licence.
// The meshres command line.

#include "core/error.h"
#include "tools/meshres/commands.h"

#include <cstdio>
#include <exception>
#include <map>
#include <new>
#include <string>

int main(int argc, char** argv)
{
    CLI::App app{"meshres: control the resolution of triangle meshes (Johnson & Hebert 1998)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "meshres 0.1.0");
    std::map<const CLI::App*, meshres::cli::Command> commands;
    for (auto add : {meshres::cli::add_normalize, meshres::cli::add_stats, meshres::cli::add_sample,
                     meshres::cli::add_hierarchy, meshres::cli::add_build, meshres::cli::add_info,
                     meshres::cli::add_extract, meshres::cli::add_export})
    {
        auto cmd = add(app);
        commands[app.get_subcommands({}).back()] = cmd;
    }
    // CLI11 would say only that a subcommand is required: name the word it did not know.
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands({}))
    {
        names += (names.empty() ? "" : ", ") + sub->get_name();
        known = known || (argc > 1 && sub->check_name(argv[1]));
    }
    if (argc > 1 && argv[1][0] != '-' && !known)
    {
        std::fprintf(stderr, "meshres: error: unknown command '%s' (the commands are %s)\nRun with --help for more information.\n",
                     argv[1], names.c_str());
        return static_cast<int>(CLI::ExitCodes::ExtrasError);
    }
    try
    {
        app.parse(argc, argv);
    }
    catch (const CLI::ParseError& e)
    {
        return app.exit(e);
    }
    try
    {
        for (auto* sub : app.get_subcommands())
            return commands.at(sub)();
    }
    catch (const meshres::InputError& e)
    {
        std::fprintf(stderr, "meshres: error: %s\n", e.what());
        return 1;
    }
    catch (const meshres::OutputError& e)
    {
        std::fprintf(stderr, "meshres: error: %s\n", e.what());
        return 1;
    }
    catch (const meshres::InvalidArgument& e)
    {
        std::fprintf(stderr, "meshres: error: %s\n", e.what());
        return 2;
    }
    catch (const std::bad_alloc&)
    {
        std::fprintf(stderr, "meshres: error: out of memory\n");
        return 1;
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "meshres: error: %s\n", e.what());
        return 1;
    }
    return 1;
}
