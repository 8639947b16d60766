#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include "allocation_watch.h"
#include "test_data.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <system_error>

// The global operator new of the test binary notes the largest request
// (allocation_watch.h); memory still comes from malloc. The aligned forms
// keep their own pairs.
namespace {

std::atomic<std::size_t> largest_request{0};

void note(std::size_t n) noexcept
{
    std::size_t seen = largest_request.load(std::memory_order_relaxed);
    while (n > seen && !largest_request.compare_exchange_weak(seen, n, std::memory_order_relaxed))
    {
    }
}

} // namespace

std::size_t meshres::test::largest_allocation() { return largest_request.load(std::memory_order_relaxed); }
void meshres::test::reset_largest_allocation() { largest_request.store(0, std::memory_order_relaxed); }

// GCC pairs these with its own new, not with the malloc above.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n)
{
    note(n);
    if (void* p = std::malloc(n ? n : 1))
        return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept
{
    note(n);
    return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return ::operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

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
