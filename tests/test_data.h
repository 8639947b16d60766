#pragma once
// Locating test data. The real meshes in ../shared/data are optional: tests
// that need them call shared_mesh() and skip (with a message) when absent.

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <unistd.h>
#include <vector>

namespace meshres::test {

inline std::filesystem::path shared_data_dir()
{
    if (const char* env = std::getenv("MESHRES_SHARED_DATA"))
        return env;
    return MESHRES_SHARED_DATA_DIR;
}

/// Path to ../shared/data/NAME, or nullopt when the folder or file is missing.
inline std::optional<std::string> shared_mesh(const std::string& name)
{
    auto p = shared_data_dir() / name;
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec))
        return p.string();
    return std::nullopt;
}

inline std::filesystem::path samples_dir() { return MESHRES_SAMPLES_DIR; }

/// The scratch directories made by this process (main.cpp removes them).
inline std::vector<std::filesystem::path>& scratch_dirs()
{
    static std::vector<std::filesystem::path> dirs;
    return dirs;
}

/// A fresh, empty scratch directory under the system temp dir. It is removed
/// when the whole run passes and kept, for a look, when a test fails.
inline std::filesystem::path scratch_dir(const std::string& tag)
{
    auto p = std::filesystem::temp_directory_path() / ("meshres_test_" + tag + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    if (std::find(scratch_dirs().begin(), scratch_dirs().end(), p) == scratch_dirs().end())
        scratch_dirs().push_back(p);
    return p;
}

} // namespace meshres::test
