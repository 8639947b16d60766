// Copyright meshres developers. MIT licence.
#include "core/mesh_arrays.h"

#include <cstdint>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define MESHRES_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MESHRES_ASAN 1
#endif
#endif

#if defined(__linux__) && !defined(MESHRES_ASAN)
#define MESHRES_HUGE_ARRAYS 1
#include <sys/mman.h>
#endif

namespace meshres::detail {

#if defined(MESHRES_HUGE_ARRAYS)
namespace {

bool huge(std::size_t bytes, std::size_t alignment) { return bytes >= kHugeArrayBytes && alignment <= kHugePageBytes; }

// Whole huge pages: the tail of the last one would be faulted in with it anyway.
std::size_t huge_rounded(std::size_t bytes) { return (bytes + (kHugePageBytes - 1)) & ~(kHugePageBytes - 1); }

// Its own mapping, trimmed to a huge page boundary: freed, it goes back to
// the system at once, rather than fragmenting the heap.
void* map_huge(std::size_t bytes)
{
    if (bytes > std::size_t(-1) - 2 * kHugePageBytes)
        throw std::bad_alloc();
    const std::size_t size = huge_rounded(bytes);
    void* m = mmap(nullptr, size + kHugePageBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED)
        throw std::bad_alloc();
    // [at, at + size + 2 MiB) holds [start, start + size); unmap the rest
    // (the tail is never empty: start < at + 2 MiB).
    const auto at = reinterpret_cast<std::uintptr_t>(m);
    const std::uintptr_t start = (at + kHugePageBytes - 1) & ~std::uintptr_t(kHugePageBytes - 1);
    if (start > at)
        munmap(m, start - at);
    munmap(reinterpret_cast<void*>(start + size), at + kHugePageBytes - start);
    void* p = reinterpret_cast<void*>(start);
#if defined(MADV_HUGEPAGE)
    (void)madvise(p, size, MADV_HUGEPAGE); // advice: if refused, the pages stay 4 KiB
#endif
    return p;
}

} // namespace
#endif

bool huge_mesh_arrays() noexcept
{
#if defined(MESHRES_HUGE_ARRAYS)
    return true;
#else
    return false;
#endif
}

void* allocate_mesh_array(std::size_t bytes, std::size_t alignment)
{
#if defined(MESHRES_HUGE_ARRAYS)
    if (huge(bytes, alignment))
        return map_huge(bytes);
#endif
    if (alignment > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
        return ::operator new(bytes, std::align_val_t(alignment));
    return ::operator new(bytes);
}

void free_mesh_array(void* p, std::size_t bytes, std::size_t alignment) noexcept
{
    if (!p)
        return;
#if defined(MESHRES_HUGE_ARRAYS)
    if (huge(bytes, alignment))
    {
        munmap(p, huge_rounded(bytes));
        return;
    }
#endif
    if (alignment > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
        ::operator delete(p, std::align_val_t(alignment));
    else
        ::operator delete(p);
}

} // namespace meshres::detail
