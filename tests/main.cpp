#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include "test_data.h"

#include <cstdio>
#include <system_error>

// doctest's own main, plus the scratch directories: removed after a run that
// passed (a thousand runs had left a thousand of them in /tmp), kept after a
// failure so that the files a test wrote can be looked at.
int main(int argc, char** argv)
{
    doctest::Context context(argc, argv);
    const int result = context.run();
    auto& dirs = meshres::test::scratch_dirs();
    if (result == 0)
        for (const auto& d : dirs)
        {
            std::error_code ec;
            std::filesystem::remove_all(d, ec);
        }
    else if (!dirs.empty())
        std::fprintf(stderr, "meshres_tests: kept %zu scratch directories, e.g. %s\n", dirs.size(),
                     dirs.front().string().c_str());
    return result;
}
