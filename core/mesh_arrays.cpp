// Copyright meshres developers. MIT licence.
#include "core/mesh_arrays.h"

#include <cstdlib>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace meshres::detail {

namespace {

bool huge(std::size_t bytes, std::size_t alignment)
{
#if defined(__linux__)
    return bytes >= kHugePageBytes && alignment <= kHugePageBytes;
#else
    (void)bytes;
    (void)alignment;
    return false;
#endif
}

// Whole huge pages: the tail of the last one would be faulted in with it anyway.
std::size_t huge_rounded(std::size_t bytes) { return (bytes + (kHugePageBytes - 1)) & ~(kHugePageBytes - 1); }

} // namespace

void* allocate_mesh_array(std::size_t bytes, std::size_t alignment)
{
    if (huge(bytes, alignment))
    {
        if (bytes > std::size_t(-1) - kHugePageBytes)
            throw std::bad_alloc();
        const std::size_t size = huge_rounded(bytes);
        void* p = std::aligned_alloc(kHugePageBytes, size);
        if (!p)
            throw std::bad_alloc();
#if defined(MADV_HUGEPAGE)
        (void)madvise(p, size, MADV_HUGEPAGE); // advice: if refused, the pages stay 4 KiB
#endif
        return p;
    }
    if (alignment > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
        return ::operator new(bytes, std::align_val_t(alignment));
    return ::operator new(bytes);
}

void free_mesh_array(void* p, std::size_t bytes, std::size_t alignment) noexcept
{
    if (!p)
        return;
    if (huge(bytes, alignment))
        std::free(p);
    else if (alignment > __STDCPP_DEFAULT_NEW_ALIGNMENT__)
        ::operator delete(p, std::align_val_t(alignment));
    else
        ::operator delete(p);
}

} // namespace meshres::detail
