#pragma once
// Running the meshres executable from tests: its exit code and its output.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace meshres::test {

struct CliRun
{
    int code; ///< exit status, -1 when it did not exit normally
    std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p)
{
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

inline void spit(const std::filesystem::path& p, const std::string& s)
{
    std::ofstream f(p, std::ios::binary);
    f << s;
}

/// Runs `cmd` through the shell, its output captured in dir/stdout.txt and dir/stderr.txt.
inline CliRun shell(const std::string& cmd, const std::filesystem::path& dir)
{
    const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const int status = std::system((cmd + " >" + out.string() + " 2>" + err.string()).c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

/// Runs `meshres ARGS` (the build's executable) as `shell` does.
inline CliRun cli(const std::string& args, const std::filesystem::path& dir)
{
    return shell(std::string(MESHRES_CLI_PATH) + " " + args, dir);
}

} // namespace meshres::test
