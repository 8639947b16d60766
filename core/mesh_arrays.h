// Copyright meshres developers. MIT licence.
#pragma once
/// \file
/// The allocator of a mesh's element arrays (SurfaceMesh, the stream
/// reader's grid): arrays of millions of elements, walked at random by ring
/// traversals and grown a chunk at a time.

#include <cstddef>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace meshres::detail {

/// The transparent huge page size of x86-64 and most ARM64 kernels.
inline constexpr std::size_t kHugePageBytes = std::size_t(2) << 20;
/// Arrays at least this large get, on Linux, their own mapping, 2 MiB
/// aligned and advised as transparent huge pages (madvise MADV_HUGEPAGE; a
/// no-op where THP is off). Fresh 4 KiB pages cost a fault each, and ring
/// walks over tens of megabytes miss the TLB: the 14-bit stream of the
/// generated 1M-triangle sphere replays in 0.82x the time in a fresh
/// process, 0.92x in one whose heap is warm (9 alternating runs each),
/// for 5% more peak memory. Smaller arrays stay on the heap: rounded up to
/// whole huge pages and aligned inside it they cost up to 6x the memory
/// over repeated replays, and replayed cylinder_locally_refined 10% slower.
inline constexpr std::size_t kHugeArrayBytes = 4 * kHugePageBytes; // 8 MiB

/// Memory for `bytes` bytes: on huge pages from kHugeArrayBytes up, else
/// ::operator new. \throws std::bad_alloc
void* allocate_mesh_array(std::size_t bytes, std::size_t alignment);
/// Frees what allocate_mesh_array(bytes, alignment) returned.
void free_mesh_array(void* p, std::size_t bytes, std::size_t alignment) noexcept;
/// Whether this build maps large arrays on huge pages (Linux, and not under
/// AddressSanitizer, which checks only the heap's bounds).
bool huge_mesh_arrays() noexcept;

/// std::allocator for mesh arrays: large ones as allocate_mesh_array()
/// gives them, and value-initialisation (vector::resize) leaves a trivial
/// element unwritten: the mesh grows its halfedge and face arrays a chunk
/// at a time and writes every element before use, so zeroing the chunk
/// first was wasted (about 3% of a replay's instructions, in memset).
template <class T>
struct MeshArrayAllocator
{
    using value_type = T;
    MeshArrayAllocator() = default;
    template <class U> MeshArrayAllocator(const MeshArrayAllocator<U>&) noexcept {}

    T* allocate(std::size_t n)
    {
        if (n > std::size_t(-1) / sizeof(T))
            throw std::bad_array_new_length();
        return static_cast<T*>(allocate_mesh_array(n * sizeof(T), alignof(T)));
    }
    void deallocate(T* p, std::size_t n) noexcept { free_mesh_array(p, n * sizeof(T), alignof(T)); }

    template <class U> void construct(U* p) noexcept(noexcept(U())) { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a)
    {
        ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }

    template <class U> friend bool operator==(const MeshArrayAllocator&, const MeshArrayAllocator<U>&) noexcept
    {
        return true;
    }
};

/// A mesh element array.
template <class T> using MeshArray = std::vector<T, MeshArrayAllocator<T>>;

} // namespace meshres::detail
